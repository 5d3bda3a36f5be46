"""config/ehaco.rviz (RViz cannot run here): its displays and tools use the running node's
topics with matching QoS, and the fixed frame is the map frame."""

from __future__ import annotations

import time

import pytest
import yaml
from rclpy.qos import DurabilityPolicy

from ehaco_lab.testing.dds import REPO, Probe, start_planner

CONFIG = REPO / "config" / "ehaco.rviz"
DURABILITY = {
    "Transient Local": DurabilityPolicy.TRANSIENT_LOCAL,
    "Volatile": DurabilityPolicy.VOLATILE,
}


@pytest.fixture(scope="module")
def endpoints():
    """The node's publishers and subscriptions: {topic: [durability of each endpoint]}."""
    proc = start_planner("-p", f"map_yaml:={REPO / 'config/maps/turtlebot3_world.yaml'}")
    probe = Probe()
    try:
        probe.wait_matched()
        node = probe.node
        deadline = time.monotonic() + 10
        pubs, subs = {}, {}
        while time.monotonic() < deadline:
            for topic in ("/map", "/pheromone_map", "/plan"):
                pubs[topic] = [
                    i.qos_profile.durability
                    for i in node.get_publishers_info_by_topic(topic)
                    if i.node_name == "ehaco_planner"
                ]
            for topic in ("/goal_pose", "/initialpose", "/map"):
                subs[topic] = [
                    i.qos_profile.durability
                    for i in node.get_subscriptions_info_by_topic(topic)
                    if i.node_name == "ehaco_planner"
                ]
            if all(pubs.values()) and all(subs.values()):
                break
            time.sleep(0.2)
        yield pubs, subs
    finally:
        probe.close()
        proc.stop()


def test_rviz_config_matches_the_nodes_topics_qos_and_frame(endpoints):
    pubs, subs = endpoints
    doc = yaml.safe_load(CONFIG.read_text())
    vm = doc["Visualization Manager"]
    assert vm["Global Options"]["Fixed Frame"] == "map"
    shown = {d["Topic"]["Value"]: d for d in vm["Displays"] if "Topic" in d}
    assert set(shown) == {"/map", "/pheromone_map", "/plan"}
    assert shown["/pheromone_map"]["Color Scheme"] == "costmap"
    assert shown["/plan"]["Class"] == "rviz_default_plugins/Path"
    for topic, display in shown.items():
        # RViz subscribes: its durability must be one the node's publisher offers
        # (a transient-local subscription gets nothing from a volatile publisher)
        want = DURABILITY[display["Topic"]["Durability Policy"]]
        assert pubs[topic], f"the node publishes {topic}"
        if want == DurabilityPolicy.TRANSIENT_LOCAL:
            assert pubs[topic] == [DurabilityPolicy.TRANSIENT_LOCAL], topic
    tools = {t["Class"]: t for t in vm["Tools"]}
    for cls, topic in (
        ("rviz_default_plugins/SetGoal", "/goal_pose"),
        ("rviz_default_plugins/SetInitialPose", "/initialpose"),
    ):
        assert tools[cls]["Topic"]["Value"] == topic
        assert subs[topic], f"the node subscribes {topic}"
        # RViz's tools publish volatile; the node's subscriptions must accept that
        assert DURABILITY[tools[cls]["Topic"]["Durability Policy"]] == DurabilityPolicy.VOLATILE
        assert subs[topic] == [DurabilityPolicy.VOLATILE], topic
