"""The ROS contract and the conversions between ROS 2 messages and the core types.

The only package that knows ROS message types:

* :mod:`msg_bridge.contract` - topic names, joint names, units (no ROS import);
* :mod:`msg_bridge.decode` - fields of received messages to core values (no ROS import; the bag reader uses it);
* :mod:`msg_bridge.cdr` - the sensor messages read straight from their wire bytes (no ROS import);
* :mod:`msg_bridge.qos` - the QoS profiles (rclpy);
* :mod:`msg_bridge.conversions` - message objects built from core values and read back (message packages).

``msg_bridge.<name>`` of any name in ``__all__`` works as before; the ROS-importing submodules load only when
one of their names is asked for, so ``import msg_bridge.contract`` needs no ROS.
"""

from __future__ import annotations

import importlib

_HOME = {
    "joint_state_cdr_to_thighs": "cdr", "wrench_cdr_to_load": "cdr", "header_stamp_ns": "cdr",
    "JOINT_NAMES": "contract",
    "time_to_ns": "decode", "time_to_s": "decode", "joint_state_to_thighs": "decode", "wrench_to_load": "decode",
    "ns_to_time": "conversions", "thighs_to_joint_state": "conversions", "load_to_wrench": "conversions",
    "mode_to_msg": "conversions", "msg_to_mode": "conversions", "transition_to_msg": "conversions",
    "msg_to_transition": "conversions", "mode_to_id_msg": "conversions", "message_wire": "conversions",
    "transition_wire": "conversions", "stamp_wire": "conversions", "icf_event_to_msg": "conversions",
}

__all__ = sorted(_HOME)


_SUBMODULES = ("cdr", "contract", "conversions", "decode", "qos")


def __getattr__(name: str):
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    try:
        module = _HOME[name]
    except KeyError:
        raise AttributeError(f"module 'msg_bridge' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
