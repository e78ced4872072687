"""``detector``: the core detector as an rclpy lifecycle node.

Subscribes ``/ewalk/joint_states`` (sensor_msgs/JointState, rad) and
``/ewalk/insole/{left,right}`` (geometry_msgs/WrenchStamped, ``force.z`` N);
runs :class:`transition_detector.Detector` once per joint-state sample;
publishes ``/locomotion/mode`` (std_msgs/String, reliable + transient-local,
depth 1, on change), ``/locomotion/mode_id`` (std_msgs/UInt8, the ``Mode``
integer, same QoS), ``/locomotion/transition`` (lifecycle_msgs/TransitionEvent,
reliable, depth 20) and ``/diagnostics`` once a second.  Driven by the
subscriptions, not by a timer.

The loop (``executor``): ``waitset`` (default) takes the three sensor topics
raw from one rcl wait set (:mod:`transition_detector.nodes.waitset`) and
services the lifecycle and parameter services, QoS events and the
/diagnostics timer through a SingleThreadedExecutor when they are ready
(checked every 50 ms); it falls back to ``events`` when this rclpy has no wait
set to use.  ``events`` spins rclpy's EventsExecutor, ``single`` a
SingleThreadedExecutor.  What each costs: docs/BENCHMARKS.md.

What is published is built once, at configure, as wire bytes (one per mode and
per pair of modes) and reused: a transition costs its three ``publish(bytes)``
(``reuse_messages:=false`` builds rclpy messages each time, for the benchmark).
Under the wait-set loop the step does not publish: it queues what it would
publish (``outbox``) and the loop publishes it, in the same order, right after
the wake that ran the step, before it waits again (``flush_outbox``); the three
publishes to a subscriber in another process cost 0.3-0.8 ms, the step itself
tens of µs (docs/BENCHMARKS.md).  The other loops publish inside the step.

Debug outputs, off by default: ``debug_every_sample`` publishes a
TransitionEvent for every processed sample, stamped with that sample (start
and goal state both the current mode, empty label: not a transition), so an
outside subscriber can measure the latency on every sample;
``icf_debug`` publishes ``/locomotion/icf`` (geometry_msgs/Vector3Stamped, see
:meth:`DetectorNode._on_event`): per classifier event the ICF value, its cut
and the transition it was tested for.

Pairing loads with joint samples is by stamp (:mod:`transition_detector.pairing`,
the rule bag replay applies too), so that the live output equals an offline
replay of the same messages whatever order DDS delivers them in: a joint sample
stamped ``t`` takes, per foot, the latest load stamped at or before ``t``, and
the core sees ``stamp_s(t)``, as in bag replay.  It waits (in a short queue, no timer) until a load stamped at
or after ``t`` has arrived on both feet, or until a joint sample stamped more
than ``load_wait_s`` later arrives; a load older than ``load_max_age_s`` (or
none) makes the sample stale: counted, not run.  The queue never holds more
than ``_PENDING_MAX`` samples.

Stamps the node does not trust (before the core sees them):

* negative: rejected, counted (``rejected_negative_stamp``);
* a jump: a joint sample stamped further ahead of the last one than the data
  can have run meanwhile (``_JUMP_SLACK_S`` plus ``_PACE`` times the wall time
  since that sample arrived: replays up to 50x real time pass), or more than
  ``CLOCK_BACK_S`` (0.1 s, the core's) behind it.  It is held aside.  If the stream goes on in the old
  time base, the held samples are dropped and counted
  (``rejected_stamp_jump``): a single corrupt stamp costs that one sample.  If
  the stream goes on from the new stamp (the sensor's clock was stepped) for
  ``max(resync_s, max_gap_s)`` and at least 3 samples, the node adopts the new
  time base (``time_base_changes``): the core sees it as a gap, and the held
  samples run, so the mode is fresh again ``resync_s`` after the step.

Lifecycle (as ros2 demos do): configure reads and validates the parameters
and the thresholds file, creates the publishers and subscriptions; activate
starts publishing (and publishes the current mode); deactivate stops
publishing (a supervisor's gate; samples are still processed); cleanup,
shutdown and error processing destroy what configure created.  An invalid
request (activate while active, an unknown transition) is answered with
``success: false`` and the node keeps running.  ``autostart`` (default true)
configures and activates by itself; a configuration error then prints
``detector: error: ...`` (one line) and exits 2.

Parameters and the thresholds file: the file's ``detector:`` section (the
packaged ``config/thresholds.yaml`` when ``thresholds_file`` is empty) gives
every core parameter; only the parameters given explicitly (``--ros-args -p``,
a params file, ``parameter_overrides``, or set later through the parameter
service) override it.  After configure each core parameter reads back the
value in force.
"""

from __future__ import annotations

import sys
import time
from collections import deque

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.parameter import Parameter

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from lifecycle_msgs.msg import TransitionEvent
from sensor_msgs.msg import JointState
from std_msgs.msg import String, UInt8

import msg_bridge as mb
import msg_bridge.conversions as conv
from msg_bridge.contract import ICF_TOPIC, MODE_ID_TOPIC
from msg_bridge.qos import DEBUG
from transition_detector.classifiers import Backend
from transition_detector.config import FLAGS, PARAMETERS, load_config
from transition_detector.detector import CLOCK_BACK_S, Detector
from transition_detector.modes import TRANSITIONS, Mode
from transition_detector.pairing import HISTORY, LOAD_MAX_AGE_S, load_at, stamp_s
from transition_detector.nodes import waitset
from transition_detector.nodes.common import (DIAG, DIAGNOSTICS_TOPIC, EVENTS, JOINT_TOPIC, LATCHED, LOAD_TOPICS,
                                              MODE_TOPIC, OK, SENSOR_IN, STALE, TRANSITION_TOPIC, WARN,
                                              Params, StampGaps, diagnostic_array, fail, run_node)

_PENDING_MAX = 1000    # joint samples waiting for their loads, at most
#: under the wait-set loop a step queues what it publishes and the loop publishes it right after the wake, before
#: it waits again (False: published inside the step, as before; an A/B switch for bench_latency)
DEFER_PUBLISH = True
_PACE = 60             # stamps may advance this much faster than the wall clock (replays up to 50x)
_JUMP_SLACK_S = 1.0    # ... plus this much
_HOLD_MAX = 20_000     # samples of a new time base held aside, at most


def _ros_value(key: str, value: float) -> bool | float:
    """A core parameter as the node declares it: a flag as bool, the rest as double."""
    return bool(value) if key in FLAGS else float(value)


class DetectorNode(LifecycleNode):
    def __init__(self, **kwargs) -> None:
        super().__init__("transition_detector", **kwargs)
        self._declare_parameters()
        # the core parameters the user gave (command line, params file, constructor); the
        # thresholds file's detector: section gives the others
        overrides = getattr(self, "_parameter_overrides", {})
        self.explicit = {k for k in PARAMETERS if k in overrides}
        self._publishing_effective = False
        self.add_post_set_parameters_callback(self._on_parameters_set)
        self.det: Detector | None = None
        self.config_error = ""
        self.active = False
        self.mode_pub = self.tr_pub = self.mode_id_pub = self.icf_pub = None
        self.take_group = None         # the callback group of the sensor subscriptions (the wait-set loop's)
        self.executor_in_use = self.executor_kind
        self._subs: list = []
        self._sample_ns = 0            # sensor stamp of the sample the core is running (for the ICF events)
        self.loads = (deque(maxlen=HISTORY), deque(maxlen=HISTORY))  # (ns, N)
        self.pending: deque = deque()  # (core ns, sensor ns, thl, thr)
        self.held: list = []           # samples of a possible new time base: (ns, thl, thr)
        self.last_ns = None            # sensor stamp and arrival (monotonic ns) of the last accepted joint sample
        self.last_recv = 0
        self.offset_ns = 0             # core time = sensor stamp + offset (changes with the time base)
        self.newest_core = -1
        self.stale_loads = 0
        self.bad_msgs = 0
        self.negative_stamps = 0
        self.stamp_jumps = 0
        self.time_base_changes = 0
        self.pending_max = 0
        self.transitions = 0
        self.gaps = {t: StampGaps() for t in (JOINT_TOPIC, *LOAD_TOPICS)}
        self._received_last = 0
        self._window_start = time.monotonic()
        self.proc_us: list[float] = []
        self.processed = 0
        # defer_publish (set by the wait-set loop, which calls flush_outbox() after each wake): a step only
        # queues (source, target, sensor ns) of what it would publish; flush_outbox() publishes it
        self.outbox: list = []
        self.defer_publish = False
        self.diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAG)
        self.create_timer(1.0, self._diagnostics)
        # the pinned rclpy raises RCLError out of the executor on an invalid lifecycle
        # request (fixed upstream later): answer it with success=false instead
        srv = getattr(self, "_service_change_state", None)
        if srv is not None:
            self._change_state_cb = srv.callback
            srv.callback = self._on_change_state

    def _declare_parameters(self) -> None:
        """Every parameter, with its description and range; a bad value raises ParamError naming them all."""
        P = Params(self)
        self.thresholds_file = P.declare("thresholds_file", "", "thresholds YAML; empty = the packaged "
                                         "config/thresholds.yaml")
        backend = P.declare("backend", "threshold", "classifier back end", choices=Backend)
        self.backend = backend.value if isinstance(backend, Backend) else backend  # a bad one is in P.errors
        self.autostart = P.declare("autostart", True, "configure and activate at start-up")
        self.executor_kind = P.declare("executor", "waitset", "the loop: waitset (the sensor topics taken raw from "
                                       "one rcl wait set, the rest through an executor; falls back to events), "
                                       "events (rclpy.experimental.EventsExecutor) or single "
                                       "(SingleThreadedExecutor)", choices=("waitset", "events", "single"))
        self.reuse_messages = P.declare("reuse_messages", True, "publish wire bytes built once at configure "
                                        "(false: build rclpy messages per publish; an A/B switch for the benchmark)")
        self.debug_every_sample = P.declare("debug_every_sample", False, "debug: publish a TransitionEvent on "
                                            "/locomotion/transition for every processed sample, stamped with it "
                                            "(start = goal = the current mode, empty label), to measure latency")
        self.icf_debug = P.declare("icf_debug", False, "debug: publish /locomotion/icf (Vector3Stamped: ICF value, "
                                   "its cut, index of the transition tested) at every classifier event")
        self.raw_input = P.declare("raw_input", True, "read the sensor messages from their wire bytes (msg_bridge.cdr) "
                                   "instead of rclpy message objects (an A/B switch for the benchmark)")
        self.load_max_age_s = P.declare("load_max_age_s", LOAD_MAX_AGE_S, "a paired foot load older than this "
                                        "makes the "
                                        "sample stale (counted, skipped) [s]", 0.001, 10.0)
        self.load_wait_s = P.declare("load_wait_s", 0.01, "wait at most this much later data for a sample's "
                                     "loads [s]", 0.0, 1.0)
        for k, spec in PARAMETERS.items():  # flags as bool (true/false; 0/1 taken), the rest as double
            P.declare(k, _ros_value(k, spec.default), f"{spec.description} [{spec.unit}]", spec.lo, spec.hi)
        P.check()

    # -- lifecycle -------------------------------------------------------------
    def _on_change_state(self, req, resp):
        tid, label = req.transition.id, req.transition.label
        sm = self._state_machine
        allowed = {t[0]: t[1] for t in sm.available_transitions}
        if (label and label not in allowed.values()) or (not label and tid not in allowed):
            resp.success = False
            self.get_logger().warning(f"lifecycle request {label or tid} rejected: not available in state "
                                      f"{sm.current_state[1]} (available: {', '.join(allowed.values())})")
            return resp
        try:
            return self._change_state_cb(req, resp)
        except Exception as err:  # noqa: BLE001 - rclpy's RCLError: the node must keep running
            resp.success = False
            self.get_logger().warning(f"lifecycle request {label or tid} failed: {err}")
            return resp

    def _on_parameters_set(self, params) -> None:
        if not self._publishing_effective:
            self.explicit |= {p.name for p in params if p.name in PARAMETERS}

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        path = self.get_parameter("thresholds_file").value or None
        try:
            overrides = {k: float(self.get_parameter(k).value) for k in sorted(self.explicit)}
            cfg = load_config(path, overrides=overrides or None)
            self.det = Detector(cfg, backend=self.backend)
        except Exception as err:  # noqa: BLE001 - any malformed file: one line, not a traceback
            msg = " ".join(str(err).split()) or type(err).__name__
            src = str(path) if path else "packaged thresholds"
            self.config_error = f"configuration rejected: {msg if src in msg else f'{src}: {msg}'}"
            self.get_logger().error(self.config_error)
            return TransitionCallbackReturn.FAILURE
        self.config_error = ""
        ev = cfg.events
        self._publishing_effective = True  # every core parameter reads back the value in force
        try:
            self.set_parameters([Parameter(k, value=_ros_value(k, getattr(ev, k))) for k in PARAMETERS
                                 if k not in self.explicit and hasattr(ev, k)])
        finally:
            self._publishing_effective = False
        self.max_age_ns = int(self.load_max_age_s * 1e9)
        self.wait_ns = int(self.load_wait_s * 1e9)
        self.max_gap_ns = int(ev.max_gap_s * 1e9)
        self.back_ns = int(CLOCK_BACK_S * 1e9)  # a stamp this far back is a clock step, as in the core
        self.adopt_ns = int(max(ev.resync_s, ev.max_gap_s) * 1e9)
        self._reset_stream()
        self.mode_pub = self.create_publisher(String, MODE_TOPIC, LATCHED)
        self.mode_id_pub = self.create_publisher(UInt8, MODE_ID_TOPIC, LATCHED)
        self.tr_pub = self.create_publisher(TransitionEvent, TRANSITION_TOPIC, EVENTS)
        self._build_outputs()
        # raw=True: the wire bytes, read by msg_bridge.cdr in 1-3 us instead of rclpy's 40-55 us
        # deserialisation per message (docs/BENCHMARKS.md)
        raw = self.raw_input
        if raw:
            self._read_joints, self._read_load = mb.joint_state_cdr_to_thighs, mb.wrench_cdr_to_load
        else:
            self._read_joints, self._read_load = mb.joint_state_to_thighs, mb.wrench_to_load
        group = self.take_group
        self._subs = [
            self.create_subscription(JointState, JOINT_TOPIC, self.on_joints, SENSOR_IN, raw=raw,
                                     callback_group=group),
            self.create_subscription(WrenchStamped, LOAD_TOPICS[0], self.on_load_left, SENSOR_IN, raw=raw,
                                     callback_group=group),
            self.create_subscription(WrenchStamped, LOAD_TOPICS[1], self.on_load_right, SENSOR_IN, raw=raw,
                                     callback_group=group),
        ]
        self.get_logger().info(f"configured: {cfg.source}, back end {self.backend}"
                               + (f", parameters {', '.join(sorted(self.explicit))} from ROS" if self.explicit else ""))
        return TransitionCallbackReturn.SUCCESS

    def _build_outputs(self) -> None:
        """What is published, built once: wire bytes per mode and per pair of modes, the ICF event rules."""
        modes = tuple(Mode)
        self._mode_wire = {m: conv.message_wire(mb.mode_to_msg(m)) for m in modes}
        self._mode_id_wire = {m: conv.message_wire(conv.mode_to_id_msg(m)) for m in modes}
        self._tr_wire = {(a, b): conv.transition_wire(a, b, "" if a == b else None) for a in modes for b in modes}
        self._icf_msg = Vector3Stamped()
        # (mode, event kind) -> (index in TRANSITIONS, feature, classifier config, labels per leg)
        self._icf_rules = {(s.source, int(s.event)): (float(i), s.feature, self.det.config.classifiers[s.name],
                                                      {leg: f"{s.name}/{s.feature}/{leg}" for leg in ("left", "right")})
                           for i, s in enumerate(TRANSITIONS)}
        if self.icf_debug:
            self.icf_pub = self.create_publisher(Vector3Stamped, ICF_TOPIC, DEBUG)
            self.det.set_event_sink(self._on_event)

    def _publish_mode(self, mode: Mode) -> None:
        if self.reuse_messages:
            self.mode_pub.publish(self._mode_wire[mode])
            self.mode_id_pub.publish(self._mode_id_wire[mode])
        else:
            self.mode_pub.publish(mb.mode_to_msg(mode))
            self.mode_id_pub.publish(conv.mode_to_id_msg(mode))

    def _on_event(self, t_s: float, leg: str, kind, x: float, features: dict) -> None:
        """The core's event sink (``icf_debug``): one ``/locomotion/icf`` message per classifier event.

        Type: ``geometry_msgs/Vector3Stamped``, from common_interfaces, because Foxglove plots its numbers
        directly and against ``header.stamp`` (here the sensor sample's stamp, so the values line up with the
        thigh angles of the same bag): ``vector.x`` = the ICF value tested (deg, or deg/s for ICF-3),
        ``vector.y`` = the classifier's cut nearest to it (same unit), ``vector.z`` = index in
        ``transition_detector.modes.TRANSITIONS`` of the transition it was tested for (0 W->S, 1 S->W,
        2 W->SA, 3 SA->W, 4 W->SD, 5 SD->W: a plot selects one with ``{vector.z==2}``), ``header.frame_id``
        = a readable label, ``walk_to_stair_ascent/icf1/left`` (not a TF frame).  Rejected: Float64MultiArray
        (no stamp, anonymous fields), diagnostic_msgs/KeyValue and String (text only), JointState (named
        arrays of a different meaning); a message of our own is not in common_interfaces and would need an
        interface package.  An event the current mode has no classifier for is not published, and one the
        one-step rule skips is (the core does not tell); a transition decided by another rule (the level
        step that ends a stair mode, quiet standing, posture after a gap) has no event here."""
        rule = self._icf_rules.get((self.det.mode, int(kind)))
        if rule is None or not self.active:
            return
        index, feature, cfg, labels = rule
        value = features.get(feature, x)
        self.icf_pub.publish(conv.icf_event_to_msg(self._sample_ns, labels[leg], value, cfg.nearest_threshold(value),
                                                   index, self._icf_msg))

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = True
        self._publish_mode(self.det.mode)
        self.get_logger().info(f"activated: publishing, mode {self.det.mode.label} ({self.det.mode_reason})")
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        self.get_logger().info("deactivated: detecting, not publishing")
        return super().on_deactivate(state)

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        self.get_logger().info("cleaned up: subscriptions and publishers destroyed")
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._release()
        self.get_logger().info(f"shut down from {state.label}")
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.get_logger().error(f"error processing from {state.label}: back to unconfigured")
        self._release()
        return TransitionCallbackReturn.SUCCESS

    def _release(self) -> None:
        """Undo on_configure: no subscription, publisher or detector is left."""
        self.active = False
        self.outbox.clear()
        for s in self._subs:
            self.destroy_subscription(s)
        self._subs = []
        for p in (self.mode_pub, self.tr_pub, self.mode_id_pub, self.icf_pub):
            if p is not None:
                self.destroy_publisher(p)
        self.mode_pub = self.tr_pub = self.mode_id_pub = self.icf_pub = None
        self.det = None
        self._reset_stream()

    def _reset_stream(self) -> None:
        self.pending.clear()
        self.held.clear()
        for h in self.loads:
            h.clear()
        self.last_ns = None
        self.offset_ns = 0
        self.newest_core = -1

    # -- data ------------------------------------------------------------------
    def on_load_left(self, raw: bytes) -> None:
        self.on_load(0, raw)

    def on_load_right(self, raw: bytes) -> None:
        self.on_load(1, raw)

    def on_load(self, side: int, raw: bytes) -> None:
        try:
            ns, v = self._read_load(raw)
        except ValueError:
            self.bad_msgs += 1
            return
        self.gaps[LOAD_TOPICS[side]].add(ns)
        if ns < 0:
            self.negative_stamps += 1
            return
        self.loads[side].append((ns, v))
        if self.pending:
            self._drain()

    def on_joints(self, raw: bytes) -> None:
        try:
            ns, thl, thr = self._read_joints(raw)
        except ValueError:
            self.bad_msgs += 1
            return
        self.gaps[JOINT_TOPIC].add(ns)
        if self.det is None:
            return
        if ns < 0:
            self.negative_stamps += 1
            return
        now = time.monotonic_ns()
        last = self.last_ns
        if last is not None:
            d = ns - last
            if d > _JUMP_SLACK_NS + _PACE * (now - self.last_recv) or d < -self.back_ns:
                self._hold(ns, thl, thr, now)
                return
            if self.held:  # the old time base goes on: what was held was a glitch
                self.stamp_jumps += len(self.held)
                self.held.clear()
            if d > 0:
                self.last_ns, self.last_recv = ns, now
        else:
            self.last_ns, self.last_recv = ns, now
        self._queue(ns, thl, thr)
        self._drain()

    def _queue(self, ns: int, thl: float, thr: float) -> None:
        core = ns + self.offset_ns
        if core > self.newest_core:
            self.newest_core = core
        self.pending.append((core, ns, thl, thr))
        if len(self.pending) > self.pending_max:
            self.pending_max = len(self.pending)

    def _hold(self, ns: int, thl: float, thr: float, now: int) -> None:
        """A stamp far from the stream's: a glitch, or the start of a new time base."""
        held = self.held
        if held and 0 < ns - held[-1][0] <= self.max_gap_ns and len(held) < _HOLD_MAX:
            held.append((ns, thl, thr))
        else:
            self.stamp_jumps += len(held)
            held.clear()
            held.append((ns, thl, thr))
        if len(held) >= 3 and held[-1][0] - held[0][0] >= self.adopt_ns:
            # the new time base holds: the core sees a gap, then the held samples
            self.time_base_changes += 1
            self.offset_ns = self.newest_core + 2 * self.max_gap_ns - held[0][0]
            self.last_ns, self.last_recv = held[-1][0], now
            for s in held:
                self._queue(*s)
            held.clear()
            self._drain()

    def _drain(self) -> None:
        newest = self.newest_core
        lo, ro = self.loads
        pending = self.pending
        while pending:
            core, ns = pending[0][0], pending[0][1]
            if not (lo and ro and lo[-1][0] >= ns and ro[-1][0] >= ns) and newest - core <= self.wait_ns \
                    and len(pending) <= _PENDING_MAX:
                return  # a load for this sample may still be on its way
            core, ns, thl, thr = pending.popleft()
            ll, lr = load_at(lo, ns, self.max_age_ns), load_at(ro, ns, self.max_age_ns)
            if ll is None or lr is None:
                self.stale_loads += 1
                continue
            t0 = time.perf_counter()
            self._sample_ns = ns
            tr = self.det.update(stamp_s(core), thl, thr, ll, lr)
            self.proc_us.append((time.perf_counter() - t0) * 1e6)
            self.processed += 1
            if tr is not None:
                self.transitions += 1
                if self.active:
                    self._publish_transition(tr, ns)
            elif self.debug_every_sample and self.active:
                mode = self.det.mode
                if self.defer_publish:
                    self.outbox.append((mode, mode, ns))
                else:
                    self.tr_pub.publish(conv.stamp_wire(self._tr_wire[(mode, mode)], ns))

    def _publish_transition(self, tr, ns: int) -> None:
        if self.defer_publish and self.reuse_messages:  # flush_outbox() publishes it right after the step
            self.outbox.append((tr.source, tr.target, ns))
            return
        if self.reuse_messages:
            self.tr_pub.publish(conv.stamp_wire(self._tr_wire[(tr.source, tr.target)], ns))
        else:
            self.tr_pub.publish(mb.transition_to_msg(tr, ns))
        self._publish_mode(tr.target)

    def flush_outbox(self) -> None:
        """Publish what the steps queued (``defer_publish``), in order, exactly as a step would have: per
        transition its TransitionEvent, mode and mode_id; per debug sample (source = target) its
        TransitionEvent.  The wait-set loop calls this after each wake, before it waits again."""
        out = self.outbox
        if not out:
            return
        tr_wire, stamp, tr = self._tr_wire, conv.stamp_wire, self.tr_pub.publish
        for source, target, ns in out:
            tr(stamp(tr_wire[(source, target)], ns))
            if source != target:
                self.mode_pub.publish(self._mode_wire[target])
                self.mode_id_pub.publish(self._mode_id_wire[target])
        out.clear()

    # -- /diagnostics ------------------------------------------------------------
    def diagnostic_values(self) -> tuple[bytes, str, dict]:
        now = time.monotonic()
        dt = max(now - self._window_start, 1e-9)
        received = self.gaps[JOINT_TOPIC].received
        window = received - self._received_last
        vals: dict = {"input_rate_hz": f"{window / dt:.1f}", "samples_total": str(self.processed)}
        self._window_start, self._received_last = now, received
        if self.proc_us:
            import numpy as np

            vals["processing_median_us"] = f"{float(np.median(self.proc_us)):.1f}"
            vals["processing_p99_us"] = f"{float(np.percentile(self.proc_us, 99)):.1f}"
            vals["processing_max_us"] = f"{max(self.proc_us):.1f}"
            self.proc_us = []
        for t, g in self.gaps.items():
            vals.update(g.values(t))
        det = self.det
        faults = tuple(getattr(det, "active_faults", ())) if det is not None else ()
        if det is not None:
            vals.update({f"rejected_{k}": v for k, v in det.rejected.items()})
            vals.update({"mode": det.mode.label, "stale": det.stale, "transitions": self.transitions})
            vals["active_faults"] = ",".join(faults) if faults else "none"
            vals.update({f"fault_{k}": v for k, v in dict(getattr(det, "fault_counts", {}) or {}).items()})
        vals.update({"rejected_negative_stamp": self.negative_stamps, "rejected_stamp_jump": self.stamp_jumps,
                     "time_base_changes": self.time_base_changes, "held_samples": len(self.held),
                     "pending": len(self.pending), "pending_max": self.pending_max,
                     "stale_load_samples": self.stale_loads, "bad_messages": self.bad_msgs,
                     "backend": self.backend, "active": self.active, "executor": self.executor_in_use})
        if det is None:
            lvl, msg = WARN, self.config_error or "not configured"
        elif window == 0:
            lvl, msg = STALE, "no sensor data"
        elif faults:
            lvl, msg = WARN, "sensor faults: " + ", ".join(faults)
        elif det.stale:
            lvl, msg = WARN, "mode stale (start-up or data gap)"
        else:
            lvl, msg = OK, det.mode.label
        return lvl, msg, vals

    def _diagnostics(self) -> None:
        lvl, msg, vals = self.diagnostic_values()
        self.diag_pub.publish(diagnostic_array(self.get_clock().now().to_msg(), "transition_detector: detector",
                                               lvl, msg, vals))


_JUMP_SLACK_NS = int(_JUMP_SLACK_S * 1e9)


def _run(node: DetectorNode) -> int | None:
    kind = node.executor_kind
    if kind == "waitset" and not waitset.AVAILABLE:
        node.get_logger().warning("executor waitset: this rclpy has no wait set in its implementation module; "
                                  "using the EventsExecutor")
        kind = "events"
    node.executor_in_use = kind
    if kind == "events":
        from rclpy.experimental import EventsExecutor

        executor = EventsExecutor()
    else:
        executor = SingleThreadedExecutor()
    if kind == "waitset":
        node.take_group = waitset.TakenByLoop()  # before configure creates the subscriptions
    executor.add_node(node)
    if node.autostart:
        if node.trigger_configure() != TransitionCallbackReturn.SUCCESS:
            return fail("detector", node.config_error or "configure failed")
        node.trigger_activate()
    if kind == "waitset":
        node.defer_publish = DEFER_PUBLISH
        loop = waitset.WaitSetLoop(node, executor, after_wake=node.flush_outbox if DEFER_PUBLISH else None)
        try:
            loop.run()
        finally:  # also on the signal's KeyboardInterrupt: the moment the loop stopped, in the log
            node.get_logger().info(f"loop stopped: {loop.wakes} wakes, {loop.checks} housekeeping checks, "
                                   f"{loop.serviced} service/timer callbacks")
        return None
    while rclpy.ok():  # spun with a timeout: the EventsExecutor ignores signals otherwise
        executor.spin_once(timeout_sec=0.1)
    return None


def main(args=None) -> int:
    return run_node("detector", DetectorNode, _run, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
