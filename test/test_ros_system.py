"""bridge -> detector -> recorder as separate processes on loopback, then the bag replay."""
import json
import subprocess
import sys

import pytest

pytest.importorskip("rclpy")

from rosutil import probe, ros_env, start, stop  # noqa: E402

pytestmark = pytest.mark.timeout(240)

COURSE = "stand:1.5,sit:3,walk:3,stairs_up:4,walk:3,stairs_down:4,walk:3"


def test_bridge_detector_recorder_end_to_end_and_bag_replay_agrees(tmp_path):
    env = ros_env(1)
    bag = tmp_path / "bag"
    det = start("detector_node", env)
    rec = start("recorder", env, f"output:={bag}", "flush_interval_s:=0.5")
    bridge = subprocess.run([sys.executable, "-m", "transition_detector.nodes.sensor_bridge", "--ros-args",
                             "-p", f"course:='{COURSE}'", "-p", "speed:=2.0", "-p", "wait_for_subscribers:=2"],
                            env=env, capture_output=True, text=True, timeout=150)
    rec_out, det_out = stop(rec), stop(det)
    assert bridge.returncode == 0, bridge.stdout + bridge.stderr
    assert "closed" in rec_out, rec_out
    # the bag is a rosbag2 directory that rosbags itself reads
    from rosbags.highlevel import AnyReader

    with AnyReader([bag / "part_0000"]) as r:
        topics = {c.topic: c.msgcount for c in r.connections}
    assert topics["/ewalk/joint_states"] > 3000 and topics["/locomotion/transition"] == 6, topics
    out = subprocess.run([sys.executable, "-m", "transition_detector.cli", "evaluate", str(bag), "--json", "-",
                          "--quiet"], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    d = json.loads(out.stdout[out.stdout.index("{"):])
    assert d["live_identical_to_replay"] is True
    per = d["per_recording"][0]
    assert per["live"] == {"identical": True, "replay": 6, "live": 6, "first_difference": None}
    for name, t in d["transitions"].items():
        assert t["labelled"] == 1 and t["detected"] == 1, (name, t)
    assert d["total"]["false"] == 0 and d["live"]["total"]["detected"] == 6
    assert "agree event for event" in out.stdout + out.stderr


def test_recorder_after_kill_9_is_readable_up_to_its_last_flush(tmp_path):
    import signal
    import time

    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    import msg_bridge as mb
    from rosutil import wait
    from transition_detector.bagio import read_bag
    from transition_detector.nodes.common import DIAG

    env = ros_env(2)
    bag = tmp_path / "bag"
    rec = start("recorder", env, f"output:={bag}", "flush_interval_s:=0.2")
    try:
        with probe("feeder") as (node, ex):
            pub = node.create_publisher(JointState, "/ewalk/joint_states", qos_profile_sensor_data)
            assert wait(ex, lambda: pub.get_subscription_count() > 0), "recorder never subscribed"
            # matching is not symmetric: send warm-up samples (stamps < 1 s) until the
            # recorder reports one written, so the 400 below meet a matched reader
            diags = []
            node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, DIAG)

            def recorded():
                return any(int(kv.value) > 0 for d in diags for st in d.status for kv in st.values
                           if kv.key == "messages_ewalk_joint_states")

            k = 0
            while not recorded() and k < 900:
                pub.publish(mb.thighs_to_joint_state(100_000_000 + k * 1_000_000, 10.0, -5.0))
                wait(ex, recorded, budget=0.05)
                k += 1
            assert recorded(), "the recorder never wrote a sample"
            for i in range(400):
                pub.publish(mb.thighs_to_joint_state(1_000_000_000 + i * 5_000_000, 10.0, -5.0))
                time.sleep(0.002)
            time.sleep(1.0)  # > several flush intervals
            rec.send_signal(signal.SIGKILL)
            rec.wait(timeout=10)
    finally:
        stop(rec)
    assert not (bag / "part_0000" / "metadata.yaml").exists()  # it never closed
    b = read_bag(bag)
    sent = b.joint_ns[b.joint_ns >= 1_000_000_000]  # the 400, without the warm-up
    assert len(sent) >= 390, len(sent)  # best effort over loopback: allow a few lost in flight
    assert list(b.joint_ns) == sorted(b.joint_ns)
    # the file ends with a footer after every chunk: the mcap package's standard
    # reader (log-time order, CRCs checked) reads it as it is
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(bag / "part_0000" / "part_0000.mcap", "rb") as fh:
        r = make_reader(fh, decoder_factories=[DecoderFactory()], validate_crcs=True)
        std = [mb.time_to_ns(m.decoded_message.header.stamp) for m in r.iter_decoded_messages(
            topics=["/ewalk/joint_states"])]
    assert std == list(b.joint_ns)


@pytest.mark.parametrize("module,param,message", [
    ("detector_node", "velocity_tau_s:=5.0", "velocity_tau_s: value out of range; allowed 0.001..0.2"),
    ("detector_node", "backend:=turbo", "backend: 'turbo' unknown; allowed: threshold, model"),
    ("sensor_bridge", "driver:=usb", "driver: 'usb' unknown; allowed: sim, replay, can, iio, can+iio"),
    ("sensor_bridge", "rate_hz:=9000.0", "rate_hz: value out of range; allowed 20.0..5000.0"),
    ("recorder", "flush_interval_s:=0.0", "flush_interval_s: value out of range; allowed 0.05..60.0"),
])
def test_parameter_rejections_exit_2_with_their_message(module, param, message):
    env = ros_env(3)
    out = subprocess.run([sys.executable, "-m", f"transition_detector.nodes.{module}", "--ros-args", "-p", param],
                         env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2, out.stdout + out.stderr
    assert message in out.stdout + out.stderr
    assert "Traceback" not in out.stdout + out.stderr


def test_recorder_splits_by_duration_and_evaluate_reads_the_parts_as_one(tmp_path):
    import time

    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    import msg_bridge as mb
    from rosutil import wait
    from transition_detector.bagio import read_bag

    env = ros_env(7)
    bag = tmp_path / "bag"
    rec = start("recorder", env, f"output:={bag}", "split_duration_s:=1.0", "compression:=none")
    sent = []
    try:
        with probe("feeder") as (node, ex):
            pub = node.create_publisher(JointState, "/ewalk/joint_states", qos_profile_sensor_data)
            assert wait(ex, lambda: pub.get_subscription_count() > 0), "recorder never subscribed"
            t_end = time.monotonic() + 3.5
            i = 0
            while time.monotonic() < t_end:
                ns = 1_000_000_000 + i * 10_000_000
                pub.publish(mb.thighs_to_joint_state(ns, 10.0, -5.0))
                sent.append(ns)
                i += 1
                time.sleep(0.01)
            time.sleep(0.5)
    finally:
        out = stop(rec)
    parts = sorted(p.name for p in bag.iterdir() if p.is_dir())
    assert len(parts) >= 3, (parts, out)
    assert all((bag / p / "metadata.yaml").is_file() for p in parts)
    assert (bag / "recording.yaml").read_text().count("part_") == len(parts)
    b = read_bag(bag)
    # every part read, in order, as one run (best effort over loopback: a loaded machine may lose a few).  Counted
    # from the first sample the recorder heard: DDS matches one side first, and a fresh-clone CI run on a loaded
    # machine lost the first 28 of 332 samples (0.28 s) while the recorder's side of the match was still pending
    got = list(b.joint_ns)
    assert got and got == sorted(got) and set(got) <= set(sent), (len(got), len(sent))
    first = sent.index(got[0])
    assert first < 100, f"the recorder heard nothing for {first} samples"  # (under 1 s: the parts below still split)
    assert len(got) >= 0.95 * len(sent[first:]), (len(got), len(sent), first)


def test_label_tool_publishes_the_key_pressed():
    import time

    from std_msgs.msg import String

    from rosutil import wait
    from transition_detector.nodes.common import LATCHED

    env = ros_env(8)
    proc = subprocess.Popen([sys.executable, "-m", "transition_detector.nodes.label"], env=env,
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    got = []
    try:
        with probe("observer_probe") as (node, ex):
            node.create_subscription(String, "/ground_truth/mode", lambda m: got.append(m.data), LATCHED)
            assert wait(ex, lambda: node.count_publishers("/ground_truth/mode") > 0, budget=20)
            time.sleep(0.5)
            proc.stdin.write("a")
            proc.stdin.flush()
            assert wait(ex, lambda: got == ["stair_ascent"], budget=10), got
            proc.stdin.write("dq")
            proc.stdin.flush()
            assert wait(ex, lambda: got == ["stair_ascent", "stair_descent"], budget=10), got
            out, _ = proc.communicate(timeout=15)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0
    assert "label stair_descent" in out
