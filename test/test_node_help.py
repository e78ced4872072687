"""``<executable> --help`` prints the node's declared parameters and exits 0 without DDS traffic.

Traffic is watched on the wire: UDP sockets bound on the unicast discovery ports of the first
participants of a domain of this test's own receive every announcement a participant with loopback
discovery sends there (it tries the first 32).  A node built in this process is the control."""
import os
import re
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

rclpy = pytest.importorskip("rclpy")

pytestmark = pytest.mark.timeout(180)

BIN = Path(sys.executable).parent
#: the node executables of setup.py and the node each one runs
EXECUTABLES = {"detector": "transition_detector", "sensor_bridge": "sensor_bridge", "recorder": "recorder",
               "label": "label"}


def _entry_points() -> set[str]:
    text = (Path(__file__).resolve().parents[1] / "setup.py").read_text()
    return set(re.findall(r'"(\w+) = transition_detector\.nodes\.', text))


class _Wire:
    """UDP sockets on the metatraffic unicast ports of participants 0..3 of ``domain``; counts RTPS packets."""

    def __init__(self, domain: int) -> None:
        self.socks = []
        for pid in range(4):
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.bind(("127.0.0.1", 7400 + 250 * domain + 10 + 2 * pid))
            s.setblocking(False)
            self.socks.append(s)

    def packets(self) -> int:
        n = 0
        for s in self.socks:
            while True:
                try:
                    n += s.recv(65536)[:4] == b"RTPS"
                except BlockingIOError:
                    break
        return n

    def close(self) -> None:
        for s in self.socks:
            s.close()


@pytest.fixture
def wire():
    domain = 200 + os.getpid() % 30  # not the 100..199 of rosutil.ros_env, nor a helper's or the demo's
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(domain),
               AMENT_PREFIX_PATH=os.environ.get("AMENT_PREFIX_PATH", sys.prefix))
    w = _Wire(domain)
    try:
        yield w, env
    finally:
        w.close()


def _declared(where: Path) -> dict[str, dict]:
    """The parameters each node really declares, built here (not a copy kept in the test)."""
    from transition_detector.rostools.params_file import declared, nodes

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    cwd = os.getcwd()
    try:
        os.chdir(where)  # the recorder makes its output folder
        return {name: declared(node) for name, node in nodes(ctx)}
    finally:
        os.chdir(cwd)
        rclpy.try_shutdown(context=ctx)


def test_every_node_executable_prints_its_parameters_without_traffic(wire, tmp_path):
    w, env = wire
    assert set(EXECUTABLES) == _entry_points()
    (tmp_path / "built").mkdir()
    declared = _declared(tmp_path / "built")
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    declared["label"] = {}
    w.packets()
    for k, (exe, node) in enumerate(EXECUTABLES.items()):
        r = subprocess.run([str(BIN / exe), ("--help", "-h")[k % 2]], env=env, capture_output=True, text=True,
                           timeout=60, cwd=run_dir)
        assert r.returncode == 0, (exe, r.stdout, r.stderr)
        assert r.stdout.startswith(f"usage: {exe} ") and f"ROS node name: {node} " in r.stdout
        listed = re.findall(r"^  (\w+) +(bool|integer|double|string|\w+\[\]) ", r.stdout, re.M)
        assert [n for n, _ in listed] == list(declared[node]), exe
        if not declared[node]:
            assert "Parameters: none." in r.stdout
    assert not list(run_dir.iterdir()), "--help left files behind"
    time.sleep(0.5)
    assert w.packets() == 0, "a --help run sent DDS traffic"
    # the control: an ordinary participant in the same domain is seen on these sockets
    ctx = rclpy.Context()
    old = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    os.environ.update(ROS_DOMAIN_ID=env["ROS_DOMAIN_ID"], ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    try:
        rclpy.init(context=ctx)
        n = rclpy.create_node("help_control", context=ctx)
        end = time.monotonic() + 10
        got = 0
        while time.monotonic() < end and not got:
            time.sleep(0.05)
            got = w.packets()
        n.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
        for k, v in old.items():
            os.environ.pop(k, None) if v is None else os.environ.__setitem__(k, v)
    assert got > 0, "the control participant was not seen: the test could not see traffic"


def test_help_shows_types_defaults_ranges_and_applies_ros_args(wire):
    _, env = wire
    r = subprocess.run([str(BIN / "detector"), "--help"], env=env, capture_output=True, text=True, timeout=60)
    lines = r.stdout.splitlines()

    def entry(name):
        i = next(k for k, line in enumerate(lines) if line.split()[:1] == [name])
        return lines[i], lines[i + 1].strip()

    assert entry("backend")[0].split()[1:] == ["string", "'threshold'", "[one", "of:", "threshold,", "model]"]
    assert entry("backend")[1] == "classifier back end"
    assert entry("load_wait_s")[0].split()[1:] == ["double", "0.01", "[0..1]"]
    assert entry("autostart")[0].split()[1:] == ["bool", "true"]
    assert "Parameters (defaults):" in r.stdout
    r = subprocess.run([str(BIN / "sensor_bridge"), "--help", "--ros-args", "-p", "driver:=imu", "-p",
                        "rate_hz:=500.0"], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "imu_load_n" in r.stdout and re.search(r"^  rate_hz +double +500\.0 ", r.stdout, re.M)
    r = subprocess.run([str(BIN / "sensor_bridge"), "--help", "--ros-args", "-p", "rate_hz:=1.0"], env=env,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.startswith("sensor_bridge: error: rate_hz: value out of range")
