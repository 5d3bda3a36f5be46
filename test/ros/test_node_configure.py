"""In-process, no executor: a configure that fails half-way releases what it created, and
the readiness publisher is made with or without the RMW's publisher matched event."""

from __future__ import annotations

from types import SimpleNamespace

from lifecycle_msgs.msg import State
from rclpy.event_handler import (
    PublisherEventCallbacks,
    QoSPublisherEventType,
    UnsupportedEventTypeError,
)
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter

from ehaco_ros.ros import node as node_module
from ehaco_ros.ros.node import PlannerNode


def _counts(node: PlannerNode) -> tuple[int, int, int]:
    return len(list(node.subscriptions)), len(list(node.services)), len(list(node.publishers))


def test_a_configure_that_fails_half_way_releases_what_it_created(monkeypatch):
    node = PlannerNode(parameter_overrides=[Parameter("autostart", value=False)])
    try:
        before = _counts(node)
        real = PlannerNode._create_endpoints

        def broken(self: PlannerNode) -> None:
            real(self)  # the subscriptions and the service exist, then a bug strikes
            raise RuntimeError("half-way")

        monkeypatch.setattr(PlannerNode, "_create_endpoints", broken)
        assert node.trigger_configure() == TransitionCallbackReturn.FAILURE
        assert node._state_machine.current_state[0] == State.PRIMARY_STATE_UNCONFIGURED
        assert node._scheduler is None and node._endpoint_subs == [] and node._service is None
        assert _counts(node) == before, "a failed configure left endpoints behind"
        monkeypatch.undo()
        assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
        subs, services, pubs = _counts(node)
        # map, goal_pose, initialpose, amcl_pose; make_plan (and is_path_valid where
        # nav2_msgs can be imported); plan and pheromone_map
        nav2 = 1 if node._nav2 is not None else 0
        assert (subs, services, pubs) == (before[0] + 4, before[1] + 1 + nav2, before[2] + 2)
        # cleanup releases them all, and a second configure makes each once
        assert node.trigger_cleanup() == TransitionCallbackReturn.SUCCESS
        assert _counts(node) == before
        assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
        assert _counts(node) == (subs, services, pubs)
        topics = sorted(s.topic_name for s in node.subscriptions)
        assert topics == ["/amcl_pose", "/goal_pose", "/initialpose", "/map"], topics
    finally:
        node.destroy_node()


def _matched_handlers(node: PlannerNode) -> list:
    return [
        h
        for h in node._ready_pub.event_handlers
        if h.event_type == QoSPublisherEventType.RCL_PUBLISHER_MATCHED
    ]


def test_the_readiness_publisher_sends_on_match_where_the_rmw_has_the_event():
    node = PlannerNode(parameter_overrides=[Parameter("autostart", value=False)])
    try:
        handlers = _matched_handlers(node)
        assert [h.callback for h in handlers] == [node._on_readiness_matched]
    finally:
        node.destroy_node()


def test_an_rmw_without_the_matched_event_still_gets_the_readiness_publisher(monkeypatch):
    class NoMatchedEvent(PublisherEventCallbacks):
        def create_event_handlers(self, callback_group, publisher, topic_name):
            raise UnsupportedEventTypeError("no publisher matched event")

    monkeypatch.setattr(node_module, "PublisherEventCallbacks", NoMatchedEvent)
    node = PlannerNode(parameter_overrides=[Parameter("autostart", value=False)])
    try:
        assert node._ready_pub.topic_name == "/diagnostics"
        assert _matched_handlers(node) == []
        # the node still configures, and its readiness status still goes out on the timer
        assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
        assert node._ready_timer is not None
        assert node.trigger_cleanup() == TransitionCallbackReturn.SUCCESS
    finally:
        node.destroy_node()


def test_a_new_subscriber_gets_the_current_readiness_status_while_configured(monkeypatch):
    node = PlannerNode(parameter_overrides=[Parameter("autostart", value=False)])
    sent: list[str] = []
    monkeypatch.setattr(node, "_send_readiness", lambda ready="": sent.append(ready))
    matched, unmatched = (
        SimpleNamespace(total_count_change=1),
        SimpleNamespace(total_count_change=0),
    )
    try:
        node._on_readiness_matched(matched)  # unconfigured: nothing to say
        assert sent == []
        node._scheduler = object()  # configured, the kernels loading: WARN ("")
        node._warm_step = "plan (algorithm ehaco)"
        node._on_readiness_matched(matched)
        node._on_readiness_matched(unmatched)  # a subscriber that left: nothing
        assert sent == [""]
        node._warm_step, node._ready_summary = "", "ready in 0.5 s"  # ready: OK again
        node._on_readiness_matched(matched)
        assert sent == ["", "ready in 0.5 s"]
    finally:
        node._scheduler = None
        node.destroy_node()
