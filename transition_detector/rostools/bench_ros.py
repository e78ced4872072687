"""Through-ROS part of ``transition-detector benchmark``.

Three processes on loopback: a publisher (this module's ``publish`` mode:
loads then joint state per sample, stamped with the wall clock at publication),
the ``detector`` node, and the benchmark process, which measures

* one hop: publisher stamp -> this process receiving ``/ewalk/joint_states``
  (rclpy's own floor, measured in the same run);
* two hops: sample stamp -> this process receiving ``/locomotion/transition``;
* the detector's processing per sample (its /diagnostics, p99 per 1 s window);
* drops: samples published - samples the detector ran - stale-load skips;
* the detector process's CPU (``/proc/<pid>/stat``) over the publishing window.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

import numpy as np

BENCH_COURSE = "stand:1.5,walk:3,stairs_up:3,walk:3,stairs_down:3,walk:3,stairs_up:3,walk:3,stairs_down:3,walk:3"


def _cpu_s(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as f:
        parts = f.read().rsplit(")", 1)[1].split()
    return (int(parts[11]) + int(parts[12])) / os.sysconf("SC_CLK_TCK")


def _ms(x: list[float]) -> dict:
    if not x:
        return {"n": 0, "p50": None, "p99": None, "max": None}
    a = np.asarray(x) * 1e3
    return {"n": int(len(a)), "p50": float(np.median(a)), "p99": float(np.percentile(a, 99)), "max": float(a.max())}


#: variant -> detector node parameters ("bare" and "bare-waitset" are the do-nothing floors)
VARIANTS = {
    "bare": None,                                          # three raw subscriptions, EventsExecutor spin_once loop
    "bare-waitset": None,                                  # three raw subscriptions, the wait-set loop (the floor)
    "waitset": {"executor": "waitset"},                    # the shipped configuration
    "events": {"executor": "events"},                      # rclpy's EventsExecutor instead
    "single": {"executor": "single"},                      # SingleThreadedExecutor instead
    "events-objects": {"executor": "events", "raw_input": "false"},   # rclpy message objects instead of raw
}


def ros_section(quick: bool = False, progress=print) -> dict:
    """The ``ros`` section of ``transition-detector benchmark`` (``--quick``: 3 s at 1 kHz per variant)."""
    plan = [(v, 1000.0, 3.0) for v in ("bare-waitset", "waitset", "bare", "events", "single")] if quick else None
    return bench_ros(plan, progress=progress)


def cpu_section(seconds: float = 10.0, repeats: int = 3, rate: float = 1000.0, progress=print) -> dict:
    """The detector node's CPU against the wait-set floor, alternating floor and node ``repeats`` times (one
    run: a ratio survives the load of a shared machine better than either figure).  Returns the runs and,
    per variant, the median CPU % and its ratio to the floor's median."""
    variants = ("bare-waitset", "waitset", "events")
    plan = [(v, rate, seconds) for _ in range(repeats) for v in variants]
    res = bench_ros(plan, progress=progress)
    med = {}
    for v in variants:
        cpu = [r["detector_cpu_pct"] for r in res["runs"] if r["executor"] == v and "error" not in r]
        med[v] = float(np.median(cpu)) if cpu else float("nan")
    floor = med["bare-waitset"]
    res["cpu_median_pct"] = med
    res["ratio_to_floor"] = {v: med[v] / floor for v in variants}
    return res


def bench_ros(plan=None, progress=print) -> dict:
    """``plan``: list of (variant, rate Hz, seconds)."""
    if plan is None:
        plan = [("bare-waitset", 1000.0, 60.0), ("waitset", 1000.0, 60.0), ("bare", 1000.0, 20.0),
                ("events", 1000.0, 20.0), ("single", 1000.0, 20.0), ("events-objects", 1000.0, 20.0)]
        plan += [(v, r, 20.0) for r in (2000.0, 5000.0) for v in ("bare-waitset", "waitset", "events")]
    from transition_detector.nodes.common import loopback_env

    env = loopback_env()
    runs = []
    for ex_name, rate, secs in plan:
        progress(f"ROS: {ex_name}, {rate:.0f} Hz for {secs:g} s ...")
        try:
            runs.append(_one(env, ex_name, rate, secs))
        except Exception as err:  # noqa: BLE001 - a failed run is a figure too; say why
            runs.append({"executor": ex_name, "rate_hz": rate, "error": f"{type(err).__name__}: {err}"})
    return {"course": BENCH_COURSE, "variants": dict(VARIANTS), "runs": runs}


def _stop(proc) -> None:
    """SIGTERM, then SIGKILL if it is still there after 10 s."""
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()


def _one(env: dict, ex_name: str, rate: float, seconds: float) -> dict:
    import rclpy

    from diagnostic_msgs.msg import DiagnosticArray
    from lifecycle_msgs.msg import TransitionEvent
    from sensor_msgs.msg import JointState

    from msg_bridge.contract import DIAGNOSTICS_TOPIC, JOINT_TOPIC, TRANSITION_TOPIC
    from msg_bridge.qos import DIAG, EVENTS, SENSOR_IN

    det = subprocess.Popen(_detector_cmd(ex_name), env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    hop, trl, diags = [], [], []
    try:
        node = rclpy.create_node("bench_probe", context=ctx)
        from rclpy.experimental import EventsExecutor

        ex = EventsExecutor(context=ctx)
        ex.add_node(node)
        import msg_bridge as mb

        def on_joint(raw):
            hop.append(time.time_ns() - mb.joint_state_cdr_to_thighs(raw)[0])

        node.create_subscription(JointState, JOINT_TOPIC, on_joint, SENSOR_IN, raw=True)
        node.create_subscription(TransitionEvent, TRANSITION_TOPIC,
                                 lambda m: trl.append(time.time_ns() - m.timestamp), EVENTS)
        node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, diags.append, DIAG)
        end = time.monotonic() + 20
        while time.monotonic() < end and (node.count_subscribers(JOINT_TOPIC) < 2
                                          or (VARIANTS[ex_name] and node.count_publishers(TRANSITION_TOPIC) < 1)):
            ex.spin_once(timeout_sec=0.05)
        time.sleep(1.0)  # imports and first calls done before the clock starts
        pub = subprocess.Popen([sys.executable, "-m", "transition_detector.rostools.bench_ros", "publish",
                                "--rate", str(rate), "--seconds", str(seconds), "--subscribers", "2"],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        cpu0 = wall0 = None
        while pub.poll() is None:
            ex.spin_once(timeout_sec=0.01)
            if cpu0 is None and hop:
                cpu0, wall0 = _cpu_s(det.pid), time.monotonic()
        cpu1, wall1 = _cpu_s(det.pid), time.monotonic()
        out, err = pub.communicate(timeout=10)
        if pub.returncode != 0:
            raise RuntimeError(f"publisher failed: {err[-300:]}")
        published, pub_seconds = (float(v) for v in out.split()[-2:])
        t_end = time.monotonic() + 2.5  # two diagnostics windows after the last sample
        while time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.05)
    finally:
        rclpy.try_shutdown(context=ctx)
        _stop(det)
    cpu_pct = 100.0 * (cpu1 - cpu0) / (wall1 - wall0) if cpu0 is not None else float("nan")
    return _run_figures(ex_name, rate, seconds, published, pub_seconds, cpu_pct, hop, trl, diags)


def _detector_cmd(ex_name: str) -> list[str]:
    if ex_name in ("bare", "bare-waitset"):  # the floors: three raw subscriptions that do nothing
        return [sys.executable, "-m", "transition_detector.rostools.bench_ros", ex_name]
    cmd = [sys.executable, "-m", "transition_detector.nodes.detector_node", "--ros-args"]
    for k, v in VARIANTS[ex_name].items():
        cmd += ["-p", f"{k}:={v}"]
    return cmd


def _run_figures(ex_name: str, rate: float, seconds: float, published: float, pub_seconds: float, cpu_pct: float,
                 hop: list, trl: list, diags: list) -> dict:
    """One run's figures from what the probe received (stamps, /diagnostics)."""
    vals = [{kv.key: kv.value for kv in s.values} for d in diags for s in d.status
            if s.name == "transition_detector: detector"]
    processed = max((int(v.get("samples_total", 0)) for v in vals), default=0)
    stale = max((int(v.get("stale_load_samples", 0)) for v in vals), default=0)
    p99s = [float(v["processing_p99_us"]) for v in vals if "processing_p99_us" in v]
    # skip the first window: imports and first-call warm-up
    steady = p99s[1:] if len(p99s) > 2 else p99s
    # the two-hop figure's base is the one-hop of the same run
    return {"executor": ex_name, "rate_hz": rate, "seconds": seconds, "published": int(published),
            "achieved_hz": published / pub_seconds, "processed": processed, "stale_load_skips": stale,
            "drops": (int(published) - processed - stale) if VARIANTS[ex_name] else None,
            "detector_cpu_pct": cpu_pct,
            "processing_p99_us": max(steady) if steady else float("nan"),
            "processing_p99_us_windows": p99s,
            "one_hop_ms": _ms([x * 1e-9 for x in hop]), "transition_ms": _ms([x * 1e-9 for x in trl]),
            "detector_share_ms_p50": (None if not trl else
                                      float(np.median(np.asarray(trl) * 1e-6))
                                      - float(np.median(np.asarray(hop) * 1e-6)))}


def _publish(rate: float, seconds: float, subscribers: int) -> int:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState

    import msg_bridge as mb
    from transition_detector.nodes.common import SENSOR
    from transition_detector.synth import Subject, simulate

    course = ",".join([BENCH_COURSE] * (1 + int(seconds // 30)))  # one pass is about 33 s
    rec = simulate(course, Subject(name="bench", rate_hz=rate), seed=3)
    n = min(len(rec), int(seconds * rate))
    rows = list(zip(rec.thigh_left_deg[:n].tolist(), rec.thigh_right_deg[:n].tolist(),
                    rec.load_left_n[:n].tolist(), rec.load_right_n[:n].tolist()))
    rclpy.init()
    node = rclpy.create_node("bench_publisher")
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    pj = node.create_publisher(JointState, "/ewalk/joint_states", SENSOR)
    pl = node.create_publisher(WrenchStamped, "/ewalk/insole/left", SENSOR)
    pr = node.create_publisher(WrenchStamped, "/ewalk/insole/right", SENSOR)
    end = time.monotonic() + 20
    while time.monotonic() < end and min(p.get_subscription_count() for p in (pj,)) < subscribers:
        ex.spin_once(timeout_sec=0.05)
    time.sleep(0.5)
    jm, lm, rm = JointState(), WrenchStamped(), WrenchStamped()
    period = 1.0 / rate
    t0 = time.monotonic() + 0.1
    for i, (a, b, ll, lr) in enumerate(rows):
        due = t0 + i * period
        while True:
            now = time.monotonic()
            if now >= due:
                break
            if due - now > 0.0003:
                time.sleep(due - now - 0.0002)
        ns = time.time_ns()
        pl.publish(mb.load_to_wrench(ns, ll, "", lm))
        pr.publish(mb.load_to_wrench(ns, lr, "", rm))
        pj.publish(mb.thighs_to_joint_state(ns, a, b, msg=jm))
    dt = time.monotonic() - t0
    time.sleep(0.5)
    node.destroy_node()
    rclpy.try_shutdown()
    print(len(rows), dt)
    return 0


def _bare(waitset: bool = False) -> int:
    """The floors of the ROS figures: the detector's three subscriptions, raw, doing nothing; spun by the
    EventsExecutor, or (``waitset``) taken by :class:`~transition_detector.nodes.waitset.WaitSetLoop` from a
    node without parameter services or timers (nothing to service between samples)."""
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor

    from geometry_msgs.msg import WrenchStamped
    from sensor_msgs.msg import JointState

    from transition_detector.nodes import waitset as ws
    from transition_detector.nodes.common import SENSOR_IN, spin_until_shutdown

    rclpy.init()
    node = rclpy.create_node("bench_bare", start_parameter_services=not waitset)
    group = ws.TakenByLoop() if waitset else None
    for cls, topic in ((JointState, "/ewalk/joint_states"), (WrenchStamped, "/ewalk/insole/left"),
                       (WrenchStamped, "/ewalk/insole/right")):
        node.create_subscription(cls, topic, lambda raw: None, SENSOR_IN, raw=True, callback_group=group)
    ex = SingleThreadedExecutor() if waitset else EventsExecutor()
    ex.add_node(node)
    if waitset:
        try:
            ws.WaitSetLoop(node, ex).run()
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
    return spin_until_shutdown(ex)


def _print_cpu(res: dict) -> int:
    print(f"{'variant':14} {'CPU % of a core (runs)':34} {'median':>7} {'x floor':>8} {'drops':>6}")
    for v, med in res["cpu_median_pct"].items():
        runs = [r for r in res["runs"] if r["executor"] == v]
        cpus = " ".join(f"{r.get('detector_cpu_pct', float('nan')):5.1f}" for r in runs)
        drops = sum(r.get("drops") or 0 for r in runs)
        print(f"{v:14} {cpus:34} {med:7.1f} {res['ratio_to_floor'][v]:8.2f} {drops:6d}")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="bench_ros")
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("bare")
    sub.add_parser("bare-waitset")
    sub.add_parser("cpu", help="the detector node's CPU against the wait-set floor (alternating runs)")
    p = sub.add_parser("publish")
    p.add_argument("--rate", type=float, required=True)
    p.add_argument("--seconds", type=float, required=True)
    p.add_argument("--subscribers", type=int, default=1)
    a = ap.parse_args(argv)
    if a.cmd in ("bare", "bare-waitset"):
        return _bare(a.cmd == "bare-waitset")
    if a.cmd == "cpu":
        return _print_cpu(cpu_section())
    return _publish(a.rate, a.seconds, a.subscribers)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
