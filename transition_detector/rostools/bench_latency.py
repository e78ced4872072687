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

``step()`` (also ``bench_latency step``) measures, in this process with the node's real publishers (and a
subscriber process matched on each topic, taking them raw from a wait set), the detector node's step
(``on_joints``: pairing, the core, publishing) for samples that emit a transition and for those that do not,
alternating on the same node: messages built per publish, built once and published inside the step, built once
and published right after it (``deferred``: the shipped wait-set loop), and not publishing; per emitted
transition the time from the step's start to its arrival in the subscriber process; and what the wait-set
loop's housekeeping costs (the zero-timeout check of services and timers every 50 ms, the executor's pass once
a second).

``bench_latency middleware`` runs ``step`` in a fresh process per Fast DDS setting (shipped; rmw_fastrtps'
ASYNCHRONOUS publication mode; a participant profile with only UDPv4 bound to 127.0.0.1; one with only shared
memory), alternating the settings round by round.  ``bench_latency defer-latency`` alternates the latency run
at 1 kHz with the detector publishing after its step (shipped) and inside it.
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


#: the detector node with ``detector_node.DEFER_PUBLISH`` off: its steps publish inside the step (the A/B of
#: :func:`defer_latency`)
_IN_STEP = ("import sys; from transition_detector.nodes import detector_node as d; d.DEFER_PUBLISH = False; "
            "sys.exit(d.main())")


def _node(module: str, env: dict, params: dict, log, defer: bool = True) -> subprocess.Popen:
    run = ["-m", f"transition_detector.nodes.{module}"] if defer or module != "detector_node" else ["-c", _IN_STEP]
    cmd = [sys.executable, *run, "--ros-args"]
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
        ex.shutdown(timeout_sec=1)  # now: its guard conditions destroyed before the context, not at GC
    finally:
        rclpy.try_shutdown(context=ctx)
    return lat, transitions[0], hop


def latency_run(rate_hz: float, course: str = COURSE, progress=print, defer: bool = True) -> dict:
    """One rate: bridge + detector (every sample) + recorder + this probe + the floor loop, concurrently
    (``defer=False``: the detector publishes inside its step, not right after it)."""
    from transition_detector.nodes.common import loopback_env
    from transition_detector.synth import Subject, simulate

    env = loopback_env()
    duration = simulate(course, Subject(name="latency", rate_hz=rate_hz), seed=7).duration_s
    tmp = tempfile.mkdtemp(prefix="td_latency_")
    log = open(os.path.join(tmp, "nodes.log"), "w")
    procs = []
    try:
        procs.append(_node("detector_node", env, {"debug_every_sample": "true"}, log, defer))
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
    res = {"rate_hz": rate_hz, "course": course, "defer": defer, "samples_expected": expected,
           "transitions": transitions,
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


def step(repeats: int = 4, variants: tuple = None) -> dict:
    """The detector node's step in this process, the publishing variants alternated on one node, and
    housekeeping.  Per variant: the step's time (median, p90) on samples that emit a transition and on those
    that do not, and for each emitted transition the time from the step's start to its arrival in the
    subscriber process (``latency_*``: the TransitionEvent; ``all_three_*``: the mode_id message, published
    last).  ``deferred`` times ``on_joints`` alone and ``flush_median_us`` the publishes after it."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from transition_detector.nodes import waitset
    from transition_detector.nodes.common import loopback_env
    from transition_detector.synth import Subject, simulate

    variants = tuple(variants or _STEP_VARIANTS)
    env = loopback_env()
    rec = simulate(COURSE, Subject(name="step", rate_hz=1000.0), seed=7)
    rows = list(rec.rows())
    tmp = tempfile.mkdtemp(prefix="td_step_")
    stop_file, out_file = os.path.join(tmp, "stop"), os.path.join(tmp, "sink.json")
    sink = subprocess.Popen([sys.executable, "-m", "transition_detector.rostools.bench_latency", "sink", stop_file,
                             out_file], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, signal_handler_options=SignalHandlerOptions.NO)
    # per variant: steps with a transition, without, flushes (ns), stamp -> wall start, thread CPU (ns) of the
    # steps with a transition and of the flushes
    times = {v: ([], [], [], {}, [], []) for v in variants}
    try:
        node, ex, matched = _step_node(ctx)
        for k in range(len(variants) * repeats):
            v = variants[k % len(variants)]
            node.reuse_messages = v != "built"
            node.active = v != "not publishing"
            node.defer_publish = v == "deferred"
            # each pass 0.5 s after the last: a gap (the core restarts its events), not a clock jump
            _feed(node, rows, int((k * (rec.duration_s + 0.5) + 1.0) * 1e9), times[v], ex)
        node.active, node.defer_publish = True, False
        hk = _housekeeping_cost(node, ex, waitset)
        time.sleep(0.5)  # the last messages delivered
        ex.shutdown(timeout_sec=1)
    finally:
        rclpy.try_shutdown(context=ctx)
        open(stop_file, "w").close()
        try:
            sink.wait(timeout=15)
        except subprocess.TimeoutExpired:
            _stop([sink])
    got = _read_json(out_file)
    shutil.rmtree(tmp, ignore_errors=True)
    res = {v: _step_stats(t, got) for v, t in times.items()}
    return {**res, "subscriber_matched": bool(matched), "sink_received": len(got.get("transition", {})),
            "housekeeping": hk}


def _step_node(ctx) -> tuple:
    """The detector node in ``ctx``, configured and active, its outputs matched by the sink (20 s at most)."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter

    from transition_detector.nodes.detector_node import DetectorNode

    node = DetectorNode(context=ctx, parameter_overrides=[Parameter("autostart", value=False)])
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    node.trigger_configure()
    node.trigger_activate()
    pubs = (node.tr_pub, node.mode_pub, node.mode_id_pub)
    end = time.monotonic() + 20
    while time.monotonic() < end and min(p.get_subscription_count() for p in pubs) < 1:
        ex.spin_once(timeout_sec=0.05)
    matched = min(p.get_subscription_count() for p in pubs)
    time.sleep(0.3)  # the sink's latched mode and mode_id delivered before the first pass
    return node, ex, matched


def _read_json(path: str) -> dict:
    import json

    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def _step_stats(t: tuple, got: dict) -> dict:
    """One variant's figures: step times, and step start -> received in the sink for its transitions."""
    with_tr, without, flushes, starts, cpu_tr, cpu_flush = t
    recv = {int(k): v for k, v in got.get("transition", {}).items()}
    last = {int(k): v for k, v in got.get("mode_id_after", {}).items()}
    lat = [recv[s] - t0 for s, t0 in starts.items() if s in recv]
    lat3 = [last[s] - t0 for s, t0 in starts.items() if s in last]
    out = {"transition_steps": len(with_tr),
           "transition_step_median_us": float(np.median(with_tr)) / 1e3,
           "transition_step_p90_us": float(np.percentile(with_tr, 90)) / 1e3,
           "plain_step_median_us": float(np.median(without)) / 1e3,
           "transition_step_cpu_median_us": float(np.median(cpu_tr)) / 1e3}
    if flushes:
        out["flush_median_us"] = float(np.median(flushes)) / 1e3
        out["flush_cpu_median_us"] = float(np.median(cpu_flush)) / 1e3
    if lat:
        out.update({"received": len(lat), "latency_median_us": float(np.median(lat)) / 1e3,
                    "latency_p90_us": float(np.percentile(lat, 90)) / 1e3})
    if lat3:
        out.update({"all_three_median_us": float(np.median(lat3)) / 1e3,
                    "all_three_p90_us": float(np.percentile(lat3, 90)) / 1e3})
    return out


#: the step's variants, alternated on one node: messages built per publish (before), built once and published
#: in the step (shipped before issue 13.2), built once and published right after the step (``defer_publish``, as
#: the wait-set loop does), and not publishing at all (deactivated: the node's own work on a transition step)
_STEP_VARIANTS = ("built", "reused", "deferred", "not publishing")


def _sink(stop_file: str, out_file: str) -> int:
    """A subscriber process for :func:`step`: the node's three output topics matched and taken raw from a wait
    set; per TransitionEvent with a label (a transition) its stamp -> time received (``time.time_ns``), and the
    time the next mode_id arrived; written as JSON to ``out_file`` once ``stop_file`` exists."""
    import json

    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from lifecycle_msgs.msg import TransitionEvent
    from std_msgs.msg import String, UInt8

    from msg_bridge.contract import MODE_ID_TOPIC, MODE_TOPIC, TRANSITION_TOPIC
    from msg_bridge.qos import EVENTS, LATCHED
    from transition_detector.nodes import waitset

    now = time.time_ns
    got: dict = {"transition": {}, "mode_id_after": {}}
    last = [None]

    def on_transition(raw: bytes) -> None:
        t = now()
        if int.from_bytes(raw[16:20], "little") > 1:  # transition.label not empty: a real transition
            stamp = int.from_bytes(raw[4:12], "little")
            got["transition"][stamp] = t
            last[0] = stamp

    def on_mode_id(raw: bytes) -> None:
        t = now()
        if last[0] is not None:
            got["mode_id_after"][last[0]] = t
            last[0] = None

    rclpy.init()
    try:
        node = rclpy.create_node("step_sink", start_parameter_services=False)
        group = waitset.TakenByLoop()
        node.create_subscription(TransitionEvent, TRANSITION_TOPIC, on_transition, EVENTS, raw=True,
                                 callback_group=group)
        node.create_subscription(String, MODE_TOPIC, lambda raw: None, LATCHED, raw=True, callback_group=group)
        node.create_subscription(UInt8, MODE_ID_TOPIC, on_mode_id, LATCHED, raw=True, callback_group=group)
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        loop = waitset.WaitSetLoop(node, ex)
        end = time.monotonic() + 600
        node.create_timer(0.05, lambda: (os.path.exists(stop_file) or time.monotonic() > end) and loop.stop())
        loop.run()
        ex.shutdown(timeout_sec=1)
    finally:
        rclpy.try_shutdown()
    with open(out_file, "w") as f:
        json.dump(got, f)
    return 0


def _feed(node, rows, base_ns: int, out: tuple, ex) -> None:
    """Every sample through the node's callbacks as the wait set delivers them (then the node's outbox flushed,
    as the loop does after each wake); time each joint sample, note the wall time each transition's step
    began."""
    import msg_bridge as mb

    wl, wr, wj, stamps = [], [], [], []
    for t, thl, thr, ll, lr in rows:
        ns = base_ns + int(round(t * 1e9))
        stamps.append(ns)
        wl.append(_wire(mb.load_to_wrench(ns, ll)))
        wr.append(_wire(mb.load_to_wrench(ns, lr)))
        wj.append(_wire(mb.thighs_to_joint_state(ns, thl, thr)))
    clock, wall, cpu = time.perf_counter_ns, time.time_ns, time.thread_time_ns
    flush = node.flush_outbox
    with_tr, without, flushes, starts, cpu_tr, cpu_flush = out
    for i in range(len(rows)):
        node.on_load_left(wl[i])
        node.on_load_right(wr[i])
        n0, p0 = node.transitions, node.processed
        w0 = wall()
        c0 = cpu()
        t0 = clock()
        node.on_joints(wj[i])
        t1 = clock()
        c1 = cpu()
        if node.outbox:
            flush()
            flushes.append(clock() - t1)
            cpu_flush.append(cpu() - c1)
        if node.processed == p0 + 1:  # one sample run (not a queue drained at once)
            if node.transitions != n0:
                with_tr.append(t1 - t0)
                cpu_tr.append(c1 - c0)
                starts[stamps[i]] = w0
            else:
                without.append(t1 - t0)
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


def defer_latency(rounds: int = 2, rate_hz: float = 1000.0, progress=print) -> dict:
    """:func:`latency_run` with the detector publishing right after its step (shipped) and inside it,
    alternated ``rounds`` times: the live latency (sample stamp -> received in another process) of each."""
    runs: dict = {"after the step": [], "in the step": []}
    for r in range(rounds):
        for name, defer in (("after the step", True), ("in the step", False)):
            progress(f"defer latency round {r + 1}/{rounds}: published {name} ...")
            runs[name].append(latency_run(rate_hz, progress=progress, defer=defer))
    keys = ("p50_ms", "p99_ms", "over_2ms_pct")
    summary = {n: {k: float(np.median([x["latency"][k] for x in rs if x["latency"].get("n")])) for k in keys}
               for n, rs in runs.items()}
    return {"summary": summary, "runs": runs}


#: Fast DDS participant profiles for :func:`middleware`: one transport each, the UDP one bound to loopback
_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>only</transport_id>
        <type>{kind}</type>{extra}
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="td_only_{kind}" is_default_profile="true">
      <rtps>
        <userTransports><transport_id>only</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
"""
_LOOPBACK = "\n        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>"

#: the middleware variants of :func:`middleware`: name -> environment added to the shipped one
MIDDLEWARE = {
    "shipped": {},
    "asynchronous": {"RMW_FASTRTPS_PUBLICATION_MODE": "ASYNCHRONOUS"},
    "udp loopback only": {"FASTRTPS_DEFAULT_PROFILES_FILE": "{tmp}/udp.xml"},
    "shm only": {"FASTRTPS_DEFAULT_PROFILES_FILE": "{tmp}/shm.xml"},
}


def middleware(rounds: int = 3, names=tuple(MIDDLEWARE), variants=("reused", "deferred"), repeats: int = 2,
               progress=print) -> dict:
    """:func:`step` in a fresh process (node and subscriber) per middleware setting, the settings alternated
    ``rounds`` times (A B C A B C ...): per setting the medians over its runs."""
    tmp = tempfile.mkdtemp(prefix="td_mw_")
    with open(os.path.join(tmp, "udp.xml"), "w") as f:
        f.write(_PROFILE.format(kind="UDPv4", extra=_LOOPBACK))
    with open(os.path.join(tmp, "shm.xml"), "w") as f:
        f.write(_PROFILE.format(kind="SHM", extra=""))
    runs: dict = {n: [] for n in names}
    try:
        for r in range(rounds):
            for n in names:
                env = dict(os.environ)
                env.pop("RMW_FASTRTPS_PUBLICATION_MODE", None)
                env.pop("FASTRTPS_DEFAULT_PROFILES_FILE", None)
                env.update({k: v.format(tmp=tmp) for k, v in MIDDLEWARE[n].items()})
                out = os.path.join(tmp, f"{r}_{len(runs[n])}.json")
                progress(f"middleware round {r + 1}/{rounds}: {n} ...")
                p = subprocess.run([sys.executable, "-m", "transition_detector.rostools.bench_latency", "step",
                                    "--variants", ",".join(variants), "--repeats", str(repeats), "--json", out],
                                   env=env, capture_output=True, text=True, timeout=300)
                got = _read_json(out).get("step", {})
                if p.returncode != 0 or not got:
                    got = {"error": (p.stderr or p.stdout)[-800:]}
                runs[n].append(got)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    keys = ("transition_step_median_us", "transition_step_cpu_median_us", "flush_median_us", "flush_cpu_median_us",
            "latency_median_us", "all_three_median_us", "plain_step_median_us")
    summary = {n: {v: {k: float(np.median([g[v][k] for g in rs if k in g.get(v, {})]))
                       for k in keys if any(k in g.get(v, {}) for g in rs)}
                   for v in variants} for n, rs in runs.items()}
    return {"summary": summary, "runs": runs}


def _print_middleware(res: dict) -> None:
    base = res["summary"].get("shipped", {})
    for n, per in res["summary"].items():
        for v, d in per.items():
            b = base.get(v, {})
            parts = [f"{k.replace('_median_us', '')} {x:.1f} µs" + (f" ({x / b[k]:.2f}x)" if b.get(k) else "")
                     for k, x in d.items()]
            print(f"{n:18s} {v:9s} " + ", ".join(parts))
        errs = [g["error"] for g in res["runs"][n] if "error" in g]
        if errs:
            print(f"{n:18s} {len(errs)} run(s) failed: {errs[0][-300:]}")


def _step_lines(st: dict) -> list[str]:
    """:func:`step`'s figures per variant: the step (wall and thread CPU), the publishes after it, and step
    start -> received in the subscriber process (the TransitionEvent; all three messages)."""
    out = []
    for v, d in st.items():
        if not isinstance(d, dict) or "transition_step_median_us" not in d:
            continue
        line = (f"{v:15s} transition step {d['transition_step_median_us']:7.1f} µs (p90 "
                f"{d['transition_step_p90_us']:.1f}, CPU {d['transition_step_cpu_median_us']:.1f}, n "
                f"{d['transition_steps']}); step without {d['plain_step_median_us']:.1f} µs")
        if "flush_median_us" in d:
            line += f"; publishes after it {d['flush_median_us']:.1f} µs (CPU {d['flush_cpu_median_us']:.1f})"
        if "latency_median_us" in d:
            line += (f"; step start -> received: TransitionEvent {d['latency_median_us']:.0f} µs (p90 "
                     f"{d['latency_p90_us']:.0f}), all three {d.get('all_three_median_us', float('nan')):.0f} µs")
        out.append(line)
    h = st.get("housekeeping")
    if h:
        out.append(f"housekeeping: check {h['check_median_us']:.1f} µs ({h['checks_per_s']:.0f}/s), executor pass "
                   f"{h['executor_pass_median_us']:.1f} µs (1/s): {h['cpu_pct_of_a_core']:.2f} % of a core")
    return out


def _print(res: dict) -> None:
    from transition_detector.reporting import latency_lines

    print("\n".join(latency_lines(res)))


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="bench_latency", description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd")
    f = sub.add_parser("floor")
    f.add_argument("ticks", type=int)
    f.add_argument("period_ns", type=int)
    st = sub.add_parser("step", help="only the node's step (in this process, this environment)")
    st.add_argument("--variants", default=",".join(_STEP_VARIANTS))
    st.add_argument("--repeats", type=int, default=4)
    mw = sub.add_parser("middleware", help="the step under each Fast DDS setting, alternated, one process each")
    mw.add_argument("--rounds", type=int, default=3)
    mw.add_argument("--settings", default=",".join(MIDDLEWARE))
    dl = sub.add_parser("defer-latency", help="live latency, publishing after vs inside the step, alternated")
    dl.add_argument("--rounds", type=int, default=2)
    for p in (st, mw, dl):
        p.add_argument("--json", help="also write the figures as JSON here")
    sk = sub.add_parser("sink")
    sk.add_argument("stop_file")
    sk.add_argument("out_file")
    ap.add_argument("--rates", default="1000,2000", help="sample rates, Hz, comma-separated")
    ap.add_argument("--no-step", action="store_true", help="skip the in-process step measurement")
    ap.add_argument("--json", help="also write the figures as JSON here")
    return ap


def _print_defer_latency(res: dict) -> None:
    for n, rs in res["runs"].items():
        for x in rs:
            la, hop = x["latency"], x["one_hop"]
            print(f"{n:15s} n {la.get('n', 0)} p50 {la.get('p50_ms', 0):.3f} ms p99 {la.get('p99_ms', 0):.2f} ms "
                  f">2 ms {la.get('over_2ms_pct', 0):.1f} %; one hop p50 {hop.get('p50_ms', 0):.3f} ms")
    for n, d in res["summary"].items():
        print(f"median of runs, {n}: p50 {d['p50_ms']:.3f} ms, p99 {d['p99_ms']:.2f} ms, "
              f">2 ms {d['over_2ms_pct']:.1f} %")


def main(argv=None) -> int:
    a = _parser().parse_args(argv)
    if a.cmd == "floor":
        return _py_floor(a.ticks, a.period_ns)
    if a.cmd == "sink":
        return _sink(a.stop_file, a.out_file)
    progress = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    if a.cmd == "defer-latency":
        res = defer_latency(a.rounds, progress=progress)
        _print_defer_latency(res)
    elif a.cmd == "step":
        res = {"step": step(a.repeats, tuple(a.variants.split(",")))}
        print("\n".join(_step_lines(res["step"])))
    elif a.cmd == "middleware":
        res = middleware(a.rounds, tuple(a.settings.split(",")), progress=progress)
        _print_middleware(res)
    else:
        res = run(tuple(float(r) for r in a.rates.split(",")), with_step=not a.no_step, progress=progress)
        _print(res)
    _write_json(a.json, res)
    return 0


def _write_json(path, res: dict) -> None:
    if path:
        import json

        with open(path, "w") as fh:
            json.dump(res, fh, indent=1)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
