"""The pipeline's typed errors: a request it cannot turn into a path, with Nav2's name
and outcome code (`ehaco_ros.outcomes`), which the scheduler maps to Nav2's codes."""

from __future__ import annotations

from typing import TYPE_CHECKING

from ehaco_ros.core import InputError
from ehaco_ros.outcomes import Outcome

if TYPE_CHECKING:
    from ehaco_ros.pipeline.results import PipelineResult


class PlanningError(InputError):
    """A request the pipeline cannot turn into a path; `outcome` is its Nav2-style code.

    The subclasses are Nav2's error names: StartOutsideMapBounds, GoalOutsideMapBounds,
    StartOccupied, GoalOccupied, PlannerTimedOut, NoValidPathCouldBeFound and
    PlannerCancelled. The message is one line naming the point and the reason.

    Parameters
    ----------
    message : str
        The one-line reason.
    planned : PipelineResult, optional
        What was computed before the failure.

    Attributes
    ----------
    outcome : Outcome
        The outcome code (class attribute), with Nav2's name and number.
    planned : PipelineResult or None
        What was computed before the failure (the masks, and the colony's result for
        PlannerTimedOut and NoValidPathCouldBeFound), else None.
    """

    outcome = Outcome.UNKNOWN

    def __init__(self, message: str, planned: PipelineResult | None = None) -> None:
        super().__init__(message)
        self.planned = planned


class StartOutsideMapBounds(PlanningError):
    outcome = Outcome.START_OUTSIDE_MAP


class GoalOutsideMapBounds(PlanningError):
    outcome = Outcome.GOAL_OUTSIDE_MAP


class StartOccupied(PlanningError):
    outcome = Outcome.START_OCCUPIED


class GoalOccupied(PlanningError):
    outcome = Outcome.GOAL_OCCUPIED


class PlannerTimedOut(PlanningError):
    outcome = Outcome.TIMEOUT


class NoValidPathCouldBeFound(PlanningError):
    outcome = Outcome.NO_VALID_PATH


class PlannerCancelled(PlanningError):
    outcome = Outcome.CANCELLED
