"""Planning outcomes as /diagnostics messages and log lines: one of each per outcome.

A report is the record of one request (`ehaco_ros.scheduler.RequestReport`): its outcome and
detail, the request (rid, source, goal), the time taken and, when the colony ran, its
result and the published path.
"""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ehaco_ros.outcomes import Outcome
from ehaco_ros.ros import convert
from ehaco_ros.safe_io import clean

LEVEL = {Outcome.NONE: DiagnosticStatus.OK, Outcome.CANCELLED: DiagnosticStatus.WARN}


def _num(v: float, form: str = "f") -> str:
    """A key value: six digits (after the point, or of the mantissa for `form` "e");
    'inf' and 'nan' as such."""
    return f"{v:.6{form}}" if math.isfinite(v) else str(v)


def outcome_array(report, name: str, stamp) -> DiagnosticArray:
    """The /diagnostics message of one planning outcome.

    Parameters
    ----------
    report : RequestReport
        The request's record (`ehaco_ros.scheduler.RequestReport`).
    name : str
        The status name (the node's name and ": plan").
    stamp : builtin_interfaces.msg.Time
        The header stamp.

    Returns
    -------
    DiagnosticArray
        One DiagnosticStatus: level OK for Success, WARN for PlannerCancelled, ERROR else;
        message the outcome's name and detail; key values the outcome, code, request,
        timing and, when the colony ran, its result with costs and lengths in metres.
    """
    req, r, grid = report.request, report.result, report.grid
    st = DiagnosticStatus()
    st.level = LEVEL.get(report.outcome, DiagnosticStatus.ERROR)
    st.name = name
    st.hardware_id = "ehaco_ros"
    st.message = report.outcome.label
    if report.detail:  # may quote outside text (a frame id, a file name): escaped
        st.message += f": {clean(report.detail)}"
    values = {
        "outcome": report.outcome.label,
        "code": str(int(report.outcome)),
        "request": req.rid,
        "source": req.source,
        "time_s": f"{report.time_s:.6f}",
    }
    if req.goal is not None:
        values["goal_x"], values["goal_y"] = f"{req.goal.x:.6f}", f"{req.goal.y:.6f}"
    if r is not None:
        res = grid.resolution
        values.update(
            cost_m=f"{r.cost * res:.6f}" if r.success else "inf",
            cost_cells=f"{r.cost:.6f}" if r.success else "inf",
            length_m=f"{r.length * res:.6f}" if r.success else "inf",
            iterations=str(r.iterations),
            lost_ants=str(r.lost_ants),
            successful_ants=str(r.successful_ants),
            first_success_iteration=str(r.first_success_iteration),
            colony_time_s=f"{r.time_s:.6f}",
            stop_reason=r.stop_reason,
            lower_bound_m=_num(r.lower_bound * res),
            gap=_num(r.gap, "e"),
        )
    if report.path is not None:
        values["poses"] = str(convert.pose_count(report.path))
        values["path_length_m"] = f"{convert.path_length_m(report.path):.6f}"
        if math.isfinite(report.path_cost):
            values["path_cost_m"] = f"{report.path_cost * grid.resolution:.6f}"
    st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = [st]
    return msg


def readiness_array(name: str, ready: bool, message: str, stamp) -> DiagnosticArray:
    """The /diagnostics message of the node's readiness.

    Level WARN while its kernels compile or load, OK once it plans. Its hardware_id is
    empty, unlike the planning outcomes', so clients reading those skip it.

    Parameters
    ----------
    name : str
        The status name.
    ready : bool
        Whether the node plans now.
    message : str
        What is compiling and the warm-up's step, or that it is ready.
    stamp : builtin_interfaces.msg.Time
        The header stamp.

    Returns
    -------
    DiagnosticArray
        One DiagnosticStatus with key `ready` "true" or "false".
    """
    st = DiagnosticStatus()
    st.level = DiagnosticStatus.OK if ready else DiagnosticStatus.WARN
    st.name = name
    st.message = message  # no hardware_id: clients that read "ehaco_ros" outcomes skip it
    st.values = [KeyValue(key="ready", value="true" if ready else "false")]
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = [st]
    return msg


def log_outcome(log, report) -> None:
    """Write one log line for `report`.

    INFO for Success and cancels, WARN when no path was found or the time ran out, ERROR
    for bad requests. The detail's control characters are escaped, so outside text it
    quotes cannot forge a line.

    Parameters
    ----------
    log : rclpy logger
        The node's logger.
    report : RequestReport
        The request's record (`ehaco_ros.scheduler.RequestReport`).
    """
    r, o, detail = report.result, report.outcome, clean(report.detail)
    if o is Outcome.NONE:
        log.info(
            f"{report.request.rid} Success: {detail}, "
            f"{convert.pose_count(report.path)} poses, {report.time_s:.3f} s, {r.iterations} "
            f"iterations, {r.lost_ants} lost ants ({r.stop_reason})"
        )
    elif o is Outcome.CANCELLED:
        log.info(f"{report.request.rid} {o.label}: {detail}")
    elif o in (Outcome.NO_VALID_PATH, Outcome.TIMEOUT):
        log.warning(f"{report.request.rid} {o.label}: {detail}")
    else:
        log.error(f"{report.request.rid} {o.label}: {detail}")
