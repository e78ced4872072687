"""Pure conversions between ROS 2 messages and the core's values, both ways.

SI units on every topic (REP 103): joint positions in rad, velocities in
rad/s, forces in N, stamps as ``builtin_interfaces/Time``.  The core works in
degrees and seconds; the conversion happens in ``msg_bridge`` and nowhere else
(reading a received message's fields: :mod:`msg_bridge.decode`, re-exported here).  Functions
raise ``ValueError`` on messages they cannot interpret (unknown mode, missing
joint), never return a guess.
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from lifecycle_msgs.msg import State, TransitionEvent
from sensor_msgs.msg import JointState
from std_msgs.msg import String, UInt8

from transition_detector.modes import Mode, Transition, transition_name

from .contract import JOINT_NAMES, RAD_PER_DEG
from .decode import joint_state_to_thighs, time_to_ns, time_to_s, wrench_to_load

__all__ = [
    "JOINT_NAMES",
    "time_to_ns",
    "ns_to_time",
    "time_to_s",
    "joint_state_to_thighs",
    "thighs_to_joint_state",
    "wrench_to_load",
    "load_to_wrench",
    "mode_to_msg",
    "msg_to_mode",
    "transition_to_msg",
    "msg_to_transition",
    "mode_to_id_msg",
    "message_wire",
    "transition_wire",
    "stamp_wire",
    "icf_event_to_msg",
]


def ns_to_time(ns: int) -> Time:
    if ns < 0:
        raise ValueError(f"stamp {ns} ns is negative")
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def thighs_to_joint_state(
    stamp_ns: int,
    thigh_left_deg: float,
    thigh_right_deg: float,
    vel_left_dps: float = math.nan,
    vel_right_dps: float = math.nan,
    frame_id: str = "",
    msg: JointState | None = None,
) -> JointState:
    """Build (or refill ``msg``) a JointState in rad and rad/s."""
    m = msg if msg is not None else JointState()
    m.header.stamp = ns_to_time(stamp_ns)
    m.header.frame_id = frame_id
    m.name = list(JOINT_NAMES)
    m.position = [thigh_left_deg * RAD_PER_DEG, thigh_right_deg * RAD_PER_DEG]
    if math.isnan(vel_left_dps) and math.isnan(vel_right_dps):
        m.velocity = []
    else:
        m.velocity = [vel_left_dps * RAD_PER_DEG, vel_right_dps * RAD_PER_DEG]
    m.effort = []
    return m


def load_to_wrench(stamp_ns: int, load_n: float, frame_id: str = "", msg: WrenchStamped | None = None) -> WrenchStamped:
    m = msg if msg is not None else WrenchStamped()
    m.header.stamp = ns_to_time(stamp_ns)
    m.header.frame_id = frame_id
    m.wrench.force.z = float(load_n)
    return m


def mode_to_msg(mode: Mode) -> String:
    return String(data=Mode(mode).label)


def msg_to_mode(msg: String) -> Mode:
    """Raises ``ValueError`` naming the allowed labels on anything else."""
    return Mode.from_label(msg.data)


def transition_to_msg(tr: Transition, stamp_ns: int) -> TransitionEvent:
    """``lifecycle_msgs/TransitionEvent`` used as a plain state-machine event
    (not a lifecycle node's own): ``timestamp`` = stamp (ns) of the sensor
    sample that caused it, states labelled with the mode names, ids = ``Mode``
    values, ``transition.label`` like ``walk_to_stair_ascent``."""
    m = TransitionEvent()
    m.timestamp = int(stamp_ns)
    m.transition.id = 0
    m.transition.label = tr.name
    m.start_state = State(id=int(tr.source), label=tr.source.label)
    m.goal_state = State(id=int(tr.target), label=tr.target.label)
    return m


def msg_to_transition(msg: TransitionEvent) -> tuple[int, Mode, Mode]:
    """``(stamp_ns, source, target)``; checks ids, labels and name agree."""
    src = Mode.from_label(msg.start_state.label)
    dst = Mode.from_label(msg.goal_state.label)
    if msg.start_state.id != int(src) or msg.goal_state.id != int(dst):
        raise ValueError(f"TransitionEvent ids {msg.start_state.id}->{msg.goal_state.id} do not match labels "
                         f"{src.label}->{dst.label}")
    if msg.transition.label and msg.transition.label != transition_name(src, dst):
        raise ValueError(f"TransitionEvent label {msg.transition.label!r} does not match {src.label}->{dst.label}")
    return int(msg.timestamp), src, dst


def mode_to_id_msg(mode: Mode) -> UInt8:
    """``std_msgs/UInt8`` with the mode's integer (sit 0, walk 1, stair_ascent 2, stair_descent 3)."""
    return UInt8(data=int(Mode(mode)))


def message_wire(msg) -> bytes:
    """The CDR bytes of ``msg`` as rclpy serialises it, for ``publisher.publish(bytes)`` of a message that
    never changes (built once, published many times)."""
    from rclpy.serialization import serialize_message

    return serialize_message(msg)


#: where ``TransitionEvent.timestamp`` (uint64, the first field) sits in its little-endian CDR bytes
_STAMP = slice(4, 12)


def transition_wire(source: Mode, target: Mode, label: str | None = None) -> bytearray:
    """A reusable wire template of the :func:`transition_to_msg` message ``source -> target`` (``label``
    defaults to ``transition_name(source, target)``; ``""`` for a debug sample, ``source == target``).
    Fill its stamp with :func:`stamp_wire`.  Raises ``ValueError`` if rclpy's CDR does not start with the
    little-endian header and the stamp (a big-endian host)."""
    src, dst = Mode(source), Mode(target)
    m = TransitionEvent()
    m.timestamp = 0x0102030405060708
    m.transition.id = 0
    m.transition.label = transition_name(src, dst) if label is None else label
    m.start_state = State(id=int(src), label=src.label)
    m.goal_state = State(id=int(dst), label=dst.label)
    buf = bytearray(message_wire(m))
    if bytes(buf[:4]) != b"\x00\x01\x00\x00" or bytes(buf[_STAMP]) != (0x0102030405060708).to_bytes(8, "little"):
        raise ValueError("TransitionEvent CDR is not little-endian with the stamp first")
    buf[_STAMP] = bytes(8)
    return buf


def stamp_wire(template: bytearray, stamp_ns: int) -> bytes:
    """``template`` (from :func:`transition_wire`) with ``timestamp`` = ``stamp_ns``, as bytes to publish."""
    template[_STAMP] = stamp_ns.to_bytes(8, "little")
    return bytes(template)


def icf_event_to_msg(stamp_ns: int, label: str, value: float, cut: float, index: int,
                     msg: Vector3Stamped | None = None) -> Vector3Stamped:
    """A classifier event as ``geometry_msgs/Vector3Stamped`` (built, or ``msg`` refilled): stamp = the
    sample's, ``frame_id`` = ``label`` (``walk_to_stair_ascent/icf1/left``), ``vector`` = (ICF value, its
    cut, index of the transition in ``transition_detector.modes.TRANSITIONS``)."""
    m = msg if msg is not None else Vector3Stamped()
    m.header.stamp = ns_to_time(stamp_ns)
    m.header.frame_id = label
    m.vector.x = float(value)
    m.vector.y = float(cut)
    m.vector.z = float(index)
    return m
