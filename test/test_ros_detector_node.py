"""The detector node in its own process, fed over DDS on loopback."""
import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data  # noqa: E402

from geometry_msgs.msg import WrenchStamped  # noqa: E402
from lifecycle_msgs.msg import TransitionEvent  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import String  # noqa: E402

import msg_bridge as mb  # noqa: E402
from transition_detector import Detector, load_config  # noqa: E402
from transition_detector.evaluation import replay  # noqa: E402
from transition_detector.synth import Subject, simulate  # noqa: E402

pytestmark = pytest.mark.timeout(120)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


from rosutil import probe, ros_env, start, stop, wait  # noqa: E402


def test_detector_node_across_processes_matches_offline_replay():
    env = ros_env(0)
    rec = simulate("stand:1.5,walk:4,stairs_up:4,walk:4,stairs_down:4,walk:3", Subject(name="ros", rate_hz=200.0),
                   seed=5)
    offline = replay(rec, Detector.from_yaml()).transitions
    assert [t.name for t in offline] == ["walk_to_stair_ascent", "stair_ascent_to_walk",
                                         "walk_to_stair_descent", "stair_descent_to_walk"]
    proc = subprocess.Popen([sys.executable, "-m", "transition_detector.nodes.detector_node"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        with probe("feeder") as (node, ex):
            pj = node.create_publisher(JointState, "/ewalk/joint_states", qos_profile_sensor_data)
            pl = node.create_publisher(WrenchStamped, "/ewalk/insole/left", qos_profile_sensor_data)
            pr = node.create_publisher(WrenchStamped, "/ewalk/insole/right", qos_profile_sensor_data)
            got, modes = [], []
            node.create_subscription(TransitionEvent, "/locomotion/transition", got.append,
                                     QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
            node.create_subscription(String, "/locomotion/mode", lambda m: modes.append(m.data), LATCHED)
            assert wait(ex, lambda: pj.get_subscription_count() > 0 and pl.get_subscription_count() > 0
                         and pr.get_subscription_count() > 0 and node.count_publishers("/locomotion/mode") > 0), \
                "detector node never matched"
            assert wait(ex, lambda: modes == ["walk"]), modes  # latched initial mode
            from diagnostic_msgs.msg import DiagnosticArray

            from rosutil import warm_up

            diags = []
            node.create_subscription(DiagnosticArray, "/diagnostics", diags.append,
                                     QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
            warm_up(ex, pj, pl, pr, diags)  # stamps < 0.6 s; the recording starts at 1 s (a gap: fresh events)
            t_start = time.monotonic()
            for i, (t, thl, thr, ll, lr) in enumerate(rec.rows()):
                ns = int(round(t * 1e9)) + 1_000_000_000
                pl.publish(mb.load_to_wrench(ns, ll))
                pr.publish(mb.load_to_wrench(ns, lr))
                pj.publish(mb.thighs_to_joint_state(ns, thl, thr))
                # 4x real time, pacing against the wall clock
                while time.monotonic() - t_start < t / 4:
                    ex.spin_once(timeout_sec=0.0005)
            assert wait(ex, lambda: len(got) >= len(offline), budget=10.0)
            live = [(m.timestamp, m.transition.label) for m in got]
            want = [(int(round(t.t_s * 1e9)) + 1_000_000_000, t.name) for t in offline]
            # loads are paired with joint samples by stamp: the same transitions at the same sample stamps
            assert live == want
            assert modes[-1] == "walk" and len(modes) == 1 + len(offline)
            # a late subscriber gets the current mode
            late = []
            node2 = rclpy.create_node("late", context=node.context)
            ex.add_node(node2)
            node2.create_subscription(String, "/locomotion/mode", lambda m: late.append(m.data), LATCHED)
            assert wait(ex, lambda: late == ["walk"])
    finally:
        stop(proc)
    assert proc.returncode is not None


def _diag_values(diags, name="transition_detector: detector"):
    for d in reversed(diags):
        for s in d.status:
            if s.name == name:
                return {kv.key: kv.value for kv in s.values}
    return {}


def test_bad_messages_are_counted_and_the_node_keeps_running():
    import math

    from diagnostic_msgs.msg import DiagnosticArray

    env = ros_env(5)
    proc = start("detector_node", env)
    diags = []
    try:
        with probe("bad_feeder") as (node, ex):
            pj = node.create_publisher(JointState, "/ewalk/joint_states", qos_profile_sensor_data)
            pl = node.create_publisher(WrenchStamped, "/ewalk/insole/left", qos_profile_sensor_data)
            pr = node.create_publisher(WrenchStamped, "/ewalk/insole/right", qos_profile_sensor_data)
            node.create_subscription(DiagnosticArray, "/diagnostics", diags.append,
                                     QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
            assert wait(ex, lambda: pj.get_subscription_count() > 0 and pl.get_subscription_count() > 0
                         and pr.get_subscription_count() > 0)
            from rosutil import warm_up

            warm_up(ex, pj, pl, pr, diags)
            wrong = JointState(name=["knee", "ankle"], position=[0.1, 0.2])
            wrong.header.stamp = mb.ns_to_time(2_000_000_000)
            stamps = [1_000_000_000 + i * 5_000_000 for i in range(40)]
            stamps[20], stamps[21] = stamps[21], stamps[20]  # unsorted
            for i, ns in enumerate(stamps):
                pl.publish(mb.load_to_wrench(ns, 300.0))
                pr.publish(mb.load_to_wrench(ns, 300.0))
                pj.publish(mb.thighs_to_joint_state(ns, math.nan if i == 10 else 5.0, 5.0))
                if i == 5:
                    pj.publish(wrong)
                ex.spin_once(timeout_sec=0.005)
            ok = lambda: (v := _diag_values(diags)) and int(v.get("bad_messages", 0)) >= 1 \
                and int(v.get("rejected_not_finite", 0)) >= 1 and int(v.get("rejected_time_not_increasing", 0)) >= 1  # noqa
            assert wait(ex, ok, budget=10), _diag_values(diags)
            assert proc.poll() is None
    finally:
        out = stop(proc)
    assert "Traceback" not in out


def test_lifecycle_configure_activate_deactivate_through_the_standard_service():
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState, GetState

    env = ros_env(6)
    proc = start("detector_node", env, "autostart:=false")
    modes = []
    try:
        with probe("supervisor") as (node, ex):
            node.create_subscription(String, "/locomotion/mode", lambda m: modes.append(m.data), LATCHED)
            change = node.create_client(ChangeState, "/transition_detector/change_state")
            get = node.create_client(GetState, "/transition_detector/get_state")
            assert wait(ex, lambda: change.service_is_ready() and get.service_is_ready(), budget=20)

            def call(client, req):
                fut = client.call_async(req)
                assert wait(ex, fut.done, budget=10)
                return fut.result()

            assert call(get, GetState.Request()).current_state.label == "unconfigured"
            assert modes == []
            for tid, label in ((Transition.TRANSITION_CONFIGURE, "inactive"), (Transition.TRANSITION_ACTIVATE, "active")):
                assert call(change, ChangeState.Request(transition=Transition(id=tid))).success
                assert call(get, GetState.Request()).current_state.label == label
            assert wait(ex, lambda: modes == ["walk"]), modes  # activation publishes the (latched) mode
            assert call(change, ChangeState.Request(transition=Transition(id=Transition.TRANSITION_DEACTIVATE))).success
            assert call(get, GetState.Request()).current_state.label == "inactive"
    finally:
        stop(proc)


def _started(proc, needle="activated", budget=30.0) -> str:
    """Read the node's output until ``needle`` (its log of activation); the lines read so far."""
    lines = []
    end = time.monotonic() + budget
    while time.monotonic() < end:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        if needle in line:
            return "".join(lines)
    raise AssertionError("node never logged " + needle + ":\n" + "".join(lines))


@pytest.mark.parametrize("sig_name", ["SIGINT", "SIGTERM"])
def test_the_wait_set_loop_stops_at_once_on_a_signal(sig_name):
    """The signal wakes the wait set: the node logs "loop stopped" (its stamp, wall clock) soon after the
    signal was sent and exits 0.  The figure is printed (``-s``); the assertion's bound is only that the loop
    reacts to the signal rather than to a timeout or not at all."""
    import re
    import signal

    env = ros_env(7)
    proc = start("detector_node", env)
    try:
        _started(proc)
        time.sleep(0.5)
        t0 = time.time()
        proc.send_signal(getattr(signal, sig_name))
        out, _ = proc.communicate(timeout=15)
        t_exit = time.time() - t0
    finally:
        stop(proc)
    m = re.search(r"\[(\d+\.\d+)\] \[transition_detector\]: loop stopped", out)
    assert m, out[-1000:]
    stopped_ms = (float(m.group(1)) - t0) * 1e3
    print(f"{sig_name}: loop stopped {stopped_ms:.1f} ms after the signal, process exited after {t_exit * 1e3:.0f} ms")
    assert proc.returncode == 0, out[-1000:]
    assert "Traceback" not in out
    assert stopped_ms < 1000.0


def test_mode_id_icf_debug_and_every_sample_outputs():
    """mode_id follows the mode strings (latched); with icf_debug each transition a classifier decided has its
    ICF event at its sample (value, cut, index); with debug_every_sample every processed sample has one
    TransitionEvent stamped with it (start = goal, no label) beside the real transitions."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import Vector3Stamped
    from std_msgs.msg import UInt8

    env = ros_env(8)
    rec = simulate("stand:1.5,walk:4,stairs_up:4,walk:4,stairs_down:4,walk:3", Subject(name="ros", rate_hz=200.0),
                   seed=5)
    offline = replay(rec, Detector.from_yaml()).transitions
    proc = start("detector_node", env, "icf_debug:=true", "debug_every_sample:=true")
    try:
        with probe("outputs") as (node, ex):
            pj = node.create_publisher(JointState, "/ewalk/joint_states", qos_profile_sensor_data)
            pl = node.create_publisher(WrenchStamped, "/ewalk/insole/left", qos_profile_sensor_data)
            pr = node.create_publisher(WrenchStamped, "/ewalk/insole/right", qos_profile_sensor_data)
            events, modes, ids, icf, diags = [], [], [], [], []
            node.create_subscription(TransitionEvent, "/locomotion/transition", events.append,
                                     QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE))
            node.create_subscription(String, "/locomotion/mode", lambda m: modes.append(m.data), LATCHED)
            node.create_subscription(UInt8, "/locomotion/mode_id", lambda m: ids.append(m.data), LATCHED)
            node.create_subscription(Vector3Stamped, "/locomotion/icf", icf.append,
                                     QoSProfile(depth=500, reliability=ReliabilityPolicy.RELIABLE))
            node.create_subscription(DiagnosticArray, "/diagnostics", diags.append,
                                     QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
            assert wait(ex, lambda: min(p.get_subscription_count() for p in (pj, pl, pr)) > 0
                         and node.count_publishers("/locomotion/icf") > 0), "detector node never matched"
            assert wait(ex, lambda: ids == [1] and modes == ["walk"]), (ids, modes)  # latched: walk = 1
            sent = _feed_until_every_sample_returns(ex, (pj, pl, pr), rec, events, diags)
    finally:
        stop(proc)
    run = [m for m in events if m.timestamp >= sent[0]]
    real = [m for m in run if m.transition.label]
    samples = [m for m in run if not m.transition.label]
    assert [(m.timestamp, m.transition.label) for m in real] == \
        [(int(round(t.t_s * 1e9)) + 1_000_000_000, t.name) for t in offline]
    assert all(m.start_state.id == m.goal_state.id for m in samples)
    # every sample once, in order (the first few may still be paired with the warm-up's loads)
    stamps = [m.timestamp for m in run]
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    assert set(stamps) <= set(sent) and len(stamps) >= len(sent) - 5
    # the mode as an integer, in step with the strings
    assert [mb.msg_to_mode(String(data=s)).value for s in modes] == ids
    assert ids[-1] == 1 and len(ids) == 1 + len(offline)
    _check_icf(icf, offline)


def _check_icf(icf: list, offline: list) -> None:
    """Each transition decided by a classifier has its ICF event: same stamp, its index, value and cut."""
    from transition_detector.modes import TRANSITIONS

    names = [s.name for s in TRANSITIONS]
    by_stamp = {}
    for m in icf:
        by_stamp.setdefault(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec, []).append(m)
    feature_of = {s.name: s.feature for s in TRANSITIONS}
    by_classifier = [tr for tr in offline if tr.feature == feature_of[tr.name]]  # not the level-step rule
    assert len(by_classifier) >= 2, offline
    # a W->SD met at a heel strike fires at the other foot's toe-off, up to descent_confirm_s later
    wait_ns = {"walk_to_stair_descent": int(load_config(None).events.descent_confirm_s * 1e9)}
    for tr in by_classifier:
        ns = int(round(tr.t_s * 1e9)) + 1_000_000_000
        hit = [m for at, ms in by_stamp.items() if ns - wait_ns.get(tr.name, 0) <= at <= ns for m in ms
               if m.header.frame_id.startswith(tr.name + "/") and m.vector.x == pytest.approx(tr.value)]
        assert len(hit) == 1, (tr, hit)
        m = hit[0]
        assert int(m.vector.z) == names.index(tr.name)
        assert m.header.frame_id == f"{tr.name}/{tr.feature}/{tr.leg}"
        assert m.vector.x == pytest.approx(tr.value) and m.vector.y == pytest.approx(tr.threshold)
    assert len(icf) > 3 * len(offline)  # the events that did not decide are there too


def _feed_until_every_sample_returns(ex, pubs, rec, events: list, diags: list) -> list:
    """Warm up until a debug sample comes back, then ``rec`` at 2x real time; the stamps sent."""
    pj, pl, pr = pubs
    # warm-up samples (still thighs, unloaded feet: no event) until one comes back as a debug sample
    ns = 100_000_000
    while not events and ns < 900_000_000:
        pl.publish(mb.load_to_wrench(ns, 0.0))
        pr.publish(mb.load_to_wrench(ns, 0.0))
        pj.publish(mb.thighs_to_joint_state(ns, 5.0, 5.0))
        wait(ex, lambda: bool(events), budget=0.02)
        ns += 1_000_000
    assert events, "no debug sample came back"
    assert wait(ex, lambda: _diag_values(diags).get("executor") == "waitset")
    t_start = time.monotonic()
    sent = []
    for t, thl, thr, ll, lr in rec.rows():
        ns = int(round(t * 1e9)) + 1_000_000_000
        sent.append(ns)
        pl.publish(mb.load_to_wrench(ns, ll))
        pr.publish(mb.load_to_wrench(ns, lr))
        pj.publish(mb.thighs_to_joint_state(ns, thl, thr))
        while time.monotonic() - t_start < t / 2:
            ex.spin_once(timeout_sec=0.0005)
    done = lambda: sum(1 for m in events if m.timestamp >= sent[0]) >= len(sent) - 5  # noqa: E731
    assert wait(ex, done, budget=20), (len(events), len(sent))
    wait(ex, lambda: False, budget=0.5)
    return sent


def test_a_deferred_step_queues_and_the_flush_publishes_what_the_step_published():
    """With ``defer_publish`` (the wait-set loop's setting) a step that emits a transition only queues it: nothing
    reaches a subscriber until ``flush_outbox()``, which then publishes byte for byte what the step itself
    published without it (TransitionEvent, mode, mode_id), for the same samples through a fresh detector."""
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions
    from std_msgs.msg import UInt8

    from transition_detector.nodes.detector_node import DetectorNode

    ros_env(14)
    rec = simulate("stand:1.5,walk:4,stairs_up:4,walk:4,stairs_down:4,walk:3", Subject(name="ros", rate_hz=200.0),
                   seed=5)
    wires = _wires(rec)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    try:
        det_node = DetectorNode(context=ctx, parameter_overrides=[Parameter("autostart", value=False)])
        assert det_node.trigger_configure().name == "SUCCESS"
        det_node.trigger_activate()
        with probe("deferred") as (node, ex):
            deep = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
            got = {"tr": [], "mode": [], "id": []}
            node.create_subscription(TransitionEvent, "/locomotion/transition", got["tr"].append,
                                     QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE), raw=True)
            node.create_subscription(String, "/locomotion/mode", got["mode"].append, deep, raw=True)
            node.create_subscription(UInt8, "/locomotion/mode_id", got["id"].append, deep, raw=True)
            assert wait(ex, lambda: len(got["mode"]) == 1 and len(got["id"]) == 1), got  # latched: walk
            runs = {}
            for defer in (False, True):
                det_node.defer_publish = defer
                det_node.det = type(det_node.det)(det_node.det.config, backend=det_node.det.backend)
                det_node._reset_stream()
                n0 = {k: len(v) for k, v in got.items()}
                for ns, wl, wr, wj in wires:
                    det_node.on_load_left(wl)
                    det_node.on_load_right(wr)
                    before, source, n_tr = det_node.transitions, det_node.det.mode, len(got["tr"])
                    det_node.on_joints(wj)
                    if det_node.transitions == before:
                        assert not det_node.outbox
                        continue
                    if defer:  # queued, not sent: nothing arrives until the flush
                        assert det_node.outbox == [(source, det_node.det.mode, ns)]
                        assert not wait(ex, lambda: len(got["tr"]) > n_tr, budget=0.05)
                        det_node.flush_outbox()
                        assert not det_node.outbox
                    want = {key: len(got[key]) + 1 for key in got}
                    assert wait(ex, lambda: all(len(got[key]) >= want[key] for key in got)), got
                runs[defer] = {key: [bytes(m) for m in v[n0[key]:]] for key, v in got.items()}
    finally:
        rclpy.try_shutdown(context=ctx)
    assert len(runs[False]["tr"]) >= 4
    assert runs[True] == runs[False]
    labels = [raw[20:20 + int.from_bytes(raw[16:20], "little") - 1].decode() for raw in runs[True]["tr"]]
    assert labels == [t.name for t in replay(rec, Detector.from_yaml()).transitions]


def _wires(rec) -> list:
    """Per sample of ``rec``: (stamp ns, left load, right load, joint state), the messages as wire bytes."""
    from rclpy.serialization import serialize_message

    out = []
    for t, thl, thr, ll, lr in rec.rows():
        ns = int(round(t * 1e9)) + 1_000_000_000
        out.append((ns, *(serialize_message(m) for m in (mb.load_to_wrench(ns, ll), mb.load_to_wrench(ns, lr),
                                                          mb.thighs_to_joint_state(ns, thl, thr)))))
    return out
