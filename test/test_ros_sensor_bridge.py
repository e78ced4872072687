"""sensor_bridge as a process: devices retried, malformed driver parameters refused at start-up (exit 2, one
line), and parameters typed the helpful way (an integer where a float is expected)."""
import subprocess
import sys

import pytest

pytest.importorskip("rclpy")

from rosutil import probe, ros_env, start, stop, wait  # noqa: E402
from test_drivers import _fake_iio  # noqa: E402

pytestmark = pytest.mark.timeout(240)


def test_bridge_iio_publishes_newtons_and_reports_a_missing_can_device(tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import WrenchStamped

    from transition_detector.nodes.common import DIAG, SENSOR

    env = ros_env(4)
    dev = _fake_iio(tmp_path, left=2050, right=100)
    bridge = start("sensor_bridge", env, "driver:=can+iio", "can_interface:=socketcan", "can_channel:=nosuchcan0",
                   f"iio_device:={dev}", "rate_hz:=50.0", "retry_period_s:=0.2",
                   "iio_left_counts:=[100.0, 4000.0]", "iio_left_newtons:=[0.0, 1000.0]")
    bridge2 = start("sensor_bridge", env, "driver:=iio", f"iio_device:={dev}", "rate_hz:=50",
                    "iio_left_counts:=[100, 4000]", "iio_left_newtons:=[0, 1000]")  # integers where floats go
    loads, diags = [], []
    try:
        with probe("probe") as (node, ex):
            node.create_subscription(WrenchStamped, "/ewalk/insole/left", lambda m: loads.append(m.wrench.force.z),
                                     SENSOR)
            node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, DIAG)
            assert wait(ex, lambda: len(loads) >= 10, budget=20), "no loads from the iio bridge"
            assert loads[-1] == pytest.approx((2050 - 100) / 3900 * 1000.0)
            errs = lambda: [s for d in diags for s in d.status if s.level == b"\x02"]  # noqa: E731
            assert wait(ex, lambda: errs(), budget=20), "no ERROR diagnostics from the can+iio bridge"
            assert "nosuchcan0" in errs()[0].message
            assert bridge.poll() is None, "the bridge must keep retrying, not exit"
    finally:
        out = stop(bridge)
        stop(bridge2)
    assert "Traceback" not in out, out
    assert out.count("nosuchcan0") >= 1


@pytest.mark.parametrize("params,message", [
    (["driver:=can", "can_ids:=[1, 1]"], "can_ids: [1, 1]; need two different motor ids in 1..32 (left, right)"),
    (["driver:=can+iio", "can_ids:=[0, 40]"], "can_ids: [0, 40]; need two different motor ids in 1..32"),
    (["driver:=can", "can_ids:=[3]"], "can_ids: [3]; need two different motor ids"),
    (["driver:=can", "direction:=[1.0, 0.5]"], "direction: [1.0, 0.5]; need two values (left, right), each 1 or -1"),
    (["driver:=can", "direction:=[1, 0]"], "direction: [1.0, 0.0]; need two values (left, right), each 1 or -1"),
    (["driver:=can", "zero_deg:=[1.0]"], "zero_deg: [1.0]; need two values (left, right)"),
    (["driver:=can", "can_interface:=carrier_pigeon"], "can_interface: 'carrier_pigeon' unknown to python-can"),
    (["driver:=iio", "iio_left_counts:=[4000.0, 100.0]"],
     "iio_left_counts/iio_left_newtons: counts must increase and newtons must not decrease"),
    (["driver:=can+iio", "iio_right_newtons:=[0.0, 10.0, 20.0]"],
     "iio_right_counts/iio_right_newtons: counts and newtons need the same length >= 2 (got 2 and 3)"),
    (["driver:=iio", "iio_channels:=[0]"], "iio_channels: [0]; need two ADC channel numbers >= 0"),
    (["driver:=imu", "imu_thigh_axes:=['+x', 'x']"], "imu: distal_axis '+x' and flexion_axis 'x' must differ"),
    (["driver:=imu", "imu_topics:=['/a', '/b']"], "imu_topics: ['/a', '/b']; need 4 topics"),
    (["course:=fly:3"], "course: course segment 0 'fly:3': unknown kind 'fly'"),
    (["driver:=replay", "replay_file:=/nonexistent/run.csv"],
     "replay_file: /nonexistent/run.csv: no such file or directory"),
    (["driver:=iio", "exit_at_end:=2"], "exit_at_end: wrong type"),
    (["driver:=iio", "rate_hz:=9000"], "rate_hz: value out of range; allowed 20.0..5000.0"),
])
def test_malformed_driver_parameters_exit_2_with_one_line_at_start_up(params, message):
    args = [x for p in params for x in ("-p", p)]
    out = subprocess.run([sys.executable, "-m", "transition_detector.nodes.sensor_bridge", "--ros-args", *args],
                         env=ros_env(5), capture_output=True, text=True, timeout=60)
    text = out.stdout + out.stderr
    assert out.returncode == 2, text
    lines = [ln for ln in text.splitlines() if ln.strip()]
    assert lines == [lines[0]] and lines[0].startswith("sensor_bridge: error: "), text  # one line, nothing else
    assert message in lines[0], text
    assert "retrying" not in text


def test_integers_for_float_parameters_take_effect_in_a_real_node():
    """``rate_hz:=100`` and ``speed:=4`` (integers) on the bridge: stamps 10 ms apart; ``sit_boundary_deg:=40`` on
    the detector reads back 40.0, a double, after configure (the value in use); flags take 1 for true."""
    from rcl_interfaces.msg import ParameterType
    from rcl_interfaces.srv import GetParameters
    from sensor_msgs.msg import JointState

    import msg_bridge as mb
    from transition_detector.nodes.common import SENSOR_IN

    env = ros_env(6)
    det = start("detector_node", env, "sit_boundary_deg:=40", "autostart:=1")
    bridge = None
    stamps = []
    try:
        with probe("typing_probe") as (node, ex):
            node.create_subscription(JointState, "/ewalk/joint_states",
                                     lambda m: stamps.append(mb.time_to_ns(m.header.stamp)), SENSOR_IN)
            # the course lasts about a second at speed 4: start it only once the probe hears it too, and a second
            # later (matching is one-sided: the bridge counted the probe's subscription while the probe had not yet
            # matched the bridge, and heard only the course's last 18 samples in one CI run; the README's margin)
            bridge = start("sensor_bridge", env, "course:='stand:1,walk:3'", "rate_hz:=100", "speed:=4",
                           "start_delay_s:=1", "exit_at_end:=1", "wait_for_subscribers:=2")
            cli = node.create_client(GetParameters, "/transition_detector/get_parameters")
            assert cli.wait_for_service(timeout_sec=20), "no parameter service on the detector"
            assert wait(ex, lambda: bridge.poll() is not None, budget=60), "the bridge did not end with its course"
            fut = cli.call_async(GetParameters.Request(names=["sit_boundary_deg", "autostart"]))
            assert wait(ex, fut.done, budget=10)
            val, flag = fut.result().values
    finally:
        out = stop(bridge) if bridge is not None else ""
        det_out = stop(det)
    assert bridge.returncode == 0, out
    assert (val.type, val.double_value) == (ParameterType.PARAMETER_DOUBLE, 40.0), det_out
    assert (flag.type, flag.bool_value) == (ParameterType.PARAMETER_BOOL, True)
    steps = sorted(b - a for a, b in zip(stamps, stamps[1:]))  # 10 ms at 100 Hz (5 ms at the default 200 Hz)
    # (the course is about 100 samples; a probe that matched the bridge late misses its first few: 90 heard in one
    # full-suite run, 27 in a fresh-clone run on a machine loaded by two other jobs, so the count asks only for
    # enough steps to read the rate from)
    assert len(stamps) > 10 and abs(steps[len(steps) // 2] - 10_000_000) <= 1_000, (len(stamps), steps[:5])
    assert abs(steps[0] - 10_000_000) <= 1_000, steps[:5]  # a sample lost in delivery makes a longer step
