"""Fault injection through ROS: bad stamps, bad lifecycle requests, a full disk,
lost samples, signals.  Each test starts real node processes on loopback and
waits for matching (never a fixed sleep for it)."""
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("rclpy")

from rclpy.qos import qos_profile_sensor_data  # noqa: E402

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

import msg_bridge as mb  # noqa: E402
from rosutil import probe, ros_env, start, stop, wait, warm_up  # noqa: E402
from transition_detector.nodes.common import DIAG  # noqa: E402

pytestmark = pytest.mark.timeout(120)


def _values(diags, name):
    for d in reversed(diags):
        for s in d.status:
            if s.name == name:
                return {kv.key: kv.value for kv in s.values}, s
    return {}, None


def test_recorder_on_a_full_disk_bounds_its_queue_reports_and_exits_fast(tmp_path):
    import resource

    from transition_detector.bagio import read_bag
    from transition_detector.nodes.recorder import QUEUE_MAX

    env = ros_env(21)
    bag = tmp_path / "bag"
    rec = start("recorder", env, f"output:={bag}", "flush_interval_s:=0.1", "compression:=none")
    diags = []
    sent = set()
    try:
        with probe("filler") as (node, ex):
            pub = node.create_publisher(JointState, "/ewalk/joint_states", qos_profile_sensor_data)
            node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, DIAG)
            assert wait(ex, lambda: pub.get_subscription_count() > 0), "recorder never subscribed"

            def written():
                v, _ = _values(diags, "transition_detector: recorder")
                return int(v.get("messages_ewalk_joint_states", 0))

            k = 0
            while written() == 0 and k < 900:  # warm up: until the recorder has written one
                ns = 100_000_000 + k * 1_000_000
                pub.publish(mb.thighs_to_joint_state(ns, 10.0, -5.0))
                sent.add(ns)
                wait(ex, lambda: written() > 0, budget=0.05)
                k += 1
            assert written() > 0, "the recorder never wrote a sample"
            part = bag / "part_0000" / "part_0000.mcap"
            # the disk is full 20 kB further on: writes beyond it fail with EFBIG
            limit = part.stat().st_size + 20_000
            resource.prlimit(rec.pid, resource.RLIMIT_FSIZE, (limit, limit))
            for i in range(3000):  # ~300 kB of joint states
                ns = 1_000_000_000 + i * 1_000_000
                pub.publish(mb.thighs_to_joint_state(ns, 10.0, -5.0))
                sent.add(ns)
                if i % 50 == 0:
                    ex.spin_once(timeout_sec=0.005)

            def reported():
                v, st = _values(diags, "transition_detector: recorder")
                return st is not None and st.level == b"\x02" and int(v.get("dropped", 0)) > 0

            assert wait(ex, reported, budget=15), _values(diags, "transition_detector: recorder")
            v, st = _values(diags, "transition_detector: recorder")
            assert "write failed" in st.message and "dropped" in st.message, st.message
            assert int(v["queue_max"]) <= QUEUE_MAX
            assert int(v["received_ewalk_joint_states"]) >= int(v["messages_ewalk_joint_states"])
        t0 = time.monotonic()
        rec.send_signal(signal.SIGINT)
        out, _ = rec.communicate(timeout=20)
        took = time.monotonic() - t0
    finally:
        if rec.poll() is None:
            rec.kill()
            rec.communicate()
    assert took < 5.0, took
    assert rec.returncode == 1, out
    assert "Traceback" not in out, out
    assert "recorder: error: writing" in out and "messages dropped" in out, out
    assert part.stat().st_size <= limit
    b = read_bag(bag)  # what was written stays readable
    got = set(b.joint_ns.tolist())
    assert got <= sent and len(got) >= 20, len(got)


def test_invalid_lifecycle_requests_get_an_error_reply_and_the_node_keeps_running():
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState, GetState

    env = ros_env(22)
    proc = start("detector_node", env)  # autostart: configured and active
    diags = []
    try:
        with probe("bad_supervisor") as (node, ex):
            change = node.create_client(ChangeState, "/transition_detector/change_state")
            get = node.create_client(GetState, "/transition_detector/get_state")
            node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, DIAG)
            assert wait(ex, lambda: change.service_is_ready() and get.service_is_ready(), budget=20)

            def call(client, req):
                fut = client.call_async(req)
                assert wait(ex, fut.done, budget=10), "no reply"
                return fut.result()

            assert wait(ex, lambda: call(get, GetState.Request()).current_state.label == "active", budget=10)
            for t in (Transition(id=Transition.TRANSITION_ACTIVATE), Transition(id=Transition.TRANSITION_CONFIGURE),
                      Transition(id=99), Transition(label="bogus"), Transition(label="configure")):
                assert call(change, ChangeState.Request(transition=t)).success is False, t
                assert proc.poll() is None, stop(proc)
            assert call(get, GetState.Request()).current_state.label == "active"
            # a negative stamp (sec < 0) and a future one are counted, the node stays up
            pj = node.create_publisher(JointState, "/ewalk/joint_states", qos_profile_sensor_data)
            pl = node.create_publisher(WrenchStamped, "/ewalk/insole/left", qos_profile_sensor_data)
            pr = node.create_publisher(WrenchStamped, "/ewalk/insole/right", qos_profile_sensor_data)
            assert wait(ex, lambda: min(p.get_subscription_count() for p in (pj, pl, pr)) > 0)
            ns = warm_up(ex, pj, pl, pr, diags)
            neg = mb.thighs_to_joint_state(0, 5.0, 5.0)
            neg.header.stamp.sec = -5
            fut = mb.thighs_to_joint_state(0, 5.0, 5.0)
            fut.header.stamp.sec = 2**31 - 1
            for _ in range(3):
                pj.publish(neg)
                pj.publish(fut)
                for _ in range(3):
                    ns += 1_000_000
                    pl.publish(mb.load_to_wrench(ns, 0.0))
                    pr.publish(mb.load_to_wrench(ns, 0.0))
                    pj.publish(mb.thighs_to_joint_state(ns, 5.0, 5.0))
                ex.spin_once(timeout_sec=0.01)

            def counted():
                v, _ = _values(diags, "transition_detector: detector")
                return int(v.get("rejected_negative_stamp", 0)) >= 1 and int(v.get("rejected_stamp_jump", 0)) >= 1

            assert wait(ex, counted, budget=10), _values(diags, "transition_detector: detector")
            assert call(change, ChangeState.Request(
                transition=Transition(id=Transition.TRANSITION_DEACTIVATE))).success is True
            assert proc.poll() is None
    finally:
        out = stop(proc)
    assert "Traceback" not in out and "RCLError" not in out, out


def test_a_second_sigint_while_stopping_is_no_traceback():
    """The terminal's Ctrl-C and the demo's own SIGINT reach the bridge together."""
    from rclpy.qos import qos_profile_sensor_data

    env = ros_env(23)
    for _ in range(3):
        bridge = start("sensor_bridge", env, "start_delay_s:=0.0", "wait_for_subscribers:=0", "rate_hz:=1000.0")
        try:
            got = []
            with probe("sig_probe") as (node, ex):
                node.create_subscription(JointState, "/ewalk/joint_states", got.append, qos_profile_sensor_data)
                assert wait(ex, lambda: len(got) > 10, budget=20), "the bridge never published"
            bridge.send_signal(signal.SIGINT)
            time.sleep(0.01)  # the second signal of a Ctrl-C in the demo, 10 ms later
            if bridge.poll() is None:
                bridge.send_signal(signal.SIGINT)
            out, _ = bridge.communicate(timeout=20)
        finally:
            if bridge.poll() is None:
                bridge.kill()
                bridge.communicate()
        assert "Traceback" not in out and "RCLError" not in out, out
        assert bridge.returncode == 0, out


_SIGNAL_IN_CPP = """
import signal, sys
from transition_detector.nodes.common import _stop_once, run_node

class Node:
    def destroy_node(self):
        pass

def body(node):
    if sys.argv[1] == "signal":
        try:
            # the Python handler running before rclpy's signal thread has shut the context down (a race)
            _stop_once(signal.SIGINT, None)
        except KeyboardInterrupt:
            # what pybind11 makes of it when the signal lands inside rclpy's C++ (a take_message)
            raise RuntimeError("Unable to convert call argument '0' to Python object")
    raise RuntimeError("a real bug")

sys.exit(run_node("probe", Node, body, ["probe"]))
"""


def test_the_stop_signal_landing_inside_rclpys_cpp_is_a_clean_stop_and_a_real_error_is_not():
    """CI once saw the bridge print a traceback at SIGINT: the signal handler's KeyboardInterrupt raised while
    rclpy's C++ was converting a message came out of pybind11 as RuntimeError, with rclpy.ok() still true."""
    env = ros_env(26)
    stopped = subprocess.run([sys.executable, "-c", _SIGNAL_IN_CPP, "signal"], env=env, capture_output=True,
                             text=True, timeout=60)
    assert stopped.returncode == 0 and "Traceback" not in stopped.stderr, stopped.stderr
    bug = subprocess.run([sys.executable, "-c", _SIGNAL_IN_CPP, "bug"], env=env, capture_output=True,
                         text=True, timeout=60)
    assert bug.returncode == 1 and "a real bug" in bug.stderr, bug.stderr


_SIGNAL_IN_RCLPY = """
import signal, sys
from rclpy.task import Future
from transition_detector.nodes import common

frames = []
fut = Future()
fut.add_done_callback(lambda f: frames.append(sys._getframe(1)))
fut.set_result(None)  # no executor: rclpy's Future calls the callback itself
inside = frames[0]
assert inside.f_code.co_filename.endswith("task.py"), inside.f_code.co_filename
assert common._inside_rclpy(inside)
assert not common._inside_rclpy(sys._getframe())
common._stop_once(signal.SIGINT, inside)  # the signal landing inside rclpy: nothing raised there
assert common._STOP_SIGNALLED.is_set()
assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN and signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
print("went on")
"""


def test_the_stop_signal_landing_inside_rclpys_python_raises_nothing_there():
    """CI saw the bridge print "Exception ignored in Future.__del__ ... 'Task' object has no attribute
    '_exception'" at SIGINT: the handler's KeyboardInterrupt had interrupted an executor's Task half way
    through Future.__init__.  Inside rclpy's Python code the handler now only marks the stop (rclpy's own
    handler shuts the context down, which ends the node's loop); in the node's own code it still raises."""
    env = ros_env(27)
    run = subprocess.run([sys.executable, "-c", _SIGNAL_IN_RCLPY], env=env, capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 0 and "went on" in run.stdout, run.stdout + run.stderr


def test_a_4x_replay_waits_for_its_subscriber(tmp_path):
    from rclpy.qos import QoSProfile, qos_profile_sensor_data

    from transition_detector.recording import write_csv
    from transition_detector.synth import Subject, simulate

    rec = simulate("stand:2,walk:4", Subject(name="r", rate_hz=200.0), seed=1)
    csv = write_csv(rec, tmp_path / "r.csv")
    env = ros_env(24)
    bridge = start("sensor_bridge", env, "driver:=replay", f"replay_file:={csv}", "speed:=4.0")
    got, diags = [], []
    try:
        # a subscriber that comes late (1.5 s after the bridge has loaded the file)
        t0 = time.monotonic()
        line = bridge.stdout.readline()
        while "replay:" not in line and time.monotonic() - t0 < 30:
            line = bridge.stdout.readline()
        time.sleep(1.5)
        with probe("late_subscriber") as (node, ex):
            # the sensor QoS (best effort), with a reader queue deep enough for the whole replay: what is
            # measured is the bridge's delivery, not this probe being descheduled for a few ms at 800 Hz
            deep = QoSProfile(depth=2000, reliability=qos_profile_sensor_data.reliability,
                              durability=qos_profile_sensor_data.durability, history=qos_profile_sensor_data.history)
            node.create_subscription(JointState, "/ewalk/joint_states", got.append, deep)
            node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, DIAG)

            def finished():
                v, _ = _values(diags, "transition_detector: sensor_bridge")
                return v.get("finished") == "True"

            assert wait(ex, finished, budget=30), "the replay never finished"
            # the last samples may still be on their way when the diagnostics say finished: take them too
            # (CI once missed the replay's last 0.1 s)
            n = -1
            while n != len(got):
                n = len(got)
                wait(ex, lambda: len(got) > n, budget=0.5)
            v, _ = _values(diags, "transition_detector: sensor_bridge")
        out = stop(bridge)
    finally:
        if bridge.poll() is None:
            bridge.kill()
    published = int(v["published_ewalk_joint_states"])
    assert published == len(rec), v
    # nothing lost at the start (the bug: the first 2.6 s went before the subscriber matched); best-effort
    # delivery at 4x on a loaded 2-core machine may still drop a few percent later on
    # (stamps are start + recording time, so the received span shows whether the start was lost)
    stamps = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in got]
    assert stamps and max(stamps) - min(stamps) >= rec.duration_s - 0.5, (len(got), published, out)
    assert len(got) >= 0.90 * published, (len(got), published, out)


def _children(pid):
    import glob

    kids = set()
    for f in glob.glob(f"/proc/{pid}/task/*/children"):
        try:
            kids |= {int(x) for x in open(f).read().split()}
        except OSError:
            pass
    return kids


def _alive(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            return "State:\tZ" not in f.read()
    except OSError:
        return False


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _demo(tmp_path, *args):
    env = ros_env(25)
    # started as a background job of a non-interactive shell would be (CI, a launch script): SIGINT ignored,
    # which Python then leaves alone; the demo must still stop on it
    return subprocess.Popen([sys.executable, "-m", "transition_detector.cli", "demo", "--out", str(tmp_path / "d"),
                             *args], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True, preexec_fn=_ignore_sigint)


def _wait_for_course(demo):
    lines = []
    end = time.monotonic() + 60
    while time.monotonic() < end:
        line = demo.stdout.readline()
        if not line:
            break
        lines.append(line)
        if line.startswith("course:"):
            return lines
    raise AssertionError("".join(lines))


@pytest.mark.parametrize("sig,rc", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_stopping_the_demo_stops_its_three_nodes_cleanly(tmp_path, sig, rc):
    import os

    demo = _demo(tmp_path)
    try:
        _wait_for_course(demo)
        kids = _children(demo.pid)
        assert len(kids) == 3, kids
        os.killpg(demo.pid, sig)  # as a terminal or a supervisor would: the demo's process group
        out, _ = demo.communicate(timeout=40)
    finally:
        if demo.poll() is None:
            demo.kill()
            demo.communicate()
    assert demo.returncode == rc, out
    assert not [k for k in kids if _alive(k)], "nodes left running"
    logs = tmp_path / "d" / "logs"
    for name in ("sensor_bridge", "detector", "recorder"):
        text = (logs / f"{name}.log").read_text()
        assert "Traceback" not in text and "RCLError" not in text, (name, text)


def test_the_demo_reports_published_vs_received_and_refuses_to_overwrite_its_bag(tmp_path):
    demo = _demo(tmp_path, "--course", "stand:1.5,walk:3,stairs_up:4,walk:3", "--speed", "2")
    out, _ = demo.communicate(timeout=120)
    assert demo.returncode == 0, out
    rows = {ln.split()[0]: ln.split()[1:] for ln in out.splitlines() if ln.strip().startswith("/ewalk/")}
    assert set(rows) == {"/ewalk/joint_states", "/ewalk/insole/left", "/ewalk/insole/right"}, out
    for topic, (published, detector, recorder, *missing) in rows.items():
        assert int(published) > 1000 and int(detector) >= 0.98 * int(published), out
        assert int(recorder) >= 0.98 * int(published), out
    bag = tmp_path / "d" / "bag"
    before = sorted(p.name for p in bag.rglob("*"))
    again = _demo(tmp_path)
    out2, _ = again.communicate(timeout=60)
    assert again.returncode == 2, out2
    assert "exists and is not empty" in out2 and "Traceback" not in out2
    assert sorted(p.name for p in bag.rglob("*")) == before  # nothing deleted
