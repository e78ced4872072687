"""``<executable> --help``: a node's parameters from its own declarations, without DDS traffic.

The node is built as it would run (its ``--ros-args`` applied, so ``sensor_bridge --help --ros-args -p
driver:=imu`` lists the IMU parameters too) in a private rclpy context whose middleware has discovery
switched off (``ROS_AUTOMATIC_DISCOVERY_RANGE=OFF``: Fast DDS then has no peer to announce itself to and
accepts none), in a temporary working folder (the recorder makes its output folder when built), with its
logging silenced; then every parameter it declared is printed with its type, value, range or choices and
description, and the process exits 0 without having spun.
"""

from __future__ import annotations

import os
import sys
import tempfile
from typing import Any, Callable

__all__ = ["wants_help", "print_help", "describe"]

#: rclpy's own parameters, not the node's
SKIP = ("use_sim_time", "start_type_description_service")
_TYPES = {1: "bool", 2: "integer", 3: "double", 4: "string", 5: "byte[]", 6: "bool[]", 7: "integer[]",
          8: "double[]", 9: "string[]"}


def _argv(args) -> list[str]:
    return list(sys.argv if args is None else args)


def wants_help(args=None) -> bool:
    """``-h`` or ``--help`` among the arguments before (or without) ``--ros-args``."""
    from rclpy.utilities import remove_ros_args

    return any(a in ("-h", "--help") for a in remove_ros_args(_argv(args))[1:])


def _value(v: Any) -> str:
    if isinstance(v, str):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return str(v).lower() if isinstance(v, bool) else repr(v)


def describe(node) -> list[dict]:
    """Every parameter the node declared (in declaration order): name, type, value, range, description."""
    names = [n for n in node.list_parameters([], 0).names if n not in SKIP]
    out = []
    for p, d in zip(node.get_parameters(names), node.describe_parameters(names)):
        rng = ""
        if d.floating_point_range:
            r = d.floating_point_range[0]
            rng = f"{r.from_value:g}..{r.to_value:g}"
        elif d.integer_range:
            r = d.integer_range[0]
            rng = f"{r.from_value}..{r.to_value}"
        value = list(p.value) if isinstance(p.value, (list, tuple)) else p.value
        out.append({"name": p.name, "type": _TYPES.get(int(p.type_.value), str(p.type_)), "value": value,
                    "range": rng or d.additional_constraints, "description": d.description})
    return out


def _intro(node, whole: bool) -> str:
    """The first paragraph of the node module's docstring (all of it for a node without parameters)."""
    doc = (sys.modules[type(node).__module__].__doc__ or "").strip()
    return (doc if whole else doc.split("\n\n")[0]).replace("``", "`")


def _render(name: str, node, params: list[dict], given: bool) -> str:
    lines = [f"usage: {name} [-h] [--ros-args [-p NAME:=VALUE]... [--params-file FILE] [-r __ns:=/NS]]", "",
             _intro(node, not params), "",
             f"ROS node name: {node.get_name()} (a params file's key: {node.get_name()}, /<namespace>/"
             f"{node.get_name()} or /**, then ros__parameters)", ""]
    if not params:
        lines.append("Parameters: none.")
        return "\n".join(lines)
    lines.append("Parameters (" + ("values with the given --ros-args applied" if given else "defaults") + "):")
    width = max(len(p["name"]) for p in params)
    for p in params:
        extra = f"  [{p['range']}]" if p["range"] else ""
        lines.append(f"  {p['name']:<{width}}  {p['type']:<9} {_value(p['value'])}{extra}")
        lines.append(f"      {p['description']}")
    lines += ["", f"Set them with `{name} --ros-args -p NAME:=VALUE` or `--params-file FILE`; values given "
              f"after --ros-args are applied before listing (e.g. `sensor_bridge --help --ros-args -p driver:=imu` "
              f"lists the IMU parameters)."]
    return "\n".join(lines)


def print_help(name: str, make: Callable[..., Any], args=None, errors: tuple = ()) -> int:
    """Build the node with discovery off, print its parameters, destroy it; 0, or 2 (after
    ``<name>: error: ...``) if building it raises one of ``errors`` (a rejected parameter)."""
    import rclpy

    argv = _argv(args)
    given = "--ros-args" in argv
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "OFF"  # read by rcl at init: no peer, no announcement
    ctx = rclpy.Context()
    rclpy.init(args=argv + ["--ros-args", "--log-level", "fatal", "--disable-rosout-logs"], context=ctx,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    cwd = os.getcwd()
    node = None
    try:
        with tempfile.TemporaryDirectory(prefix=f"{name}-help-") as tmp:
            os.chdir(tmp)
            try:
                node = make(context=ctx)
                text = _render(name, node, describe(node), given)
            except errors as err:
                print(f"{name}: error: {err}", file=sys.stderr, flush=True)
                return 2
            finally:
                if node is not None:
                    if hasattr(node, "close"):
                        node.close()
                    node.destroy_node()
                os.chdir(cwd)
    finally:
        rclpy.try_shutdown(context=ctx)
    print(text, flush=True)
    return 0
