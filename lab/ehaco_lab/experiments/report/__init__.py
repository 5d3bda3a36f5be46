"""RESULTS.md writer: every experiment's table, the paper's number beside ours, cost as a ratio
to the optimum, the machine, the date and the exact command. Generated, not hand-edited:
verdicts ("agrees" / "disagrees") are computed from the numbers in OUT/results/*.json.

`document` holds the page's order and header; each experiment's section is a module of its
own (`visibility`, `toggles` for diffusion and merging, `backtracking`, `compare`, `liu`,
`movingai`, `reuse`, `sensitivity`, `scaling`, `clearance`), written with `page`'s helpers.
"""

from ehaco_lab.experiments.report.compare import claim_row
from ehaco_lab.experiments.report.document import write_report

__all__ = ["claim_row", "write_report"]
