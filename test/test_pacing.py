"""scheduling.pacing.PheromonePacer: at most one pheromone map per period, the newest
plan's last; and the scheduler's topic plans through it."""

from __future__ import annotations

import threading
import time

from ehaco_ros.scheduling.pacing import PheromonePacer
from test.test_scheduler import GOAL, WAIT, run  # noqa: F401 (the fixture)


class Sends:
    def __init__(self, fail: bool = False) -> None:
        self.cond = threading.Condition()
        self.sent: list[tuple[float, object, int]] = []
        self.fail = fail
        self.logged: list[str] = []

    def __call__(self, report, gen) -> None:
        if self.fail:
            raise RuntimeError("publisher gone")
        with self.cond:
            self.sent.append((time.monotonic(), report, gen))
            self.cond.notify_all()

    def log(self, _level: str, text: str) -> None:
        with self.cond:
            self.logged.append(text)
            self.cond.notify_all()

    def wait(self, n: int) -> None:
        with self.cond:
            assert self.cond.wait_for(lambda: len(self.sent) >= n, WAIT), self.sent


def test_without_a_rate_every_map_is_sent_at_once_on_the_callers_thread():
    sends = Sends()
    pacer = PheromonePacer(sends, sends.log)
    for k in range(5):
        pacer.offer(f"plan{k}", 1, 0.0)
        assert [r for _t, r, _g in sends.sent] == [f"plan{j}" for j in range(k + 1)]


def test_maps_offered_faster_than_the_rate_wait_and_the_newest_replaces_them():
    sends = Sends()
    pacer = PheromonePacer(sends, sends.log)
    rate = 10.0  # one per 0.1 s
    pacer.offer("plan0", 1, rate)
    assert [r for _t, r, _g in sends.sent] == ["plan0"], "the first at once"
    for k in range(1, 6):
        pacer.offer(f"plan{k}", 1, rate)  # all within the period
    assert len(sends.sent) == 1
    sends.wait(2)
    time.sleep(0.25)  # nothing else is pending: no third send comes
    got = [r for _t, r, _g in sends.sent]
    assert got == ["plan0", "plan5"], "the newest replaced the ones between"
    gap = sends.sent[1][0] - sends.sent[0][0]
    assert gap >= 1.0 / rate - 0.01


def test_close_drops_a_waiting_map_and_a_failed_deferred_send_is_logged():
    sends = Sends()
    pacer = PheromonePacer(sends, sends.log)
    pacer.offer("plan0", 1, 5.0)
    pacer.offer("plan1", 1, 5.0)
    pacer.close()
    time.sleep(0.3)
    assert [r for _t, r, _g in sends.sent] == ["plan0"]
    pacer.offer("plan2", 1, 5.0)
    assert len(sends.sent) == 1, "closed: nothing more"

    failing = Sends()
    pacer = PheromonePacer(failing, failing.log)
    try:
        pacer.offer("plan0", 1, 0.0)
    except RuntimeError:
        pass  # at once: the caller's thread gets it
    failing.fail = True
    pacer.offer("plan1", 1, 20.0)  # deferred: on the timer's thread
    with failing.cond:
        assert failing.cond.wait_for(lambda: failing.logged, WAIT)
    assert "pheromone map not sent: RuntimeError: publisher gone" in failing.logged[0]
    failing.fail = False
    time.sleep(0.06)
    pacer.offer("plan2", 1, 20.0)
    failing.wait(1)
    assert failing.sent[-1][1] == "plan2", "it goes on after a failed send"


def test_replans_at_20_hz_send_pheromone_maps_at_the_rate(run):  # noqa: F811
    s, out = run(planner_frequency=20.0, publish_pheromone=True, pheromone_max_rate=4.0)
    s.set_goal(GOAL)
    t0 = time.monotonic()
    end = t0 + WAIT
    while len(out.outcomes) < 20:
        assert time.monotonic() < end, len(out.outcomes)
        time.sleep(0.02)
    took = time.monotonic() - t0
    s.deactivate()
    time.sleep(0.4)
    sent = list(out.pheromones)
    assert sent and len(sent) <= 4.0 * took + 2, (len(sent), took)
    assert len(sent) < len(out.outcomes), "fewer maps than plans"
    rids = [r.request.rid for r in out.outcomes]
    assert all(m in rids for m in sent), "each map is a plan's"
    assert rids.index(sent[-1]) >= rids.index(sent[0])
