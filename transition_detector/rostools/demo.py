"""``transition-detector demo``: the whole system on the simulated eWalk.

Starts three real node processes - ``sensor_bridge`` (driver ``sim``),
``detector`` and ``recorder`` - on loopback DDS, prints every transition as
the detector publishes it with its delay after the ground-truth change, stops
the nodes when the course ends, prints per sensor topic what the bridge
published and what the detector and the recorder received (from their
/diagnostics), then replays the bag through the core, scores both the replay
and the live output, checks they agree event for event, and writes a plot.

It refuses an ``--out`` whose ``bag/`` is not empty (nothing is deleted).  The
nodes run in sessions of their own and die with the demo (``PR_SET_PDEATHSIG``):
Ctrl-C or SIGTERM to the demo stops them in order (bridge, detector, recorder)
and the demo exits 130 / 143.
"""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time
from pathlib import Path

from transition_detector.errors import TransitionDetectorError

__all__ = ["run"]


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    """The child gets SIGTERM when the demo dies, even by SIGKILL (Linux)."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _start(name: str, module: str, params: dict, env: dict, logs: Path) -> subprocess.Popen:
    args = [sys.executable, "-m", f"transition_detector.nodes.{module}", "--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    with open(logs / f"{name}.log", "w") as log:
        # a session of its own: the terminal's Ctrl-C reaches the demo only, which stops the nodes in order
        return subprocess.Popen(args, env=env, stdout=log, stderr=subprocess.STDOUT, text=True,
                                start_new_session=True, preexec_fn=_die_with_parent)


def _stop(procs: list[subprocess.Popen], timeout: float = 10.0) -> None:
    """SIGTERM each (in the order given, waiting for each), then SIGKILL what is left.
    SIGTERM, not SIGINT: a node handles both alike once rclpy is up, and one
    still importing dies quietly instead of printing a KeyboardInterrupt."""
    end = time.monotonic() + timeout
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=max(end - time.monotonic(), 0.5))
            except subprocess.TimeoutExpired:
                pass
    for p in procs:
        if p.poll() is None:
            p.kill()
            p.wait(timeout=5)


class _Terminated(Exception):
    """SIGTERM to the demo."""


def _on_sigterm(signum, frame):
    raise _Terminated()


def _counts(diag: dict) -> list[str]:
    """Published vs received per sensor topic, from the nodes' last /diagnostics."""
    from msg_bridge.contract import JOINT_TOPIC, LOAD_TOPICS
    from transition_detector.nodes.common import topic_key

    b, d, r = (diag.get(f"transition_detector: {n}", {}) for n in ("sensor_bridge", "detector", "recorder"))
    lines = [f"  {'samples per topic':<24}{'published':>10}{'detector':>10}{'recorder':>10}"
             f"{'missing (stamp gaps)':>22}"]
    for t in (JOINT_TOPIC, *LOAD_TOPICS):
        k = topic_key(t)
        lines.append(f"  {t:<24}{b.get('published' + k, '?'):>10}{d.get('received' + k, '?'):>10}"
                     f"{r.get('received' + k, '?'):>10}{d.get('missing' + k, '?'):>11}{r.get('missing' + k, '?'):>11}")
    return lines


class _Monitor:
    """The demo's own node: prints ground-truth changes and detected transitions live, keeps /diagnostics."""

    def __init__(self, ctx) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        from diagnostic_msgs.msg import DiagnosticArray
        from lifecycle_msgs.msg import TransitionEvent
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String

        from msg_bridge.contract import DIAGNOSTICS_TOPIC, JOINT_TOPIC, TRANSITION_TOPIC, TRUTH_TOPIC
        from msg_bridge.conversions import msg_to_transition
        from msg_bridge.decode import time_to_ns
        from msg_bridge.qos import DIAG, EVENTS, LATCHED, SENSOR

        self._msg_to_transition, self._time_to_ns = msg_to_transition, time_to_ns

        self.node = rclpy.create_node("demo_monitor", context=ctx)
        self.ex = SingleThreadedExecutor(context=ctx)
        self.ex.add_node(self.node)
        self.state = {"joint_ns": None, "truth": None, "truth_ns": None, "truth_pending": False, "n": 0}
        self.diag: dict = {}
        self.node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC, self.on_diag, DIAG)
        self.node.create_subscription(JointState, JOINT_TOPIC, self.on_joint, SENSOR)
        self.node.create_subscription(String, TRUTH_TOPIC, self.on_truth, LATCHED)
        self.node.create_subscription(TransitionEvent, TRANSITION_TOPIC, self.on_tr, EVENTS)

    def on_joint(self, m) -> None:
        state = self.state
        state["joint_ns"] = self._time_to_ns(m.header.stamp)
        if state["truth_pending"]:  # a label takes effect at the next sample (as in the bag replay)
            state["truth_ns"], state["truth_pending"] = state["joint_ns"], False

    def on_truth(self, m) -> None:
        state = self.state
        if m.data != state["truth"]:
            if state["truth"] is not None:
                state["truth_pending"] = True
                print(f"  ground truth  -> {m.data}")
            state["truth"] = m.data

    def on_tr(self, m) -> None:
        state = self.state
        state["n"] += 1
        ns, src, dst = self._msg_to_transition(m)
        delay = "" if state["truth_ns"] is None or state["joint_ns"] is None else \
            f"delay {(ns - state['truth_ns']) * 1e-9:+.3f} s after the label"
        print(f"  DETECTED      {src.label} -> {dst.label}  {delay}", flush=True)

    def on_diag(self, m) -> None:
        for st in m.status:
            self.diag[st.name] = {kv.key: kv.value for kv in st.values}

    def spin_until(self, done, timeout_s: float = math.inf, procs: dict | None = None, logs: Path | None = None):
        """Spin until ``done()`` or the timeout; a node in ``procs`` that exits first is an error."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not done():
            self.ex.spin_once(timeout_sec=0.05)
            for name, p in (procs or {}).items():
                if p.poll() is not None:
                    raise TransitionDetectorError(f"{name} exited with {p.returncode}; see {logs / (name + '.log')}")

    def settled(self) -> bool:
        """The nodes' /diagnostics (1 Hz) after the end carry the final counts: all received what was published."""
        from msg_bridge.contract import JOINT_TOPIC
        from transition_detector.nodes.common import topic_key

        k = topic_key(JOINT_TOPIC)
        b = self.diag.get("transition_detector: sensor_bridge", {})
        return b.get("finished") == "True" and all(
            self.diag.get(f"transition_detector: {n}", {}).get("received" + k) == b.get("published" + k)
            for n in ("detector", "recorder"))


def _check_out(out: Path) -> tuple[Path, Path]:
    bag, logs = out / "bag", out / "logs"
    if bag.exists() and (not bag.is_dir() or any(bag.iterdir())):
        raise TransitionDetectorError(f"--out {out}: {bag} exists and is not empty; the demo deletes nothing: "
                                      f"remove it or choose another --out")
    logs.mkdir(parents=True, exist_ok=True)
    return bag, logs


def _run_course(mon: _Monitor, procs: dict, env: dict, logs: Path, bag: Path, det_params: dict,
                bridge_params: dict) -> None:
    """Start the detector and the recorder, wait for their subscriptions, run the bridge's course to its end."""
    from msg_bridge.contract import JOINT_TOPIC, TRUTH_TOPIC

    procs["detector"] = _start("detector", "detector_node", det_params, env, logs)
    procs["recorder"] = _start("recorder", "recorder", {"output": str(bag.resolve()), "flush_interval_s": 0.5},
                               env, logs)
    # everything subscribed before the first sample: wait for the detector and recorder
    node = mon.node
    mon.spin_until(lambda: node.count_subscribers(JOINT_TOPIC) >= 3 and node.count_subscribers(TRUTH_TOPIC) >= 2,
                   30.0, procs, logs)
    if node.count_subscribers(JOINT_TOPIC) < 3:
        raise TransitionDetectorError(f"detector and recorder did not subscribe within 30 s; see {logs}")
    procs["sensor_bridge"] = bridge = _start("sensor_bridge", "sensor_bridge", bridge_params, env, logs)
    print(f"course: {bridge_params['course'][1:-1]}")
    mon.spin_until(lambda: bridge.poll() is not None)
    if bridge.returncode != 0:
        raise TransitionDetectorError(f"sensor_bridge exited with {bridge.returncode}; see "
                                      f"{logs / 'sensor_bridge.log'}")
    mon.spin_until(mon.settled, 3.0)


def run(course: str, rate_hz: float, seed: int, out: Path, backend: str, config: str | None,
        speed: float = 1.0) -> int:
    import rclpy

    from transition_detector.nodes.common import loopback_env

    env = loopback_env()
    out = Path(out)
    bag, logs = _check_out(out)
    print(f"ROS 2 demo on loopback (ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}): sensor_bridge (sim) -> detector "
          f"({backend}) -> recorder; node logs in {logs}")
    det_params = {"backend": backend}
    if config:
        det_params["thresholds_file"] = str(Path(config).resolve())
    bridge_params = {"driver": "sim", "course": f"'{course}'", "rate_hz": rate_hz, "seed": seed, "speed": speed,
                     "wait_for_subscribers": 3}
    procs: dict[str, subprocess.Popen] = {}
    old_term = signal.signal(signal.SIGTERM, _on_sigterm)
    # Ctrl-C / SIGINT stops the demo even when it was started with SIGINT ignored (a background job of a
    # non-interactive shell inherits SIG_IGN, and then Python installs no KeyboardInterrupt of its own)
    old_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    ctx = rclpy.Context()
    # rclpy's own handlers would only shut the context down (and SIGTERM would kill
    # the demo before it stops the nodes): the demo handles its signals itself
    rclpy.init(context=ctx, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    mon = _Monitor(ctx)
    rc = 0
    try:
        _run_course(mon, procs, env, logs, bag, det_params, bridge_params)
    except KeyboardInterrupt:
        rc = 130
    except _Terminated:
        rc = 143
    finally:
        for sig in (signal.SIGTERM, signal.SIGINT):
            signal.signal(sig, signal.SIG_IGN)  # a second one must not cut the stopping short
        mon.node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        _stop([procs[n] for n in ("sensor_bridge", "detector", "recorder") if n in procs])
        signal.signal(signal.SIGTERM, old_term)
        signal.signal(signal.SIGINT, old_int)
    if rc:
        print("demo: interrupted; nodes stopped", file=sys.stderr)
        return rc
    print(f"live: {mon.state['n']} transitions published; nodes stopped.")
    print("\n".join(_counts(mon.diag)))
    print(f"Replaying the bag {bag}:")
    rc = _replay_bag(bag, backend, config, out)
    print(outputs_text(out, bag, logs))
    return rc


def outputs_text(out: Path, bag: Path, logs: Path) -> str:
    """Where the demo's outputs are and how to open them (printed at its end)."""
    from transition_detector.config import config_dir

    layout = config_dir() / "foxglove_layout.json"
    mcaps = sorted(bag.glob("part_*/*.mcap")) or [bag / "part_0000" / "part_0000.mcap"]
    cmds = [(f"transition-detector bag-info {bag}", "topics, counts, rates, stamp gaps"),
            (f"transition-detector evaluate {bag} --plot X.png", "replay and score it again")]
    width = max(len(c) for c, _ in cmds)
    return "\n".join([
        f"Outputs in {out}/:",
        f"  bag     {bag}/   ({len(mcaps)} part(s) of rosbag2 MCAP)",
        f"  scores  {out / 'demo_scores.json'}   (the accuracy tables above, as JSON)",
        f"  plot    {out / 'demo.png'}",
        f"  logs    {logs}/   (one per node)",
        "Open them:",
        *(f"  {c:<{width}}  # {what}" for c, what in cmds),
        f"  Foxglove: open {mcaps[0]}, then Layout > Import from file... {layout}",
    ])


def _replay_bag(bag: Path, backend: str, config: str | None, out: Path) -> int:
    """What ``transition-detector evaluate BAG --plot demo.png --json demo_scores.json`` prints and writes."""
    from transition_detector.pipeline import evaluate, evaluation_items
    from transition_detector.plotting import ReplayPlots
    from transition_detector.reporting import print_evaluation

    items, n, source = evaluation_items([str(bag)])
    plots = ReplayPlots(out / "demo.png", backend=backend)
    run = evaluate(items, n, source, backend=backend, config=config, plotter=plots)
    return print_evaluation(run, str(out / "demo_scores.json"), plots.paths)
