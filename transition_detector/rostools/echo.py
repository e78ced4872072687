"""``transition-detector echo TOPIC``: one line per message of a live topic, in the package's units.

What ``ros2 topic echo`` does for a PyPI install without ros2cli, on loopback only
(:func:`~transition_detector.nodes.common.loopback_env`: ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``,
``ROS_DOMAIN_ID`` as set or 57, the demo's).  The package's topics are subscribed at once with the QoS
their publishers use; any other topic once a publisher of it shows up (its type and QoS from the graph).
Lines, by message type:

* ``sensor_msgs/JointState``: the stamp (s) and each joint's angle in degrees (velocity in deg/s);
* ``geometry_msgs/WrenchStamped``: the stamp and the vertical load ``force.z`` in N;
* ``std_msgs/String`` / ``std_msgs/UInt8``: the mode (``mode_id`` with its name);
* ``lifecycle_msgs/TransitionEvent``: ``source -> target`` and the stamp of the sensor sample that caused it;
* ``geometry_msgs/Vector3Stamped`` on the ICF debug topic: the feature's value and its cut, with units;
* ``diagnostic_msgs/DiagnosticArray``: level, name and message of each status;
* anything else: the message's fields.

``--count N`` stops after N messages, ``--timeout S`` after S seconds (exit 1 if fewer than N, or none,
arrived); Ctrl-C or SIGTERM stops it with exit 0.
"""

from __future__ import annotations

import importlib
import math
import signal
import sys
import time

from transition_detector.errors import TransitionDetectorError

__all__ = ["format_message", "run"]

_LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}


def _stamp(msg) -> str:
    s = msg.header.stamp
    return f"stamp {s.sec}.{s.nanosec:09d}"[:-3] + " s"


def _joint_state(topic: str, m) -> str:
    parts = [_stamp(m)]
    for i, name in enumerate(m.name):
        deg = math.degrees(m.position[i]) if i < len(m.position) else math.nan
        vel = f" ({math.degrees(m.velocity[i]):+.1f} deg/s)" if i < len(m.velocity) else ""
        parts.append(f"{name} {deg:.2f} deg{vel}")
    return "  ".join(parts)


def _wrench(topic: str, m) -> str:
    f = m.wrench.force
    side = f" [{m.header.frame_id}]" if m.header.frame_id else ""
    extra = f" (x {f.x:.1f} N, y {f.y:.1f} N)" if f.x or f.y else ""
    return f"{_stamp(m)}  load {f.z:.1f} N{extra}{side}"


def _string(topic: str, m) -> str:
    return f"mode {m.data}" if topic.endswith("mode") else repr(m.data)


def _uint8(topic: str, m) -> str:
    from transition_detector.modes import Mode

    if topic.endswith("mode_id"):
        try:
            return f"mode_id {m.data} ({Mode(m.data).label})"
        except ValueError:
            return f"mode_id {m.data} (no such mode)"
    return str(m.data)


def _transition(topic: str, m) -> str:
    t = int(m.timestamp)
    return (f"{m.start_state.label} -> {m.goal_state.label}  ({m.transition.label}) at sample stamp "
            f"{t // 1_000_000_000}.{t % 1_000_000_000:09d}"[:-3] + " s")


def _vector3(topic: str, m) -> str:
    from transition_detector.modes import FEATURE_UNITS

    v = m.vector
    parts = m.header.frame_id.split("/")
    if len(parts) == 3 and parts[1] in FEATURE_UNITS:  # the ICF debug topic: transition/feature/leg
        unit = FEATURE_UNITS[parts[1]]
        return (f"{_stamp(m)}  {parts[0]} {parts[1]} ({parts[2]} leg): {v.x:.2f} {unit}, cut {v.y:.2f} {unit}, "
                f"{'passes' if v.x > v.y else 'below the cut'}")
    return f"{_stamp(m)}  x {v.x:g}  y {v.y:g}  z {v.z:g}  [{m.header.frame_id}]"


def _level(s) -> str:
    lvl = s.level[0] if isinstance(s.level, (bytes, bytearray)) else int(s.level)
    return _LEVELS.get(lvl, str(lvl))


def _diagnostics(topic: str, m) -> str:
    return "; ".join(f"{_level(s)} {s.name}: {s.message}" for s in m.status) or "(no status)"


_FORMATS = {
    "sensor_msgs/msg/JointState": _joint_state,
    "geometry_msgs/msg/WrenchStamped": _wrench,
    "std_msgs/msg/String": _string,
    "std_msgs/msg/UInt8": _uint8,
    "lifecycle_msgs/msg/TransitionEvent": _transition,
    "geometry_msgs/msg/Vector3Stamped": _vector3,
    "diagnostic_msgs/msg/DiagnosticArray": _diagnostics,
}


def format_message(topic: str, type_name: str, msg) -> str:
    """The one line ``echo`` prints for ``msg`` (of ROS type ``type_name``) received on ``topic``."""
    fmt = _FORMATS.get(type_name)
    if fmt is not None:
        return fmt(topic, msg)
    fields = getattr(msg, "get_fields_and_field_types", None)
    if fields is None:
        return str(msg)
    return "  ".join(f"{k} {getattr(msg, k)!r}" for k in fields())


def _known() -> dict:
    """The package's topics: ROS type name and the QoS their publishers use."""
    from msg_bridge.contract import DIAGNOSTICS_TOPIC, JOINT_TOPIC, LOAD_TOPICS, MODE_TOPIC, TRANSITION_TOPIC, \
        TRUTH_TOPIC
    from msg_bridge.qos import DIAG, EVENTS, LATCHED, SENSOR_IN

    return {JOINT_TOPIC: ("sensor_msgs/msg/JointState", SENSOR_IN),
            LOAD_TOPICS[0]: ("geometry_msgs/msg/WrenchStamped", SENSOR_IN),
            LOAD_TOPICS[1]: ("geometry_msgs/msg/WrenchStamped", SENSOR_IN),
            MODE_TOPIC: ("std_msgs/msg/String", LATCHED), TRUTH_TOPIC: ("std_msgs/msg/String", LATCHED),
            TRANSITION_TOPIC: ("lifecycle_msgs/msg/TransitionEvent", EVENTS),
            DIAGNOSTICS_TOPIC: ("diagnostic_msgs/msg/DiagnosticArray", DIAG)}


def _message_class(type_name: str):
    pkg, _, name = type_name.partition("/msg/")
    try:
        return getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ImportError, AttributeError):
        raise TransitionDetectorError(f"type {type_name}: its message package is not installed") from None


def _discover(node, ex, topic: str, end: float):
    """Type and QoS of a topic not of the package, from its first publisher in the graph (or None at ``end``)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    said = False
    while time.monotonic() < end:
        infos = node.get_publishers_info_by_topic(topic)
        if infos:
            q = infos[0].qos_profile
            best_effort = any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos)
            latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
            return infos[0].topic_type, QoSProfile(
                depth=max(q.depth, 10), history=HistoryPolicy.KEEP_LAST,
                reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
        if not said:
            print(f"echo: waiting for a publisher of {topic} (its type is not known before)", file=sys.stderr,
                  flush=True)
            said = True
        ex.spin_once(timeout_sec=0.1)
    return None


def _on_signal(signum, frame):
    raise KeyboardInterrupt


def _spin(ex, got: list, count: int | None, end: float) -> None:
    while time.monotonic() < end and (count is None or got[0] < count):
        ex.spin_once(timeout_sec=min(0.1, max(end - time.monotonic(), 0.0)))


def run(topic: str, count: int | None = None, timeout_s: float | None = None, out=None) -> int:
    """Print ``topic``'s messages until ``count`` of them or ``timeout_s``; 0, or 1 if too few arrived."""
    from transition_detector.nodes.common import loopback_env

    out = out or sys.stdout
    topic = topic if topic.startswith("/") else "/" + topic
    if count is not None and count < 1 or timeout_s is not None and not timeout_s > 0:
        raise TransitionDetectorError("--count and --timeout must be > 0")
    env = loopback_env()  # before rclpy starts: loopback only, the demo's domain unless set
    import rclpy

    ctx = rclpy.Context()
    rclpy.init(context=ctx, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    # Ctrl-C and SIGTERM stop it (SIGINT too when the shell started it with SIGINT ignored, in the background)
    old = {sig: signal.signal(sig, _on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    end = time.monotonic() + (timeout_s if timeout_s is not None else math.inf)
    got = [0]
    try:
        node = rclpy.create_node("echo", context=ctx, start_parameter_services=False)
        ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        spec = _known().get(topic) or _discover(node, ex, topic, end)
        if spec is None:
            print(f"echo: no publisher of {topic} within {timeout_s:g} s (ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']})",
                  file=sys.stderr)
            return 1
        type_name, qos = spec

        def on_msg(msg) -> None:
            if count is None or got[0] < count:
                got[0] += 1
                print(format_message(topic, type_name, msg), file=out, flush=True)

        node.create_subscription(_message_class(type_name), topic, on_msg, qos)
        print(f"echo: {topic} ({type_name}), ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}, loopback only",
              file=sys.stderr, flush=True)
        _spin(ex, got, count, end)
    except KeyboardInterrupt:
        return 0
    finally:
        for sig in old:
            signal.signal(sig, signal.SIG_IGN)
        rclpy.try_shutdown(context=ctx)
        for sig, handler in old.items():
            signal.signal(sig, handler)
    if count is not None and got[0] < count or got[0] == 0:
        want = f"{count}" if count is not None else "any"
        print(f"echo: {got[0]} message(s) on {topic} within {timeout_s:g} s, {want} wanted", file=sys.stderr)
        return 1
    return 0
