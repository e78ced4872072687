"""The recorder through ROS: what it received and wrote per topic, on /diagnostics and in its closing line,
and a loss said loudly (WARN, a warning, the closing line) instead of silently."""
import time

import pytest

pytest.importorskip("rclpy")

from rclpy.qos import qos_profile_sensor_data  # noqa: E402

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

import msg_bridge as mb  # noqa: E402
from rosutil import probe, ros_env, start, stop, wait  # noqa: E402
from transition_detector.nodes.common import DIAG  # noqa: E402

NAME = "transition_detector: recorder"


def _last(diags):
    for d in reversed(diags):
        for s in d.status:
            if s.name == NAME:
                return {kv.key: kv.value for kv in s.values}, s
    return {}, None


def test_recorder_reports_per_topic_and_names_a_loss(tmp_path):
    from transition_detector.bagio import read_bag

    env = ros_env(37)
    bag = tmp_path / "bag"
    rec = start("recorder", env, f"output:={bag}", "flush_interval_s:=0.1",
                "topics:=['/ewalk/joint_states', '/diagnostics']")
    diags = []
    try:
        with probe("feeder") as (node, ex):
            pub = node.create_publisher(JointState, "/ewalk/joint_states", qos_profile_sensor_data)
            node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, DIAG)
            assert wait(ex, lambda: pub.get_subscription_count() > 0), "recorder never subscribed"
            # best effort: a sample sent before the recorder's side has matched is lost, so warm up first
            k = 0
            while int(_last(diags)[0].get("received_ewalk_joint_states", 0)) == 0 and k < 600:
                pub.publish(mb.thighs_to_joint_state(100_000_000 + k * 1_000_000, 5.0, 5.0))
                wait(ex, lambda: False, budget=0.05)
                k += 1
            n = len(diags)
            assert wait(ex, lambda: len(diags) >= n + 2, budget=5)  # the counts of a later second
            v, st = _last(diags)
            warm = int(v["received_ewalk_joint_states"])
            assert 0 < warm <= k and v["messages_ewalk_joint_states"] == str(warm), (warm, k, v)
            assert st.level == b"\x00" and v["dropped_ewalk_joint_states"] == "0", (st.message, v)
            # 400 samples 1 ms apart from 2 s on, 25 of them never sent: a gap the stamps show
            sent = 0
            for i in range(400):
                if 200 <= i < 225:
                    continue
                pub.publish(mb.thighs_to_joint_state(2_000_000_000 + i * 1_000_000, 5.0, 5.0))
                sent += 1
                if i % 20 == 0:
                    ex.spin_once(timeout_sec=0.002)
                time.sleep(0.0005)
            total = warm + sent
            assert wait(ex, lambda: int(_last(diags)[0].get("messages_ewalk_joint_states", 0)) == total,
                        budget=15), _last(diags)
            v, st = _last(diags)
            assert v["received_ewalk_joint_states"] == str(total)
            assert v["missing_ewalk_joint_states"] == "25" and v["dropped_ewalk_joint_states"] == "0", v
            assert st.level == b"\x01" and "lost before the recorder" in st.message, st.message
            assert "/ewalk/joint_states: 25 missing (stamp gaps)" in st.message, st.message
    finally:
        out = stop(rec)
    assert rec.returncode == 0, out
    assert "LOST messages: /ewalk/joint_states: 25 missing (stamp gaps)" in out, out
    line = next(ln for ln in out.splitlines() if "closed" in ln)
    assert f"/ewalk/joint_states received {total} written {total}" in line, line
    assert "LOST: /ewalk/joint_states: 25 missing (stamp gaps)" in line, line
    assert read_bag(bag).topics["/ewalk/joint_states"] == total
