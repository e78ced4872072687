"""The recorder before and after, in one run: the same 1 kHz sensor stream into both.

``python -m transition_detector.rostools.bench_recorder [--rate HZ] [--load N] [--course C] [--out DIR]``
starts the simulated eWalk (``sensor_bridge``), the ``detector``, the shipped ``recorder`` (wait-set takes,
10 000-deep sensor subscriptions) and the previous one (``--legacy-recorder``: SingleThreadedExecutor
callbacks, ``SENSOR_IN``'s 1 000-deep subscriptions), optionally with ``N`` busy processes loading the
machine, and prints per topic what the bridge published, what each recorder received and what its bag
holds, with each process's CPU.  Every number comes from the run itself: the bridge's last /diagnostics,
the recorders' closing lines and the bags read back.
"""

from __future__ import annotations

import argparse
import json
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

__all__ = ["compare_recorders", "main"]

COURSE = "stand:2,walk:8,stairs_up:8,walk:4,sit:4,walk:6,stairs_down:8,walk:4"


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process so far."""
    import os

    f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")


def _busy(seconds: float) -> None:  # pragma: no cover - a load process
    end = time.monotonic() + seconds
    x = 0
    while time.monotonic() < end:
        x += 1


def _start(module: str, params: dict, env: dict, log: Path, extra: tuple = ()) -> subprocess.Popen:
    args = [sys.executable, "-m", f"transition_detector.nodes.{module}", *extra, "--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    return subprocess.Popen(args, env=env, stdout=open(log, "w"), stderr=subprocess.STDOUT, text=True)


def _stop(procs: list) -> None:
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)


def _closing(log: Path) -> dict:
    """``topic -> received`` from a recorder's closing line (the legacy one prints totals only)."""
    text = log.read_text()
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"(/\S+) received (\d+) written \d+", text)}


def _published(diags: list) -> dict:
    from msg_bridge.contract import JOINT_TOPIC, LOAD_TOPICS

    out = {}
    for msg in diags:
        for st in msg.status:
            if st.name.endswith("sensor_bridge"):
                vals = {kv.key: kv.value for kv in st.values}
                for t in (JOINT_TOPIC, *LOAD_TOPICS):
                    k = "published" + t.replace("/", "_")
                    if k in vals:
                        out[t] = int(vals[k])
    return out


def _run(env: dict, out: Path, bags: dict, rate_hz: float, load: int, course: str) -> tuple:
    """Start the nodes, run the course with ``load`` busy processes; returns (diagnostics seen, CPU %, wall s)."""
    import multiprocessing as mp

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from msg_bridge.contract import DIAGNOSTICS_TOPIC, JOINT_TOPIC
    from msg_bridge.qos import DIAG

    ctx = rclpy.Context()
    rclpy.init(context=ctx, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = rclpy.create_node("bench_recorder", context=ctx)
    diags: list = []
    node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, diags.append, DIAG)
    ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    procs = {"detector": _start("detector_node", {}, env, out / "detector.log"),
             "shipped": _start("recorder", {"output": bags["shipped"].resolve()}, env, out / "shipped.log"),
             "legacy": _start("bench_recorder", {"output": bags["legacy"].resolve()}, env, out / "legacy.log",
                              ("--legacy-recorder",))}
    loaders = [mp.get_context("spawn").Process(target=_busy, args=(600.0,), daemon=True) for _ in range(load)]
    try:
        end = time.monotonic() + 30
        while node.count_subscribers(JOINT_TOPIC) < 3 and time.monotonic() < end:
            ex.spin_once(timeout_sec=0.1)
        if node.count_subscribers(JOINT_TOPIC) < 3:
            raise RuntimeError(f"the detector and the two recorders did not subscribe within 30 s; see {out}")
        procs["bridge"] = _start("sensor_bridge", {"driver": "sim", "course": f"'{course}'", "rate_hz": rate_hz,
                                                   "wait_for_subscribers": 3, "start_delay_s": 1.0}, env,
                                 out / "bridge.log")
        for p in loaders:
            p.start()
        cpu0 = {k: _cpu_s(p.pid) for k, p in procs.items()}
        t0 = time.monotonic()
        while procs["bridge"].poll() is None and time.monotonic() - t0 < 600:
            ex.spin_once(timeout_sec=0.1)
        wall = time.monotonic() - t0
        cpu = {k: (_cpu_s(p.pid) - cpu0[k]) / wall * 100 for k, p in procs.items() if k != "bridge"}
        for p in loaders:
            p.terminate()
        end = time.monotonic() + 3
        while time.monotonic() < end:  # the nodes' last /diagnostics
            ex.spin_once(timeout_sec=0.1)
    finally:
        for p in loaders:
            if p.is_alive():
                p.terminate()
        _stop([procs[k] for k in ("bridge", "detector", "shipped", "legacy") if k in procs])
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    return diags, cpu, wall


def compare_recorders(rate_hz: float = 1000.0, load: int = 0, course: str = COURSE,
                      out: str | Path = "out/bench_recorder") -> dict:
    """Run both recorders on one stream; returns per topic published, received and written by each, and CPU."""
    from msg_bridge.contract import JOINT_TOPIC, LOAD_TOPICS
    from transition_detector.bagio import read_bag
    from transition_detector.nodes.common import loopback_env

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    env = loopback_env()
    bags = {"shipped": out / "bag_shipped", "legacy": out / "bag_legacy"}
    for b in bags.values():
        if b.exists() and any(b.iterdir()):
            raise SystemExit(f"{b} exists and is not empty")
    diags, cpu, wall = _run(env, out, bags, rate_hz, load, course)
    published = _published(diags)
    res = {"rate_hz": rate_hz, "load_processes": load, "course": course, "seconds": round(wall, 1),
           "cpu_pct_of_a_core": {k: round(v, 1) for k, v in cpu.items()}, "topics": {}}
    written = {k: read_bag(b).topics for k, b in bags.items()}
    received = {k: _closing(out / f"{k}.log") for k in bags}
    for t in (JOINT_TOPIC, *LOAD_TOPICS):
        res["topics"][t] = {"published": published.get(t),
                            **{f"{k}_received": received[k].get(t) for k in bags},
                            **{f"{k}_written": written[k].get(t, 0) for k in bags}}
    res["shipped_closing_line"] = next((ln for ln in (out / "shipped.log").read_text().splitlines()
                                        if "closed" in ln), "")
    return res


def table(res: dict) -> str:
    lines = [f"recorder before/after, one run: {res['rate_hz']:g} Hz, {res['seconds']} s, {res['load_processes']} "
             f"busy load process(es); CPU % of a core: "
             + ", ".join(f"{k} {v}" for k, v in res["cpu_pct_of_a_core"].items()),
             f"  {'topic':<22}{'published':>10}{'shipped rx':>11}{'shipped bag':>12}{'legacy rx':>10}"
             f"{'legacy bag':>11}"]
    for t, r in res["topics"].items():
        lines.append(f"  {t:<22}{r['published']!s:>10}{r['shipped_received']!s:>11}{r['shipped_written']!s:>12}"
                     f"{r['legacy_received']!s:>10}{r['legacy_written']!s:>11}")
    lines.append("  shipped recorder's closing line: " + res["shipped_closing_line"])
    return "\n".join(lines)


def _legacy_main(args) -> int:
    """The recorder as it was: SingleThreadedExecutor callbacks, SENSOR_IN (depth 1 000)."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from transition_detector.nodes.common import SENSOR_IN, run_node
    from transition_detector.nodes.recorder import Recorder

    class LegacyRecorder(Recorder):
        SENSOR_QOS = SENSOR_IN

    def spin(node) -> None:
        ex = SingleThreadedExecutor()
        ex.add_node(node)
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.1)

    return run_node("recorder", LegacyRecorder, spin, args)


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--legacy-recorder"]:
        return _legacy_main(argv[1:])
    ap = argparse.ArgumentParser(prog="python -m transition_detector.rostools.bench_recorder")
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--load", type=int, default=0, help="busy processes loading the machine during the run")
    ap.add_argument("--course", default=COURSE)
    ap.add_argument("--out", default="out/bench_recorder")
    ap.add_argument("--json", help="write the figures as JSON")
    a = ap.parse_args(argv)
    res = compare_recorders(a.rate, a.load, a.course, a.out)
    print(table(res))
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
