"""What the package's nodes share: parameter declaration with clean rejection,
/diagnostics, and a main loop that stops cleanly.  Topic names and QoS profiles
are re-exported from their home, :mod:`msg_bridge.contract` and :mod:`msg_bridge.qos`."""

from __future__ import annotations

import array
import enum
import os
import signal
import sys
import threading
import time
from typing import Any, Callable

import numpy as np

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter

import msg_bridge.conversions  # noqa: F401 - the nodes' message conversions loaded now, not at the first sample
from msg_bridge.contract import (DIAGNOSTICS_TOPIC, JOINT_TOPIC, LOAD_TOPICS, MODE_TOPIC, TRANSITION_TOPIC,
                                 TRUTH_TOPIC)
from msg_bridge.qos import DIAG, EVENTS, LATCHED, SENSOR, SENSOR_IN
from transition_detector.errors import TransitionDetectorError

__all__ = [
    "SENSOR", "SENSOR_IN", "LATCHED", "EVENTS", "DIAG", "JOINT_TOPIC", "LOAD_TOPICS", "MODE_TOPIC", "TRANSITION_TOPIC",
    "TRUTH_TOPIC", "DIAGNOSTICS_TOPIC", "ParamError", "Params", "Stats", "StampGaps", "diagnostic_array", "run_node",
    "fail", "loopback_env", "topic_key", "spin_until_shutdown",
]


class ParamError(Exception):
    """A parameter was given a value outside its type or range (the message says which)."""


class _WrongType(Exception):
    """A parameter's value has a type the declaration does not take, even converted."""


class Params:
    """Declare parameters with descriptions and ranges; collect every rejection
    instead of letting rclpy raise from the first one.

    Typing, beyond rclpy's static types: an integer is taken where a float is
    expected, and integers where a list of floats is (``-p sit_boundary_deg:=40``,
    ``-p direction:=[1, -1]``), stored as floats and range-checked as such; a flag
    (a ``bool`` default) is a bool, and also takes 0 or 1.  Other mismatches are
    rejected, a bool for a number too.  ``choices`` is a tuple of strings or an
    ``Enum`` class of them (:meth:`declare` then returns the member).  The same
    conversions apply to later ``set_parameters`` calls (a pre-set callback).
    """

    def __init__(self, node) -> None:
        self.node = node
        self.errors: list[str] = []
        node.add_pre_set_parameters_callback(self._convert_set)

    def declare(self, name: str, default: Any, description: str, lo: float | None = None,
                hi: float | None = None, choices: tuple[str, ...] | type[enum.Enum] | None = None) -> Any:
        allowed = tuple(m.value for m in choices) if _is_enum(choices) else choices
        desc = ParameterDescriptor(description=description)
        if lo is not None and isinstance(default, float):
            desc.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi))]
        elif lo is not None and isinstance(default, int) and not isinstance(default, bool):
            desc.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        if allowed:
            desc.additional_constraints = "one of: " + ", ".join(allowed)
        try:
            value = self._declare(name, default, desc)
        except InvalidParameterValueException:
            rng = f"{lo}..{hi}" if lo is not None else "its type"
            self.errors.append(f"{name}: value out of range; allowed {rng}")
            return default
        except _WrongType as err:
            self.errors.append(f"{name}: wrong type ({err}); expected {_expected(default)}")
            return default
        if allowed and value not in allowed:
            self.errors.append(f"{name}: {value!r} unknown; allowed: {', '.join(allowed)}")
            return value
        return choices(value) if _is_enum(choices) else value

    def _declare(self, name: str, default: Any, desc: ParameterDescriptor) -> Any:
        """Declare statically typed; a value of another type is read with a dynamically typed
        declaration, converted if the type allows it, and declared again statically."""
        node = self.node
        try:
            return node.declare_parameter(name, default, desc).value
        except InvalidParameterTypeException as err:
            reason = str(err)
        given = node.declare_parameter(name, default, ParameterDescriptor(dynamic_typing=True)).value
        node.undeclare_parameter(name)
        value = _converted(given, default)
        if value is None:
            raise _WrongType(reason)
        return node.declare_parameter(name, value, desc, ignore_override=True).value

    def _convert_set(self, parameters: list) -> list:
        """Pre-set callback: the conversions of :meth:`declare` for ``set_parameters``."""
        out = []
        for p in parameters:
            if self.node.has_parameter(p.name) and p.type_ != Parameter.Type.NOT_SET:
                current = self.node.get_parameter(p.name)
                if p.type_ != current.type_ and current.type_ != Parameter.Type.NOT_SET:
                    value = _converted(p.value, current.value)
                    if value is not None:
                        p = Parameter(p.name, current.type_, value)
            out.append(p)
        return out

    def check(self) -> None:
        if self.errors:
            raise ParamError("; ".join(self.errors))


def _is_enum(choices) -> bool:
    return isinstance(choices, type) and issubclass(choices, enum.Enum)


def _converted(value: Any, like: Any) -> Any:
    """``value`` converted to the type of ``like`` where that loses nothing, else ``None``:
    int -> float, a list of ints -> a list of floats, 0/1 (or 0.0/1.0) -> a flag."""
    if isinstance(like, bool):
        return bool(value) if type(value) in (int, float) and value in (0, 1) else None
    if isinstance(like, float):
        return float(value) if type(value) is int else None
    if isinstance(like, (list, tuple, array.array)) and len(like) and all(type(x) is float for x in like):
        items = list(value) if isinstance(value, (list, tuple, array.array)) else None
        if items and all(type(x) is int for x in items):
            return [float(x) for x in items]
    return None


def _expected(default: Any) -> str:
    if isinstance(default, bool):
        return "bool (true/false, or 1/0)"
    if isinstance(default, float):
        return "float (an integer is taken)"
    if isinstance(default, (list, tuple)) and default and all(type(x) is float for x in default):
        return "list of floats (integers are taken)"
    return type(default).__name__


class Stats:
    """Per-window figures for /diagnostics: input rate, processing time per sample."""

    def __init__(self) -> None:
        self.window_start = time.monotonic()
        self.count = 0
        self.proc_us: list[float] = []
        self.total = 0

    def add(self, proc_s: float | None = None) -> None:
        self.count += 1
        self.total += 1
        if proc_s is not None:
            self.proc_us.append(proc_s * 1e6)

    def roll(self) -> dict[str, str]:
        now = time.monotonic()
        dt = max(now - self.window_start, 1e-9)
        out = {"input_rate_hz": f"{self.count / dt:.1f}", "samples_total": str(self.total)}
        if self.proc_us:
            out["processing_median_us"] = f"{float(np.median(self.proc_us)):.1f}"
            out["processing_p99_us"] = f"{float(np.percentile(self.proc_us, 99)):.1f}"
            out["processing_max_us"] = f"{max(self.proc_us):.1f}"
        self.window_start, self.count, self.proc_us = now, 0, []
        return out


def topic_key(topic: str) -> str:
    """``/ewalk/joint_states`` -> ``_ewalk_joint_states``, for /diagnostics keys."""
    return topic.replace("/", "_")


class StampGaps:
    """Lost samples of one sensor topic, counted from its stamps (JointState and
    WrenchStamped carry no sequence number): the nominal period is the median
    stamp step of the first 32 steps, re-estimated from the last 32-64 steps at
    each :meth:`values` (a median: robust while fewer than half the steps are
    gaps); a step longer than 1.5 periods is a gap of ``round(step / period) - 1``
    missing samples.  A step longer than ``outage_s`` (the sensor stopped, a
    clock jump) counts as a gap but adds no missing samples; a step back in time
    resynchronises on the new stamp."""

    __slots__ = ("received", "gaps", "missing", "last_ns", "period_ns", "steps", "outage_ns")

    def __init__(self, outage_s: float = 1.0) -> None:
        self.received = self.gaps = self.missing = 0
        self.last_ns = None
        self.period_ns = 0
        self.steps: list[int] = []
        self.outage_ns = int(outage_s * 1e9)

    def add(self, ns: int) -> None:
        self.received += 1
        last, self.last_ns = self.last_ns, ns
        if last is None:
            return
        dt = ns - last
        if dt <= 0:
            return
        if dt > self.outage_ns:
            self.gaps += 1
            return
        steps = self.steps
        steps.append(dt)
        if len(steps) > 64:
            del steps[:32]
        p = self.period_ns
        if not p:
            if len(steps) >= 32:
                self.period_ns = sorted(steps)[16]
            return
        if 2 * dt > 3 * p:
            self.gaps += 1
            self.missing += (dt + p // 2) // p - 1

    def values(self, topic: str) -> dict[str, Any]:
        if len(self.steps) >= 16:
            self.period_ns = sorted(self.steps)[len(self.steps) // 2]
        k = topic_key(topic)
        return {f"received{k}": self.received, f"expected{k}": self.received + self.missing,
                f"missing{k}": self.missing, f"gaps{k}": self.gaps,
                f"nominal_rate_hz{k}": f"{1e9 / self.period_ns:.1f}" if self.period_ns else "unknown"}


def diagnostic_array(stamp, name: str, level, message: str, values: dict[str, Any],
                     hardware_id: str = "ewalk") -> DiagnosticArray:
    lvl = level if isinstance(level, (bytes, bytearray)) else bytes([int(level)])
    st = DiagnosticStatus(level=lvl, name=name, message=message, hardware_id=hardware_id,
                          values=[KeyValue(key=str(k), value=str(v)) for k, v in values.items()])
    return DiagnosticArray(header=_header(stamp), status=[st])


def _header(stamp):
    from std_msgs.msg import Header

    return Header(stamp=stamp)


OK, WARN, ERROR, STALE = (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR, DiagnosticStatus.STALE)


def loopback_env(default_domain: str = "57") -> dict:
    """The environment for child node processes, with every ROS packet kept on
    this machine: ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` (another value set
    by the caller is refused), ``ROS_DOMAIN_ID`` as set or ``default_domain``,
    ``AMENT_PREFIX_PATH`` as set or this interpreter's prefix.  Also applied to
    this process, before its first node starts."""
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if env["ROS_AUTOMATIC_DISCOVERY_RANGE"] != "LOCALHOST":
        raise TransitionDetectorError("ROS_AUTOMATIC_DISCOVERY_RANGE must be LOCALHOST: traffic stays on this machine")
    env.setdefault("ROS_DOMAIN_ID", default_domain)
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["PYTHONUNBUFFERED"] = "1"
    os.environ.update({k: env[k] for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID", "AMENT_PREFIX_PATH")})
    return env


def fail(node_name: str, message: str) -> int:
    print(f"{node_name}: error: {message}", file=sys.stderr, flush=True)
    return 2


def spin_until_shutdown(executor) -> int:
    """Spin ``executor`` (with a timeout, so signals get through) until rclpy shuts down; returns 0."""
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    rclpy.try_shutdown()
    return 0


_STOP_SIGNALLED = threading.Event()


_RCLPY_DIR = os.path.dirname(rclpy.__file__) + os.sep
_STDLIB_DIR = os.path.dirname(threading.__file__) + os.sep


def _inside_rclpy(frame) -> bool:
    """True if the innermost frame that is not the standard library's is rclpy's own Python code."""
    while frame is not None and frame.f_code.co_filename.startswith(_STDLIB_DIR):
        frame = frame.f_back
    return frame is not None and frame.f_code.co_filename.startswith(_RCLPY_DIR)


def _stop_once(signum, frame) -> None:
    """The nodes' SIGINT/SIGTERM handler: ignore any later signal, and stop the node.

    The stop is a ``KeyboardInterrupt`` raised where the node's own code runs.  Landing inside rclpy's
    Python code it could leave an object half built (CI saw a ``Task`` interrupted inside
    ``Future.__init__`` print "Exception ignored in Future.__del__ ... no attribute '_exception'") or an
    executor's state half changed, so there it raises nothing: rclpy's own signal handler has woken the
    executors and shuts the context down, which ends every loop of the nodes (they check ``rclpy.ok()``,
    or ``spin_once`` raises ``ExternalShutdownException``) within one of their waits."""
    _STOP_SIGNALLED.set()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    if not _inside_rclpy(frame):
        raise KeyboardInterrupt


def run_node(name: str, make: Callable[[], Any], body: Callable[[Any], int | None], args=None,
             errors: tuple = ()) -> int:
    """The nodes' ``main``: init, build the node, run ``body(node)``, stop cleanly on
    SIGINT/SIGTERM (a publish racing the shutdown is no error; further signals
    are ignored while the node cleans up); a :class:`ParamError` (or one of ``errors``) prints
    ``<name>: error: ...`` and returns 2; the node's ``close()`` runs if it has one,
    and a non-zero number it returns is the exit code.  ``-h``/``--help`` prints the node's parameters
    instead (:mod:`transition_detector.nodes.node_help`: built with discovery off, never spun) and returns 0."""
    from transition_detector.nodes.node_help import print_help, wants_help

    if wants_help(args):
        return print_help(name, make, args, (ParamError, *errors))
    # the first SIGINT/SIGTERM stops the node; any later one (the terminal's Ctrl-C and a supervisor's signal
    # arrive together) is ignored at once, so it cannot land in an object's __del__ while the stack unwinds
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _stop_once)
    rclpy.init(args=args)
    rc = 0
    node = None
    try:
        node = make()
        rc = body(node) or 0
    except (ParamError, *errors) as err:
        rc = fail(name, str(err))
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        if rclpy.ok() and not _STOP_SIGNALLED.is_set():
            raise
        # a publish that raced the shutdown (RCLError: publisher's context is invalid), or the stop signal's
        # KeyboardInterrupt raised inside rclpy's C++ (pybind11 turns it into "RuntimeError: Unable to convert
        # call argument"): a clean stop
    finally:
        # a second Ctrl-C or SIGTERM (the terminal's and a supervisor's) must not cut the cleanup short
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
        if node is not None:
            if hasattr(node, "close"):
                closed_rc = node.close()  # a node may fail at the end (the recorder's full disk)
                if closed_rc and not rc:
                    rc = closed_rc
            node.destroy_node()
        rclpy.try_shutdown()
    return rc
