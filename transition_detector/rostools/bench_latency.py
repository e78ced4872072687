"""Latency of the detector node on every sample, beside the floor of this machine, and the cost of a step.

``run()`` (``python -m transition_detector.rostools.bench_latency``) measures, per sample rate (1 and 2 kHz):

* the **latency** of every sample: the sensor bridge (sim driver, real time) publishes the loads and joint
  state of a sample stamped with the time it is due; the detector (``debug_every_sample:=true``) publishes a
  TransitionEvent stamped with that sample for every sample it runs; this process (an outside subscriber,
  taking them raw from a wait set) notes ``time received - stamp``.  The recorder records every topic
  meanwhile.  p50/p99/max and the share over 2 ms, over >= 10 000 samples;
* the **one hop** bridge -> this process on ``/ewalk/joint_states`` (stamp -> received), in the same run:
  what the bridge and DDS alone cost (the detector's latency is two hops and the detector);
* in the same run, the **floor**: a bare 1 kHz loop that sleeps to each absolute deadline
  (``clock_nanosleep(TIMER_ABSTIME)``, a tiny C program built with gcc now, or Python's
  ``time.sleep`` to the deadline if there is no gcc) and notes how late it wakes: what this machine's
  scheduler alone costs a periodic task;

``step()`` measures, in this process with the node's real publishers (and a subscriber matched on each
topic), the detector node's step (``on_joints``: pairing, the core, publishing) for samples that emit a
transition and for those that do not, with the published messages built once (``reuse_messages``) and
built per publish, alternating the two on the same node; and what the wait-set loop's housekeeping costs
(the zero-timeout check of services and timers every 50 ms, the executor's pass once a second).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import numpy as np

#: the course of the latency runs: about 16 s (>= 10 000 samples at 1 kHz), every kind of transition
COURSE = "stand:1.5,walk:5,stairs_up:5,walk:5,stairs_down:5,walk:3,sit:2,stand:1"

_FLOOR_C = r"""
#define _GNU_SOURCE
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
static long long ns(struct timespec t) { return t.tv_sec * 1000000000LL + t.tv_nsec; }
int main(int argc, char **argv) {
    long n = atol(argv[1]), period = atol(argv[2]);
    long long *late = malloc(sizeof(long long) * (n > 0 ? n : 1));
    struct timespec due, now;
    if (!late) return 1;
    clock_gettime(CLOCK_MONOTONIC, &due);
    for (long i = 0; i < n; i++) {
        due.tv_nsec += period;
        while (due.tv_nsec >= 1000000000L) { due.tv_nsec -= 1000000000L; due.tv_sec++; }
        clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &due, NULL);
        clock_gettime(CLOCK_MONOTONIC, &now);
        late[i] = ns(now) - ns(due);
    }
    for (long i = 0; i < n; i++) printf("%lld\n", late[i]);  /* after the loop: a pipe never blocks it */
    return 0;
}
"""


def _stats_ms(lat_ns) -> dict:
    a = np.asarray(lat_ns, dtype=np.int64)
    if not len(a):
        return {"n": 0}
    ms = a * 1e-6
    return {"n": int(len(a)), "p50_ms": float(np.median(ms)), "p99_ms": float(np.percentile(ms, 99)),
            "max_ms": float(ms.max()), "over_2ms_pct": float(100.0 * np.mean(ms > 2.0))}


def _floor_cmd(tmp: str, ticks: int, period_ns: int) -> tuple[list[str], str]:
    """The floor loop as a command: the C program if gcc builds it, else Python."""
    gcc = shutil.which("gcc")
    if gcc:
        src, exe = os.path.join(tmp, "floor.c"), os.path.join(tmp, "floor")
        with open(src, "w") as f:
            f.write(_FLOOR_C)
        if subprocess.run([gcc, "-O2", "-o", exe, src], capture_output=True).returncode == 0:
            return [exe, str(ticks), str(period_ns)], "C clock_nanosleep(TIMER_ABSTIME)"
    return [sys.executable, "-m", "transition_detector.rostools.bench_latency", "floor", str(ticks),
            str(period_ns)], "Python time.sleep to each deadline (no gcc)"


def _py_floor(ticks: int, period_ns: int) -> int:
    due = time.monotonic_ns()
    out = []
    for _ in range(ticks):
        due += period_ns
        d = due - time.monotonic_ns()
        if d > 0:
            time.sleep(d * 1e-9)
        out.append(time.monotonic_ns() - due)
    print("\n".join(map(str, out)))
    return 0


def _node(module: str, env: dict, params: dict, log) -> subprocess.Popen:
    cmd = [sys.executable, "-m", f"transition_detector.nodes.{module}", "--ros-args"]
    for k, v in params.items():
        cmd += ["-p", f"{k}:={v}"]
    return subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, text=True)


def _stop(procs) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(timeout=15)
        except subprocess.TimeoutExpired:
            p.terminate()
            p.wait(timeout=5)


def _probe(bridge: subprocess.Popen, budget_s: float) -> tuple[list, int, list]:
    """Take every /locomotion/transition message raw, (time received - stamp) in ns, until the bridge ends;
    and the same for the bridge's joint states (one hop: what DDS and the bridge alone cost)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from lifecycle_msgs.msg import TransitionEvent
    from sensor_msgs.msg import JointState

    from msg_bridge.cdr import header_stamp_ns
    from msg_bridge.contract import JOINT_TOPIC, TRANSITION_TOPIC
    from msg_bridge.qos import EVENTS, SENSOR_IN
    from transition_detector.nodes import waitset

    lat: list[int] = []
    hop: list[int] = []
    transitions = [0]
    now = time.time_ns

    def on_event(raw: bytes) -> None:
        lat.append(now() - int.from_bytes(raw[4:12], "little"))
        if int.from_bytes(raw[16:20], "little") > 1:  # transition.label not empty: a real transition
            transitions[0] += 1

    ctx = rclpy.Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node("latency_probe", context=ctx, start_parameter_services=False)
        group = waitset.TakenByLoop()
        node.create_subscription(TransitionEvent, TRANSITION_TOPIC, on_event, EVENTS, raw=True, callback_group=group)
        node.create_subscription(JointState, JOINT_TOPIC, lambda raw: hop.append(now() - header_stamp_ns(raw)),
                                 SENSOR_IN, raw=True, callback_group=group)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        loop = waitset.WaitSetLoop(node, ex)
        end = time.monotonic() + budget_s
        until = []

        def tick() -> None:  # the bridge ended: take what is still in flight for 0.5 s, then stop
            t = time.monotonic()
            if not until and (bridge.poll() is not None or t > end):
                until.append(t + 0.5)
            if until and t >= until[0]:
                loop.stop()

        node.create_timer(0.1, tick)
        loop.run()
    finally:
        rclpy.try_shutdown(context=ctx)
    return lat, transitions[0], hop


def latency_run(rate_hz: float, course: str = COURSE, progress=print) -> dict:
    """One rate: bridge + detector (every sample) + recorder + this probe + the floor loop, concurrently."""
    from transition_detector.nodes.common import loopback_env
    from transition_detector.synth import Subject, simulate

    env = loopback_env()
    duration = simulate(course, Subject(name="latency", rate_hz=rate_hz), seed=7).duration_s
    tmp = tempfile.mkdtemp(prefix="td_latency_")
    log = open(os.path.join(tmp, "nodes.log"), "w")
    procs = []
    try:
        procs.append(_node("detector_node", env, {"debug_every_sample": "true"}, log))
        procs.append(_node("recorder", env, {"output": os.path.join(tmp, "bag")}, log))
        floor_cmd, floor_kind = _floor_cmd(tmp, int((duration + 1.0) * 1000), 1_000_000)
        bridge = _node("sensor_bridge", env, {"driver": "sim", "rate_hz": rate_hz, "course": course, "seed": 7,
                                              "wait_for_subscribers": 2, "start_delay_s": 1.5}, log)
        procs.append(bridge)
        time.sleep(0.5)  # the floor starts with the samples (the bridge waits for its subscribers first)
        floor = subprocess.Popen(floor_cmd, stdout=subprocess.PIPE, text=True)
        procs.append(floor)
        lat, transitions, hop = _probe(bridge, budget_s=duration + 60.0)
        floor_out, _ = floor.communicate(timeout=duration + 30)
    finally:
        _stop(procs)
        log.close()
    with open(os.path.join(tmp, "nodes.log")) as f:
        tail = f.read()[-2000:]
    shutil.rmtree(tmp, ignore_errors=True)
    expected = int(round(duration * rate_hz))
    res = {"rate_hz": rate_hz, "course": course, "samples_expected": expected, "transitions": transitions,
           "latency": _stats_ms(lat), "one_hop": _stats_ms(hop), "floor_kind": floor_kind,
           "floor": _stats_ms([int(x) for x in floor_out.split()])}
    if res["latency"]["n"] < 0.9 * expected:
        res["log_tail"] = tail
    return res


def run(rates=(1000.0, 2000.0), course: str = COURSE, with_step: bool = True, progress=print) -> dict:
    """The latency runs at each rate, then (``with_step``) :func:`step`.  Returns a JSON-able dict."""
    out = {"course": course, "latency": []}
    for r in rates:
        progress(f"latency: {r:.0f} Hz (bridge, detector on every sample, recorder, floor loop) ...")
        out["latency"].append(latency_run(r, course, progress))
    if with_step:
        progress("step: reused vs built messages, housekeeping ...")
        out["step"] = step()
    return out


def step(repeats: int = 4) -> dict:
    """The detector node's step in this process, messages reused vs built (alternating), and housekeeping."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.signals import SignalHandlerOptions

    from transition_detector.nodes import waitset
    from transition_detector.nodes.common import loopback_env
    from transition_detector.nodes.detector_node import DetectorNode
    from transition_detector.synth import Subject, simulate

    env = loopback_env()
    rec = simulate(COURSE, Subject(name="step", rate_hz=1000.0), seed=7)
    rows = list(rec.rows())
    sink = subprocess.Popen([sys.executable, "-m", "transition_detector.rostools.bench_latency", "sink"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    times = {v: ([], []) for v in _STEP_VARIANTS}  # variant -> (steps with a transition, without), ns
    try:
        node = DetectorNode(context=ctx, parameter_overrides=[Parameter("autostart", value=False)])
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        node.trigger_configure()
        node.trigger_activate()
        end = time.monotonic() + 20
        while time.monotonic() < end and min(p.get_subscription_count()
                                             for p in (node.tr_pub, node.mode_pub, node.mode_id_pub)) < 1:
            ex.spin_once(timeout_sec=0.05)
        matched = min(p.get_subscription_count() for p in (node.tr_pub, node.mode_pub, node.mode_id_pub))
        for k in range(len(_STEP_VARIANTS) * repeats):
            v = _STEP_VARIANTS[k % len(_STEP_VARIANTS)]
            node.reuse_messages = v != "built"
            node.active = v != "not publishing"
            # each pass 0.5 s after the last: a gap (the core restarts its events), not a clock jump
            _feed(node, rows, int((k * (rec.duration_s + 0.5) + 1.0) * 1e9), times[v], ex)
        node.active = True
        hk = _housekeeping_cost(node, ex, waitset)
    finally:
        rclpy.try_shutdown(context=ctx)
        _stop([sink])
    med = {v: {"transition_steps": len(t[0]),
               "transition_step_median_us": float(np.median(t[0])) / 1e3,
               "transition_step_p90_us": float(np.percentile(t[0], 90)) / 1e3,
               "plain_step_median_us": float(np.median(t[1])) / 1e3}
           for v, t in times.items()}
    return {**med, "subscriber_matched": bool(matched), "housekeeping": hk}


#: the step's variants, alternated on one node: messages built per publish (before), built once (after),
#: and not publishing at all (deactivated: the node's own work on a transition step)
_STEP_VARIANTS = ("built", "reused", "not publishing")


def _sink() -> int:
    """A subscriber process for :func:`step`: the node's three output topics matched, taken, dropped."""
    import rclpy
    from rclpy.experimental import EventsExecutor

    from lifecycle_msgs.msg import TransitionEvent
    from std_msgs.msg import String, UInt8

    from msg_bridge.contract import MODE_ID_TOPIC, MODE_TOPIC, TRANSITION_TOPIC
    from msg_bridge.qos import EVENTS, LATCHED
    from transition_detector.nodes.common import spin_until_shutdown

    rclpy.init()
    node = rclpy.create_node("step_sink")
    for cls, topic, qos in ((TransitionEvent, TRANSITION_TOPIC, EVENTS), (String, MODE_TOPIC, LATCHED),
                            (UInt8, MODE_ID_TOPIC, LATCHED)):
        node.create_subscription(cls, topic, lambda m: None, qos, raw=True)
    ex = EventsExecutor()
    ex.add_node(node)
    return spin_until_shutdown(ex)


def _feed(node, rows, base_ns: int, out: tuple, ex) -> None:
    """Every sample through the node's callbacks as the wait set delivers them; time each joint sample."""
    import msg_bridge as mb

    wl, wr, wj = [], [], []
    for t, thl, thr, ll, lr in rows:
        ns = base_ns + int(round(t * 1e9))
        wl.append(_wire(mb.load_to_wrench(ns, ll)))
        wr.append(_wire(mb.load_to_wrench(ns, lr)))
        wj.append(_wire(mb.thighs_to_joint_state(ns, thl, thr)))
    clock = time.perf_counter_ns
    for i in range(len(rows)):
        node.on_load_left(wl[i])
        node.on_load_right(wr[i])
        n0, p0 = node.transitions, node.processed
        t0 = clock()
        node.on_joints(wj[i])
        dt = clock() - t0
        if node.processed == p0 + 1:  # one sample run (not a queue drained at once)
            (out[0] if node.transitions != n0 else out[1]).append(dt)
        if i % 500 == 0:
            ex.spin_once(timeout_sec=0)


def _wire(msg) -> bytes:
    from rclpy.serialization import serialize_message

    return serialize_message(msg)


def _housekeeping_cost(node, ex, waitset, n: int = 200) -> dict:
    """The housekeeping of the wait-set loop on this node: the zero-timeout check of its services and timers
    (with the wait set the loop keeps), the executor's pass (every second, for the QoS event handlers)."""
    loop = waitset.WaitSetLoop(node, ex)
    clock = time.perf_counter_ns
    checks, passes = [], []
    check = loop.ready_check()
    with check as ready:
        for _ in range(n):
            t0 = clock()
            ready()
            checks.append(clock() - t0)
    for _ in range(n // 4):
        t0 = clock()
        loop.service()
        passes.append(clock() - t0)
    c, p = float(np.median(checks)) / 1e3, float(np.median(passes)) / 1e3
    per_s = 1e9 / loop.housekeeping_ns  # checks per second; and one executor pass
    return {"services": len(check.services), "timers": len(check.timers), "check_median_us": c,
            "checks_per_s": per_s, "executor_pass_median_us": p, "cpu_pct_of_a_core": (c * per_s + p) / 1e4}


def _print(res: dict) -> None:
    from transition_detector.reporting import latency_lines

    print("\n".join(latency_lines(res)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="bench_latency", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd")
    f = sub.add_parser("floor")
    f.add_argument("ticks", type=int)
    f.add_argument("period_ns", type=int)
    sub.add_parser("sink")
    ap.add_argument("--rates", default="1000,2000", help="sample rates, Hz, comma-separated")
    ap.add_argument("--no-step", action="store_true", help="skip the in-process step measurement")
    ap.add_argument("--json", help="also write the figures as JSON here")
    a = ap.parse_args(argv)
    if a.cmd == "floor":
        return _py_floor(a.ticks, a.period_ns)
    if a.cmd == "sink":
        return _sink()
    res = run(tuple(float(r) for r in a.rates.split(",")), with_step=not a.no_step,
              progress=lambda s: print(s, file=sys.stderr, flush=True))
    _print(res)
    if a.json:
        import json

        with open(a.json, "w") as fh:
            json.dump(res, fh, indent=1)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
