"""``recorder``: the package's topics into rosbag2 MCAP.

Writes ``output/part_NNNN/`` rosbag2 directories (``metadata.yaml`` +
``part_NNNN.mcap``, written by ``rosbags``: readable by rosbags, the mcap
tools and ``ros2 bag info``) and ``output/recording.yaml`` naming the parts,
so ``transition-detector evaluate output`` reads the whole run as one.

* Subscribes with ``raw=True``: the recorded bytes are the wire CDR, nothing is
  deserialised.  The main thread takes them in a loop over one rclpy wait set
  (:class:`TakeLoop`: ``WaitSet`` + ``take_message``, ~4x cheaper per message
  than the executor's callback path) and only queues them; a writer thread
  does the file work.  Between waits the executor is spun without blocking
  for the 1 Hz /diagnostics timer, parameter services and DDS "message lost"
  events.  Without rclpy's private wait-set API it falls back to the
  EventsExecutor.
* The sensor subscriptions keep ``SENSOR_DEPTH`` (10 000, 10 s at 1 kHz)
  messages in DDS, so a stall of the whole process loses nothing either.
* Every ``flush_interval_s`` the pending chunk goes to disk (``fsync``): after a
  ``kill -9`` everything up to the last flush is readable by
  ``transition-detector evaluate`` (the part lacks only its summary).
* Chunks carry CRCs and each ends the file with a footer, so what ``kill -9``
  leaves is readable by the ``mcap`` package's standard reader too (see
  :mod:`transition_detector.bagio`).
* A new part starts when the current one exceeds ``split_size_mb`` or
  ``split_duration_s`` (0 = never).
* The queue to the writer thread holds at most ``QUEUE_MAX`` messages; beyond
  that (a stalled disk) messages are dropped and counted.  A write error (disk
  full) ends writing for good: the file is closed as it is (readable up to its
  last complete chunk), every later message is dropped and counted,
  /diagnostics says ERROR with the error and the count, and on SIGINT/SIGTERM
  the process prints one line and exits 1 at once.
* /diagnostics per topic: messages received, written and dropped by the
  recorder (``dropped_<topic>``); per sensor topic also missing (stamp gaps
  against the nominal rate, :class:`~transition_detector.nodes.common.StampGaps`:
  lost before the recorder) and ``dds_lost_<topic>`` (what the middleware
  reported lost).  Any loss turns the status WARN (lost upstream) or ERROR
  (dropped here), is logged as a warning when it happens, and is named per
  topic in the closing log line.
* The sensor topics use sensor-data QoS (as published), mode and ground truth
  are latched, transitions and diagnostics reliable.
"""

from __future__ import annotations

import collections
import sys
import threading
import time
from datetime import datetime
from pathlib import Path

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from lifecycle_msgs.msg import TransitionEvent
from sensor_msgs.msg import JointState
from std_msgs.msg import String, UInt8

from msg_bridge.cdr import header_stamp_ns
from msg_bridge.contract import ICF_TOPIC, MODE_ID_TOPIC
from msg_bridge.qos import DEBUG
from transition_detector.bagio import BagWriter
from transition_detector.nodes.common import (DIAG, DIAGNOSTICS_TOPIC, ERROR, EVENTS, JOINT_TOPIC, LATCHED,
                                              LOAD_TOPICS, MODE_TOPIC, OK, SENSOR_IN, TRANSITION_TOPIC, TRUTH_TOPIC,
                                              WARN, ParamError, Params, StampGaps, diagnostic_array, fail,
                                              run_node, topic_key)

#: messages queued for the writer thread at most (~16 s of the three sensor topics at 1 kHz)
QUEUE_MAX = 50_000
SENSOR_TOPICS = (JOINT_TOPIC, *LOAD_TOPICS)
#: a chunk goes to the OS at this uncompressed size (rosbags' own limit is 1 MiB): what a write error can lose
CHUNK_BYTES = 16_384
#: DDS history of the recorder's sensor subscriptions (10 s at 1 kHz; SENSOR_IN keeps 1 000)
SENSOR_DEPTH = 10_000
#: what the recorder subscribes the sensor topics with: SENSOR_IN, deeper
SENSOR_REC = QoSProfile(depth=SENSOR_DEPTH, reliability=ReliabilityPolicy.BEST_EFFORT,
                        durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)

#: topic -> (message class, ROS type name, QoS)
TOPICS = {
    JOINT_TOPIC: (JointState, "sensor_msgs/msg/JointState", SENSOR_IN),
    LOAD_TOPICS[0]: (WrenchStamped, "geometry_msgs/msg/WrenchStamped", SENSOR_IN),
    LOAD_TOPICS[1]: (WrenchStamped, "geometry_msgs/msg/WrenchStamped", SENSOR_IN),
    MODE_TOPIC: (String, "std_msgs/msg/String", LATCHED),
    MODE_ID_TOPIC: (UInt8, "std_msgs/msg/UInt8", LATCHED),
    ICF_TOPIC: (Vector3Stamped, "geometry_msgs/msg/Vector3Stamped", DEBUG),
    TRANSITION_TOPIC: (TransitionEvent, "lifecycle_msgs/msg/TransitionEvent", EVENTS),
    TRUTH_TOPIC: (String, "std_msgs/msg/String", LATCHED),
    DIAGNOSTICS_TOPIC: (DiagnosticArray, "diagnostic_msgs/msg/DiagnosticArray", DIAG),
}


def _bag_qos(profile):
    """The rosbags description of an rclpy QoS profile (kept in the bag for playback)."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    zero = QosTime(0, 0)
    return Qos(QosHistory.KEEP_LAST, profile.depth,
               (QosReliability.RELIABLE if profile.reliability == ReliabilityPolicy.RELIABLE
                else QosReliability.BEST_EFFORT),
               QosDurability.TRANSIENT_LOCAL if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
               else QosDurability.VOLATILE,
               zero, zero, QosLiveliness.AUTOMATIC, zero, False)


class TakeLoop:
    """Raw takes over one rclpy wait set: wait until a subscription has data, then
    drain every ready one through its handler (``handler(wire_bytes)``), at most
    ``burst`` messages per subscription per :meth:`poll`.

    Uses rclpy's implementation module (``WaitSet``, ``Subscription.take_message``;
    rclpy 7.1.6), which is not public API: :meth:`create` returns None when it is
    missing, and the caller falls back to an executor."""

    def __init__(self, wait_set, entries: list, burst: int) -> None:
        self.ws = wait_set
        self.entries = entries  # (subscription handle, its pointer, message type, handler)
        self.burst = burst

    @classmethod
    def create(cls, context, subs: list, burst: int = 2000) -> "TakeLoop | None":
        """``subs``: ``(rclpy Subscription, handler)`` pairs."""
        try:
            from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

            ws = _rclpy.WaitSet(len(subs), 0, 0, 0, 0, 0, context.handle)
            entries = [(s.handle, s.handle.pointer, s.msg_type, h) for s, h in subs]
            for hdl, *_ in entries:
                hdl.take_message  # noqa: B018 - the method this loop needs
        except (ImportError, AttributeError, TypeError):
            return None
        return cls(ws, entries, burst)

    def poll(self, timeout_s: float) -> int:
        """Wait up to ``timeout_s`` for data, take what is there; returns messages taken."""
        ws = self.ws
        ws.clear_entities()
        for hdl, *_ in self.entries:
            ws.add_subscription(hdl)
        ws.wait(int(timeout_s * 1e9))
        ready = ws.get_ready_entities("subscription")
        n = 0
        if not ready:
            return 0
        burst = self.burst
        for hdl, ptr, typ, handler in self.entries:
            if ptr not in ready:
                continue
            take = hdl.take_message
            for _ in range(burst):
                got = take(typ, True)
                if got is None:
                    break
                handler(got[0])
                n += 1
        return n


class Recorder(Node):
    #: the sensor topics' subscription QoS (a comparison run overrides it)
    SENSOR_QOS = SENSOR_REC

    def __init__(self, **kwargs) -> None:
        super().__init__("recorder", **kwargs)
        P = Params(self)
        out = P.declare("output", "", "output folder; empty = recordings/run_<date>_<time>")
        self.flush_interval_s = P.declare("flush_interval_s", 1.0, "flush to disk at least this often [s]",
                                          0.05, 60.0)
        split_mb = P.declare("split_size_mb", 0.0, "start a new part above this size [MB]; 0 = never", 0.0, 1e6)
        split_s = P.declare("split_duration_s", 0.0, "start a new part after this long [s]; 0 = never", 0.0, 1e6)
        topics = P.declare("topics", list(TOPICS), "topics to record (of the package's own)")
        compression = P.declare("compression", "zstd", "chunk compression inside the MCAP file",
                                choices=("zstd", "none"))
        P.check()
        unknown = [t for t in topics if t not in TOPICS]
        if unknown:
            raise ParamError(f"topics: {unknown} not recordable; allowed: {', '.join(TOPICS)}")
        self.root = Path(out or f"recordings/run_{datetime.now():%Y%m%d_%H%M%S}")
        if self.root.exists() and any(self.root.iterdir()):
            raise ParamError(f"output: {self.root} exists and is not empty; refusing to overwrite a recording")
        self.root.mkdir(parents=True, exist_ok=True)
        sel = {t: TOPICS[t] for t in topics}
        self.bag = BagWriter(self.root, {t: (tn, _bag_qos(q)) for t, (_, tn, q) in sel.items()},
                             int(split_mb * 1e6), int(split_s * 1e9), compression)
        self._init_counters(sel)
        self._thread = threading.Thread(target=self._writer_loop, name="bag-writer", daemon=True)
        self._thread.start()
        self.subs = []
        for t, (cls, _, qos) in sel.items():
            handler = self._callback(t)
            sub = self.create_subscription(cls, t, handler, self.SENSOR_QOS if t in SENSOR_TOPICS else qos,
                                           raw=True, event_callbacks=self._events(t))
            self.subs.append((sub, handler))
        self.pub_diag = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAG)
        self.create_timer(1.0, self._diagnostics)
        self.get_logger().info(f"recording {len(sel)} topics into {self.root}")

    def _init_counters(self, sel: dict) -> None:
        self.q: collections.deque = collections.deque()
        self.error = ""
        self.failed = False
        self.closed = False
        self.max_queue = 0
        self.received = dict.fromkeys(sel, 0)
        self.dropped_full = dict.fromkeys(sel, 0)    # queue full (take thread)
        self.dropped_failed = dict.fromkeys(sel, 0)  # queued when a write failed (writer thread)
        self.dropped_after_fail = dict.fromkeys(sel, 0)  # received after a write error (take thread)
        self.dds_lost = dict.fromkeys(sel, 0)        # reported by the middleware (message lost events)
        self.gaps = {t: StampGaps() for t in sel if t in SENSOR_TOPICS}
        self._reported_losses = 0
        self._wake = threading.Event()
        self._stop = threading.Event()

    def _events(self, topic: str):
        """Count what DDS reports lost on ``topic`` (None where the middleware cannot)."""
        from rclpy.event_handler import SubscriptionEventCallbacks

        def lost(info) -> None:
            self.dds_lost[topic] = int(info.total_count)

        return SubscriptionEventCallbacks(message_lost=lost)

    def _callback(self, topic: str):
        """The take path: count, stamp-check, queue (no file work here)."""
        clock = time.time_ns
        q = self.q
        put = q.append
        received = self.received
        full = self.dropped_full
        after_fail = self.dropped_after_fail
        gaps = self.gaps.get(topic)

        def on_message(data: bytes) -> None:
            received[topic] += 1
            if gaps is not None:
                try:
                    gaps.add(header_stamp_ns(data))
                except ValueError:
                    pass
            if self.failed:
                after_fail[topic] += 1
            elif len(q) >= QUEUE_MAX:
                full[topic] += 1
            else:
                put((topic, data, clock()))

        return on_message

    @property
    def dropped(self) -> int:
        """Messages received and not written (nor still queued)."""
        written = sum(self.bag.counts.values()) - self.bag.lost
        return max(sum(self.received.values()) - written - len(self.q), 0)

    def _writer_loop(self) -> None:
        self._next_flush = time.monotonic() + self.flush_interval_s
        q = self.q
        while True:
            n = len(q)
            if n > self.max_queue:
                self.max_queue = n
            if not n:
                if self._stop.is_set():
                    break
                self._stop.wait(0.005)
            for i in range(n):
                topic, data, ns = q.popleft()
                if self.failed:
                    self.dropped_failed[topic] += 1
                    continue
                try:
                    self.bag.write(topic, data, ns)
                    storage = self.bag.writer.storage
                    if storage.chunk.bio.tell() >= CHUNK_BYTES:
                        storage.close_chunk()  # to the OS, not fsync'ed: a write error loses at most this much
                except Exception as err:  # noqa: BLE001 - a full disk must be reported, not lost in a thread
                    self.dropped_failed[topic] += 1
                    self._fail(err)
                if i & 63 == 63:
                    self._flush_if_due()
            self._flush_if_due()

    def _flush_if_due(self) -> None:
        if not self.failed and time.monotonic() >= self._next_flush:
            try:
                self.bag.flush()
            except Exception as err:  # noqa: BLE001 - a full disk must be reported, not lost in a thread
                self._fail(err)
            self._next_flush = time.monotonic() + self.flush_interval_s

    def _fail(self, err: Exception) -> None:
        self.error = f"{type(err).__name__}: {err}"
        self.failed = True
        self.bag.abandon()
        if self.context.ok():
            self.get_logger().error(f"writing {self.root} failed: {self.error}; recording stopped, every further "
                                    f"message is dropped and counted; the bag reads up to its last complete chunk")

    def per_topic(self) -> dict[str, dict[str, int]]:
        """Per topic: received, written, dropped here, missing (stamp gaps) and DDS-reported lost."""
        out = {}
        for t, n in self.bag.counts.items():
            row = {"received": self.received[t], "written": n,
                   "dropped": self.dropped_full[t] + self.dropped_failed[t] + self.dropped_after_fail[t],
                   "dds_lost": self.dds_lost[t]}
            if t in self.gaps:
                row["missing"] = self.gaps[t].missing
            out[t] = row
        return out

    def _diagnostics(self) -> None:
        vals = {}
        rows = self.per_topic()
        for t, row in rows.items():
            k = topic_key(t)
            vals[f"received{k}"] = row["received"]
            vals[f"messages{k}"] = row["written"]
            vals[f"dropped{k}"] = row["dropped"]
            vals[f"dds_lost{k}"] = row["dds_lost"]
            if t in self.gaps:
                vals.update(self.gaps[t].values(t))
        dropped = self.dropped
        vals.update({"bytes": self.bag.bytes, "parts": len(self.bag.parts), "queue_max": self.max_queue,
                     "queue_limit": QUEUE_MAX, "sensor_depth": SENSOR_DEPTH, "dropped": dropped,
                     "output": str(self.root)})
        full = sum(self.dropped_full.values())
        upstream = sum(r.get("missing", 0) + r["dds_lost"] for r in rows.values())
        if self.error:
            lvl, msg = ERROR, f"write failed: {self.error}; {dropped} messages dropped"
        elif full:
            lvl, msg = ERROR, f"writer too slow: {full} messages dropped (queue full)"
        elif upstream:
            lvl, msg = WARN, f"recording; {upstream} sensor messages lost before the recorder: " + _losses(rows)
        else:
            lvl, msg = OK, "recording"
        if full + upstream > self._reported_losses and self.context.ok():
            self._reported_losses = full + upstream
            self.get_logger().warning(f"LOST messages: {_losses(rows)}")
        self.pub_diag.publish(diagnostic_array(self.get_clock().now().to_msg(), "transition_detector: recorder",
                                               lvl, msg, vals))

    def close(self) -> int | None:
        """Stop the writer thread and close the bag; returns 1 (after one line on
        stderr) if writing failed."""
        if self.closed:
            return 1 if self.failed else None
        self.closed = True
        self._stop.set()
        self._thread.join(timeout=10.0)
        if not self.failed:
            try:
                self.bag.close()
            except Exception as err:  # noqa: BLE001 - the summary did not fit on the disk
                self._fail(err)
        rows = self.per_topic()
        total = sum(self.bag.counts.values())
        lost = _losses(rows)
        line = (f"closed {self.root}: {total} messages in {len(self.bag.parts)} part(s), {self.dropped} dropped; "
                + "; ".join(f"{t} received {r['received']} written {r['written']}" for t, r in rows.items()
                            if t in SENSOR_TOPICS)
                + (f"; LOST: {lost}" if lost else "; nothing lost"))
        if self.context.ok():
            (self.get_logger().warning if lost else self.get_logger().info)(line)
        else:  # after SIGINT the context is gone (no rosout)
            print(f"[recorder] {line}", file=sys.stderr, flush=True)
        if self.failed:
            fail("recorder", f"writing {self.root} failed: {self.error}; {self.dropped} messages dropped; "
                             f"what was written reads up to its last complete chunk")
            return 1
        return None


def _losses(rows: dict) -> str:
    """``topic: 3 dropped here, 5 missing (stamp gaps)`` for every topic that lost something."""
    parts = []
    for t, r in rows.items():
        what = [f"{r['dropped']} dropped here" if r["dropped"] else "",
                f"{r.get('missing', 0)} missing (stamp gaps)" if r.get("missing") else "",
                f"{r['dds_lost']} reported lost by DDS" if r["dds_lost"] else ""]
        what = [w for w in what if w]
        if what:
            parts.append(f"{t}: " + ", ".join(what))
    return "; ".join(parts)


def run_loop(node: Recorder, spin_every_s: float = 0.05) -> None:
    """Take with :class:`TakeLoop`; spin the executor without blocking every
    ``spin_every_s`` (timer, parameter services, events).  Falls back to the
    EventsExecutor when the wait-set API is missing."""
    from rclpy.experimental import EventsExecutor

    loop = TakeLoop.create(node.context, node.subs)
    if loop is None:
        node.get_logger().warning("rclpy's wait-set API is missing: taking through the EventsExecutor")
        ex = EventsExecutor()
        ex.add_node(node)
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
        return
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    mono = time.monotonic
    next_spin = mono()
    while rclpy.ok():
        loop.poll(spin_every_s)
        if mono() >= next_spin:
            for _ in range(4):
                ex.spin_once(timeout_sec=0.0)
            next_spin = mono() + spin_every_s


def main(args=None) -> int:
    return run_node("recorder", Recorder, run_loop, args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
