"""Write config/nodes.yaml from the nodes' own parameter declarations.

``python -m transition_detector.rostools.params_file config/nodes.yaml``; the test
``test_node_params.py`` fails when the file and the declarations disagree.
"""

from __future__ import annotations

import os
import sys
import tempfile

import rclpy
import yaml

SKIP = ("use_sim_time", "start_type_description_service")


def declared(node) -> dict:
    """Every parameter the node declared (but rclpy's own), in declaration order, with its current value."""
    names = [n for n in node.list_parameters([], 0).names if n not in SKIP]  # depth 0: every level
    return {p.name: (list(p.value) if isinstance(p.value, (list, tuple)) else p.value)
            for p in node.get_parameters(names)}


def nodes(context):
    from transition_detector.nodes.detector_node import DetectorNode
    from transition_detector.nodes.recorder import Recorder
    from transition_detector.nodes.sensor_bridge import SensorBridge

    for cls, name in ((SensorBridge, "sensor_bridge"), (DetectorNode, "transition_detector"), (Recorder, "recorder")):
        node = cls(context=context)
        try:
            yield name, node
        finally:
            if hasattr(node, "close"):
                node.close()
            node.destroy_node()


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = os.path.abspath(argv[0] if argv else "config/nodes.yaml")
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    lines = ["# Defaults of every node parameter (a ROS 2 params file: `--ros-args --params-file config/nodes.yaml`).",
             "# Written by `python -m transition_detector.rostools.params_file config/nodes.yaml` from the nodes'",
             "# declarations; test_node_params.py checks that they agree.",
             "# Keys are node names (a node in a namespace: /<namespace>/<name>, or /** for every node), each",
             "# with ros__parameters under it, as `ros2 launch` and `--params-file` read them.", ""]
    cwd = os.getcwd()
    os.chdir(tempfile.mkdtemp())  # the recorder makes its output folder
    try:
        for name, node in nodes(ctx):
            lines += [f"{name}:", "  ros__parameters:"]
            for k, v in declared(node).items():
                lines.append(f"    # {node.describe_parameters([k])[0].description}")
                val = yaml.safe_dump(v, default_flow_style=True).strip().removesuffix("...").strip()
                lines.append(f"    {k}: {val}")
            lines.append("")
    finally:
        os.chdir(cwd)
        rclpy.try_shutdown(context=ctx)
    with open(out, "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
