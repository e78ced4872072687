"""config/nodes.yaml holds every node parameter with the default the node declares."""
from pathlib import Path

import pytest
import yaml

rclpy = pytest.importorskip("rclpy")

NODES = Path(__file__).resolve().parents[1] / "config" / "nodes.yaml"


def test_params_file_matches_the_declared_defaults(tmp_path, monkeypatch):
    from transition_detector.rostools.params_file import declared, nodes

    monkeypatch.chdir(tmp_path)
    doc = yaml.safe_load(NODES.read_text())
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        for name, node in nodes(ctx):
            d = declared(node)
            for p in d:
                assert node.describe_parameter(p).description, f"{name}.{p} has no description"
            assert doc[name]["ros__parameters"] == d, \
                f"{name}: run python -m transition_detector.rostools.params_file config/nodes.yaml"
    finally:
        rclpy.try_shutdown(context=ctx)


def test_config_nodes_yaml_loads_as_a_params_file(tmp_path, monkeypatch):
    """Each node built with ``--ros-args --params-file config/nodes.yaml`` starts and takes the file's values."""
    from transition_detector.rostools.params_file import declared, nodes

    monkeypatch.chdir(tmp_path)
    doc = yaml.safe_load(NODES.read_text())
    doc["recorder"]["ros__parameters"]["flush_interval_s"] = 0.75  # a value that is not the default
    doc["sensor_bridge"]["ros__parameters"]["rate_hz"] = 150.0
    f = tmp_path / "nodes.yaml"
    f.write_text(yaml.safe_dump(doc))
    ctx = rclpy.Context()
    rclpy.init(args=["x", "--ros-args", "--params-file", str(NODES), "--params-file", str(f)], context=ctx)
    try:
        got = {name: declared(node) for name, node in nodes(ctx)}
    finally:
        rclpy.try_shutdown(context=ctx)
    assert got["recorder"]["flush_interval_s"] == 0.75 and got["sensor_bridge"]["rate_hz"] == 150.0
    for name, section in doc.items():
        assert {k: got[name][k] for k in section["ros__parameters"]} == section["ros__parameters"], name


#: the three ways a ROS install passes a node's parameters, each with the namespace the node runs in and the
#: value of sit_boundary_deg it gives; the last one names another namespace: the node keeps its default (35)
PARAMS_FILES = [
    ("transition_detector", "", 40.0, 40.0),
    ("/**", "/w", 41.0, 41.0),
    ("/exo/transition_detector", "/exo", 42.0, 42.0),
    ("/exo/transition_detector", "/other", 43.0, 35.0),
]


def _get(node, ex, service: str, name: str):
    from rcl_interfaces.srv import GetParameters

    from rosutil import wait

    cli = node.create_client(GetParameters, service)
    assert wait(ex, cli.service_is_ready, 30.0), f"{service} never appeared"
    fut = cli.call_async(GetParameters.Request(names=[name]))
    assert wait(ex, fut.done, 15.0), f"{service} did not answer"
    return fut.result().values[0].double_value


def test_params_files_as_ros_passes_them(tmp_path):
    """``--ros-args --params-file f.yaml`` with ``ros__parameters`` under the node name, under ``/**`` and under
    a namespaced name: the detector (a process each) reads the value back through its parameter service."""
    import subprocess
    import sys

    from rosutil import probe, ros_env, stop

    env = ros_env(11)
    procs = []
    try:
        for k, (key, ns, value, _) in enumerate(PARAMS_FILES):
            f = tmp_path / f"p{k}.yaml"
            f.write_text(f"{key}:\n  ros__parameters:\n    sit_boundary_deg: {value}\n    backend: model\n")
            args = [sys.executable, "-m", "transition_detector.nodes.detector_node", "--ros-args", "--params-file",
                    str(f)] + (["-r", f"__ns:={ns}"] if ns else [])
            procs.append(subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
        with probe("params_probe") as (node, ex):
            got = [_get(node, ex, f"{ns}/transition_detector/get_parameters", "sit_boundary_deg")
                   for _, ns, _, _ in PARAMS_FILES]
    finally:
        outs = [stop(p) for p in procs]
    assert got == [want for *_, want in PARAMS_FILES], outs
    for (_, _, _, want), out in zip(PARAMS_FILES, outs):
        # the log line of configure names what came from ROS (and the back end the file chose)
        line = next(x for x in out.splitlines() if "configured:" in x)
        assert ("back end model" in line and "sit_boundary_deg" in line) == (want != 35.0), line


@pytest.mark.parametrize("given", [False, 0, 0.0])
def test_a_detector_flag_is_a_bool_and_takes_0_or_1(given):
    """Core flags are declared bool: false, 0 and 0.0 (an older params file) all switch one_step_rule off."""
    from rclpy.parameter import Parameter

    from transition_detector.nodes.detector_node import DetectorNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = None
    try:
        node = DetectorNode(context=ctx, parameter_overrides=[Parameter("autostart", value=False),
                                                              Parameter("one_step_rule", value=given)])
        assert node.trigger_configure().name == "SUCCESS", node.config_error
        assert node.get_parameter("one_step_rule").value is False
        assert node.det.config.events.one_step_rule == 0.0
        assert node.get_parameter("posture_mode").value is True  # the file's value, read back as bool
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)
