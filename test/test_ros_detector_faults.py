"""The detector node fed bad stamps and bad configuration, in this process: the
node's callbacks get the wire bytes directly (no DDS), so each case is exact
and takes milliseconds.  Lifecycle cleanup goes through DDS in one process."""
import contextlib
import math
import random
import types

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402

import msg_bridge as mb  # noqa: E402
from transition_detector import Detector  # noqa: E402
from transition_detector.config import default_config_path  # noqa: E402
from transition_detector.evaluation import replay  # noqa: E402
from transition_detector.recording import Recording  # noqa: E402
from transition_detector.synth import Subject, simulate  # noqa: E402

pytestmark = pytest.mark.timeout(60)

COURSE = "stand:1.5,walk:4,stairs_up:4,walk:4,stairs_down:4,walk:3"
T0 = 1_000_000_000


@pytest.fixture(scope="module")
def rec():
    return simulate(COURSE, Subject(name="faults", rate_hz=200.0), seed=5)


@contextlib.contextmanager
def detector(*params, args=None):
    from transition_detector.nodes.detector_node import DetectorNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=args)
    node = None
    try:
        node = DetectorNode(context=ctx, parameter_overrides=[Parameter("autostart", value=False), *params])
        yield node
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)


def _run(node):
    """Configure and activate; returns the list the transitions go to."""
    from rclpy.lifecycle import TransitionCallbackReturn

    assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS, node.config_error
    node.trigger_activate()
    from lifecycle_msgs.msg import TransitionEvent
    from rclpy.serialization import deserialize_message

    got = []

    def take(m):  # the node may publish a message built once, as its serialised bytes
        if isinstance(m, (bytes, bytearray, memoryview)):
            m = deserialize_message(bytes(m), TransitionEvent)
        got.append((m.timestamp, m.transition.label))

    node.tr_pub = types.SimpleNamespace(publish=take)
    node.mode_pub = types.SimpleNamespace(publish=lambda m: None)
    return got


def _joint(ns, thl, thr):
    from sensor_msgs.msg import JointState

    m = JointState(name=["left_hip", "right_hip"], position=[math.radians(thl), math.radians(thr)])
    m.header.stamp.sec, m.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    return serialize_message(m)


def _load(ns, n):
    from geometry_msgs.msg import WrenchStamped

    m = WrenchStamped()
    m.header.stamp.sec, m.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
    m.wrench.force.z = float(n)
    return serialize_message(m)


def _feed(node, rec, stamp=lambda i, ns: ns, extra=None, skip=()):
    for i, (t, thl, thr, ll, lr) in enumerate(rec.rows()):
        if extra and i in extra:
            extra[i](node)
        if i in skip:
            continue
        ns = stamp(i, int(round(t * 1e9)) + T0)
        node.on_load(0, _load(ns, ll))
        node.on_load(1, _load(ns, lr))
        node.on_joints(_joint(ns, thl, thr))


def _offline(rec):
    return [(int(round(t.t_s * 1e9)) + T0, t.name) for t in replay(rec, Detector.from_yaml()).transitions]


def test_a_single_future_stamp_is_dropped_and_detection_goes_on(rec):
    want = _offline(rec)
    assert len(want) == 4
    with detector() as node:
        got = _run(node)
        bad = {i: (lambda n, s=s: n.on_joints(_joint(s, 5.0, 5.0)))
               for i, s in ((500, 10**18), (2500, 2**31 * 10**9 - 1))}  # 1e9 s; the last second of int32
        _feed(node, rec, extra=bad)
        _, _, v = node.diagnostic_values()
        assert got == want  # every transition, at the same sample stamps as offline
        assert v["rejected_stamp_jump"] == 2 and v["rejected_time_not_increasing"] == 0
        assert v["pending_max"] <= 3 and v["pending"] <= 1  # the queue never blocked
        assert node.det.stale is False and v["mode"] == "walk"


def test_a_negative_stamp_is_rejected_and_counted(rec):
    with detector() as node:
        got = _run(node)

        def negative(n):
            n.on_load(0, _load(-5 * 10**9, 300.0))
            n.on_joints(_joint(-5 * 10**9, 5.0, 5.0))
            n.on_joints(_joint(-1, 5.0, 5.0))

        _feed(node, rec, extra={700: negative})
        _, _, v = node.diagnostic_values()
        assert v["rejected_negative_stamp"] == 3
        assert got == _offline(rec)


@pytest.mark.parametrize("step_s", [3600.0, -3600.0, -1.0])
def test_a_stepped_sensor_clock_is_adopted_and_the_mode_is_fresh_within_resync_s(rec, step_s):
    k = 700  # 3.5 s into the course, walking
    step = int(step_s * 1e9)
    with detector() as node:
        got = _run(node)
        _feed(node, rec, stamp=lambda i, ns: ns + 10**13 + (step if i >= k else 0))
        _, _, v = node.diagnostic_values()
        assert v["time_base_changes"] == 1 and v["rejected_time_not_increasing"] == 0
        assert v["held_samples"] == 0 and v["rejected_stamp_jump"] == 0
        # the core saw a gap of 2 * max_gap_s at the step, then every sample
        t = rec.t_s.copy()
        t[k:] += t[k - 1] + 0.2 - t[k]
        shifted = Recording(t, rec.thigh_left_deg, rec.thigh_right_deg, rec.load_left_n, rec.load_right_n)
        want = [x.name for x in replay(shifted, Detector.from_yaml()).transitions]
        assert [name for _, name in got] == want == [n for _, n in _offline(rec)]
        assert node.det.stale is False


def test_a_future_first_sample_does_not_hold_the_stream(rec):
    with detector() as node:
        got = _run(node)
        _feed(node, rec, extra={0: lambda n: n.on_joints(_joint(10**18, 5.0, 5.0))})
        _, _, v = node.diagnostic_values()
        assert v["time_base_changes"] == 1  # the stream's own time base wins over the first sample
        assert [name for _, name in got] == [n for _, n in _offline(rec)]


def test_pending_queue_is_bounded_when_loads_never_come():
    from transition_detector.nodes.detector_node import _PENDING_MAX

    with detector(Parameter("load_wait_s", value=1.0)) as node:
        _run(node)
        for i in range(3 * _PENDING_MAX):  # joint samples only: every one waits for loads
            node.on_joints(_joint(T0 + i * 100_000, 5.0, 5.0))  # 10 kHz: within load_wait_s
        assert len(node.pending) <= _PENDING_MAX + 1
        assert node.stale_loads >= 2 * _PENDING_MAX - 1


def test_seeded_fuzz_of_stamps_and_values_never_raises():
    rng = random.Random(4)
    specials = [0, -1, 2**31 * 10**9 - 1, -(2**31) * 10**9, 10**18]
    with detector() as node:
        _run(node)
        ns = T0
        for i in range(20_000):
            r = rng.random()
            if r < 0.02:
                s = rng.choice(specials)
            elif r < 0.04:
                s = ns + rng.randrange(-10**10, 10**12)
            else:
                ns += rng.choice((5_000_000, 5_000_000, 5_000_000, 1, 0, 200_000_000))
                s = ns
            a = rng.choice((5.0, -200.0, 1e308, float("nan"), 20.0)) if rng.random() < 0.05 else rng.uniform(-20, 60)
            node.on_load(i % 2, _load(s, rng.uniform(-10, 900)))
            node.on_joints(_joint(s, a, rng.uniform(-20, 60)))
            if rng.random() < 0.01:
                node.on_joints(bytes(rng.randrange(256) for _ in range(rng.randrange(40))))
        lvl, msg, v = node.diagnostic_values()
        assert len(node.pending) <= 1000 and len(node.held) <= 20_000
        assert v["bad_messages"] > 0 and v["rejected_negative_stamp"] > 0


# -- configuration -------------------------------------------------------------

def _thresholds(tmp_path, **detector_values):
    """A copy of the packaged config folder (thresholds and the models beside them),
    with detector values changed."""
    import shutil

    import yaml

    d = tmp_path / "cfg"
    shutil.copytree(default_config_path().parent, d)
    p = d / "thresholds.yaml"
    doc = yaml.safe_load(p.read_text())
    doc["detector"] = {**(doc.get("detector") or {}), **detector_values}
    p.write_text(yaml.safe_dump(doc))
    return p


def test_the_thresholds_files_detector_section_is_honoured(tmp_path):
    p = _thresholds(tmp_path, sit_boundary_deg=40.0, contact_on_n=55.0)
    with detector(Parameter("thresholds_file", value=str(p))) as node:
        _run(node)
        ev = node.det.config.events
        assert (ev.sit_boundary_deg, ev.contact_on_n) == (40.0, 55.0)
        # the parameters read back what is in force
        assert node.get_parameter("sit_boundary_deg").value == 40.0
        assert node.get_parameter("contact_on_n").value == 55.0


def test_explicit_parameters_override_the_file_and_nothing_else_does(tmp_path):
    p = _thresholds(tmp_path, sit_boundary_deg=40.0, contact_on_n=55.0)
    with detector(Parameter("thresholds_file", value=str(p)), Parameter("sit_boundary_deg", value=42.0)) as node:
        _run(node)
        ev = node.det.config.events
        assert (ev.sit_boundary_deg, ev.contact_on_n) == (42.0, 55.0)
    # the same through --ros-args -p on the command line
    with detector(Parameter("thresholds_file", value=str(p)),
                  args=["--ros-args", "-p", "contact_on_n:=60.0"]) as node:
        _run(node)
        ev = node.det.config.events
        assert (ev.sit_boundary_deg, ev.contact_on_n) == (40.0, 60.0)
        # set later through the parameter service: honoured at the next configure
        node.set_parameters([Parameter("sit_boundary_deg", value=44.0)])
        node.trigger_deactivate()
        node.trigger_cleanup()
        _run(node)
        assert node.det.config.events.sit_boundary_deg == 44.0


def test_an_out_of_range_value_in_the_file_fails_configure_with_its_name(tmp_path):
    from rclpy.lifecycle import TransitionCallbackReturn

    p = _thresholds(tmp_path, sit_boundary_deg=500.0)
    with detector(Parameter("thresholds_file", value=str(p))) as node:
        assert node.trigger_configure() == TransitionCallbackReturn.FAILURE
        assert "sit_boundary_deg" in node.config_error and "\n" not in node.config_error


@pytest.mark.parametrize("text", ["detector: [1, 2]\n", "detector: {sit_boundary_deg: 500}\n", "{{{: :\n  - ]",
                                  None])
def test_a_malformed_thresholds_file_prints_one_line_and_exits_2(tmp_path, text):
    import subprocess
    import sys

    from rosutil import ros_env

    p = tmp_path / "bad.yaml"
    if text is not None:
        p.write_text(text)
    out = subprocess.run([sys.executable, "-m", "transition_detector.nodes.detector_node", "--ros-args",
                          "-p", f"thresholds_file:={p}"], env=ros_env(30), capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2, out.stdout + out.stderr
    lines = [x for x in out.stderr.splitlines() if x.startswith("detector: error:")]
    assert len(lines) == 1 and str(p) in lines[0], out.stderr
    assert "Traceback" not in out.stdout + out.stderr


# -- lost samples ----------------------------------------------------------------

def test_stamp_gaps_count_missing_samples_per_topic(rec):
    lost = {100, 101, 102, 900, 1500}
    with detector() as node:
        _run(node)
        _feed(node, rec, skip=lost)
        _, _, v = node.diagnostic_values()
        assert v["received_ewalk_joint_states"] == len(rec) - len(lost)
        assert v["missing_ewalk_joint_states"] == len(lost) and v["gaps_ewalk_joint_states"] == 3
        assert v["expected_ewalk_joint_states"] == len(rec)
        assert v["nominal_rate_hz_ewalk_joint_states"] == "200.0"
        assert v["missing_ewalk_insole_left"] == len(lost)


def test_the_detectors_fault_names_go_to_diagnostics():
    from diagnostic_msgs.msg import DiagnosticStatus

    with detector() as node:
        _run(node)
        for i in range(10):
            node.on_joints(_joint(T0 + i * 5_000_000, 5.0, 5.0))
        node.det = types.SimpleNamespace(**{k: getattr(node.det, k) for k in ("rejected", "mode", "stale")},
                                         active_faults=("insole_left_stuck",), fault_counts={"insole_left_stuck": 3})
        lvl, msg, v = node.diagnostic_values()
        assert v["active_faults"] == "insole_left_stuck" and v["fault_insole_left_stuck"] == 3
        assert lvl == DiagnosticStatus.WARN and "insole_left_stuck" in msg


# -- lifecycle -------------------------------------------------------------------

def test_cleanup_destroys_what_configure_made_and_a_second_configure_processes_each_sample_once():
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    from rosutil import ros_env, wait
    from transition_detector.nodes.common import DIAG

    ros_env(31)
    with detector(Parameter("executor", value="single")) as node:
        probe = rclpy.create_node("lifecycle_probe", context=node.context)
        ex = SingleThreadedExecutor(context=node.context)
        ex.add_node(node)
        ex.add_node(probe)
        pj = probe.create_publisher(JointState, "/ewalk/joint_states", qos_profile_sensor_data)
        pl = probe.create_publisher(WrenchStamped, "/ewalk/insole/left", qos_profile_sensor_data)
        pr = probe.create_publisher(WrenchStamped, "/ewalk/insole/right", qos_profile_sensor_data)
        probe.create_subscription(DiagnosticArray, "/diagnostics", lambda m: None, DIAG)
        pubs = (pj, pl, pr)

        def matched(n):
            return lambda: all(p.get_subscription_count() == n for p in pubs) and \
                probe.count_publishers("/locomotion/mode") == n

        node.trigger_configure()
        node.trigger_activate()
        assert wait(ex, matched(1), budget=15)
        node.trigger_deactivate()
        node.trigger_cleanup()
        assert node.det is None and node.mode_pub is None and node._subs == []
        assert wait(ex, matched(0), budget=15), [p.get_subscription_count() for p in pubs]
        node.trigger_configure()
        node.trigger_activate()
        assert wait(ex, matched(1), budget=15), [p.get_subscription_count() for p in pubs]

        def send(i):
            ns = T0 + i * 5_000_000
            pl.publish(mb.load_to_wrench(ns, 300.0))
            pr.publish(mb.load_to_wrench(ns, 300.0))
            pj.publish(mb.thighs_to_joint_state(ns, 5.0, 5.0))

        i = 0
        while node.processed == 0 and i < 2000:  # until the subscriptions match the probe's writers
            send(i)
            wait(ex, lambda: node.processed > 0, budget=0.01)
            i += 1
        base, n = node.processed, 200
        for k in range(i, i + n):
            send(k)
            ex.spin_once(timeout_sec=0.001)
        wait(ex, lambda: node.processed >= base + n, budget=5)
        _, _, v = node.diagnostic_values()
        assert node.processed - base <= n and node.processed - base >= 0.9 * n, (node.processed - base, n)
        assert v["rejected_time_not_increasing"] == 0  # each sample processed once, not twice
        node.trigger_deactivate()
        node.trigger_shutdown()
        assert node._subs == [] and node.mode_pub is None
        probe.destroy_node()
