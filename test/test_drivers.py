"""Device drivers against simulated devices, with no ROS: RMD motors on python-can's virtual bus, IIO as a fake
sysfs tree, the sim and replay sources, and every driver configuration's rejections.  The bridge itself (which
needs rclpy) is tested in test_ros_sensor_bridge.py."""
import math
import time

import numpy as np
import pytest

from transition_detector.drivers import (Combined, Driver, DriverConfigError, DriverError, Sample, Source,
                                         make_source)
from transition_detector.drivers.iio import Calibration, IioConfig, IioInsoles, IioSource
from transition_detector.drivers.imu import ImuConfig
from transition_detector.drivers.recorded import ReplayConfig, ReplaySource, SimConfig, SimSource
from transition_detector.errors import ConfigError


@pytest.fixture
def can():
    return pytest.importorskip("can")


class Clock:
    """A clock the test sets: drivers stamp with what they are given."""

    def __init__(self, ns: int = 1_000) -> None:
        self.ns = ns

    def __call__(self) -> int:
        self.ns += 1_000_000
        return self.ns


def test_rmd_frames_follow_the_vendor_examples(can):
    from transition_detector.drivers.rmd import angle_reply, parse_angle, parse_status2, status2_reply

    # protocol example: 0x92 reply 0xA0 0x8C 0x00 0x00 in DATA[4:8] = 36000 -> 360.00 deg
    assert parse_angle(bytes([0x92, 0, 0, 0, 0xA0, 0x8C, 0, 0])) == pytest.approx(360.0)
    assert parse_angle(angle_reply(-12.34)) == pytest.approx(-12.34)
    temp, iq, speed = parse_status2(status2_reply(-250.0, 10.0, temp_c=50, iq_a=1.5))
    assert (temp, iq, speed) == (50, pytest.approx(1.5), -250.0)
    with pytest.raises(ValueError, match="not a 0x92 reply"):
        parse_angle(bytes(8))


def test_rmd_hips_read_angles_with_gear_direction_and_zero_over_a_virtual_bus(can):
    from transition_detector.drivers.rmd import RmdHips, SimulatedRmd

    angles = [20.0, -10.0]
    motors = SimulatedRmd("rmd-test", lambda: tuple(angles), ids=(1, 2))
    bus = can.Bus(interface="virtual", channel="rmd-test")
    try:
        hips = RmdHips(bus, ids=(1, 2), gear_ratio=2.0, direction=(1.0, -1.0), zero_deg=(1.0, -2.0), timeout_s=0.2)
        r = hips.read()
        assert r.left_deg == pytest.approx(20.0 / 2 - 1.0)
        assert r.right_deg == pytest.approx(10.0 / 2 + 2.0)
        angles[0] = 30.0
        time.sleep(0.05)
        r2 = hips.read()
        assert r2.left_deg == pytest.approx(14.0) and r2.left_dps > 0
        motors.silent.add(2)
        with pytest.raises(DriverError, match=r"motor 2 \(reply id 0x242\) did not answer 0x92"):
            hips.read()
        assert hips.errors == 1
    finally:
        bus.shutdown()
        motors.close()


def test_rmd_hips_reject_bad_configuration(can):
    from transition_detector.drivers.rmd import RmdHips

    with pytest.raises(DriverConfigError, match="two different motor ids"):
        RmdHips(None, ids=(1, 1))
    with pytest.raises(DriverConfigError, match="direction"):
        RmdHips(None, ids=(1, 2), direction=(1.0, 0.5))


@pytest.mark.parametrize("kwargs,message", [
    ({"ids": (1, 1)}, r"can_ids: \[1, 1\]; need two different motor ids in 1..32"),
    ({"ids": (0, 2)}, r"can_ids: \[0, 2\]; need two different motor ids in 1..32"),
    ({"ids": (1, 33)}, r"can_ids: \[1, 33\]"),
    ({"ids": (1,)}, r"can_ids: \[1\]; need two"),
    ({"ids": (1.5, 2)}, r"can_ids: \[1.5, 2\]"),
    ({"ids": (True, 2)}, r"can_ids: \[True, 2\]"),
    ({"direction": (1.0, 0.5)}, r"direction: \[1.0, 0.5\]; need two values \(left, right\), each 1 or -1"),
    ({"direction": (1.0,)}, r"direction: \[1.0\]"),
    ({"direction": (1.0, -1.0, 1.0)}, r"direction: \[1.0, -1.0, 1.0\]"),
    ({"zero_deg": (0.0,)}, r"zero_deg: \[0.0\]; need two values"),
    ({"zero_deg": (0.0, math.nan)}, r"zero_deg: .*need two numbers"),
    ({"gear_ratio": 0.0}, r"gear_ratio: 0.0; must be a number > 0"),
    ({"timeout_s": -1.0}, r"can_timeout_s: -1.0; must be a number > 0"),
    ({"interface": "carrier_pigeon"}, r"can_interface: 'carrier_pigeon' unknown to python-can; allowed: .*socketcan"),
    ({"channel": ""}, r"can_channel: ''"),
])
def test_rmd_config_rejects_each_malformed_parameter_by_name(can, kwargs, message):
    from transition_detector.drivers.rmd import RmdConfig

    with pytest.raises(DriverConfigError, match=message):
        RmdConfig(**kwargs)


def test_rmd_config_is_frozen_and_normalised(can):
    import dataclasses

    from transition_detector.drivers.rmd import RmdConfig

    c = RmdConfig(ids=[3, 4], direction=[1, -1], zero_deg=[2, -3], gear_ratio=6)
    assert (c.ids, c.direction, c.zero_deg, c.gear_ratio) == ((3, 4), (1.0, -1.0), (2.0, -3.0), 6.0)
    assert type(c.direction[0]) is float and type(c.ids[0]) is int
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.ids = (5, 6)


def test_rmd_source_opens_the_bus_polls_both_motors_and_fails_as_a_device(can):
    from transition_detector.drivers.rmd import RmdConfig, RmdSource, SimulatedRmd

    angles = [12.0, -4.0]
    clock = Clock()
    src = make_source(Driver.CAN, RmdConfig("virtual", "rmd-source", (3, 4), direction=(1.0, -1.0),
                                            timeout_s=0.2), clock)
    assert isinstance(src, RmdSource) and not src.recorded
    with pytest.raises(DriverError, match="motor 3 .* did not answer"):  # nobody on the bus yet: retry later
        src.open()
    assert not src.is_open
    motors = SimulatedRmd("rmd-source", lambda: tuple(angles), ids=(3, 4))
    try:
        with src:
            assert src.is_open
            s = src.read()
            assert s.stamp_ns == clock.ns  # the stamp is the clock's, read just before polling
            assert (s.left_deg, s.right_deg) == (pytest.approx(12.0), pytest.approx(4.0))
            assert s.left_n is None and s.right_n is None and s.mode is None
            motors.silent.add(4)
            with pytest.raises(DriverError, match="motor 4"):
                src.read()
        assert not src.is_open
    finally:
        motors.close()


def _fake_iio(root, left=2000, right="100"):
    dev = root / "iio:device0"
    dev.mkdir()
    (dev / "in_voltage0_raw").write_text(f"{left}\n")
    (dev / "in_voltage1_raw").write_text(f"{right}\n")
    return dev


def test_iio_insoles_convert_counts_with_the_per_cell_calibration(tmp_path):
    dev = _fake_iio(tmp_path)
    cal = Calibration([100, 1000, 4000], [0, 300, 900])
    ins = IioInsoles(dev, [0, 1], [cal, cal])
    r = ins.read()
    assert r.left_n == pytest.approx(300 + (2000 - 1000) * 600 / 3000)
    assert r.right_n == 0.0
    (dev / "in_voltage1_raw").write_text("9999\n")
    with pytest.raises(DriverError, match="count 9999 outside 0..4095"):
        ins.read()
    (dev / "in_voltage1_raw").write_text("garbage\n")
    with pytest.raises(DriverError, match="not an integer count"):
        ins.read()
    with pytest.raises(DriverError, match="IIO device .* not found"):
        IioInsoles(tmp_path / "nope", [0, 1], [cal, cal])
    with pytest.raises(DriverConfigError, match="counts must increase"):
        Calibration([5, 5], [0, 1])


@pytest.mark.parametrize("kwargs,message", [
    ({"left_counts": (5.0, 5.0)}, r"iio_left_counts/iio_left_newtons: counts must increase"),
    ({"right_counts": (400.0, 100.0)}, r"iio_right_counts/iio_right_newtons: counts must increase"),
    ({"left_newtons": (500.0, 100.0)}, r"newtons must not decrease"),
    ({"left_counts": (1.0, 2.0, 3.0)}, r"need the same length >= 2 \(got 3 and 2\)"),
    ({"right_counts": (1.0,), "right_newtons": (1.0,)}, r"need the same length >= 2 \(got 1 and 1\)"),
    ({"right_newtons": (0.0, math.inf)}, r"iio_right_newtons: \[0.0, inf\]; need finite numbers"),
    ({"channels": (0,)}, r"iio_channels: \[0\]; need two ADC channel numbers >= 0"),
    ({"channels": (-1, 2)}, r"iio_channels: \[-1, 2\]"),
    ({"device": ""}, r"iio_device: empty"),
])
def test_iio_config_rejects_each_malformed_parameter_by_name(kwargs, message):
    with pytest.raises(DriverConfigError, match=message):
        IioConfig(**kwargs)


def test_iio_source_retries_an_absent_board_and_reads_it_once_plugged_in(tmp_path):
    clock = Clock()
    src = make_source(Driver.IIO, IioConfig(str(tmp_path / "iio:device0"), (0, 1)), clock)
    assert isinstance(src, IioSource)
    with pytest.raises(DriverError, match="not found"):  # a device error, not a configuration error
        src.open()
    _fake_iio(tmp_path, left=2050, right=100)
    with src:
        s = src.read()
    assert s.stamp_ns == clock.ns
    assert s.left_n == pytest.approx((2050 - 100) / 3900 * 1000.0) and s.right_n == 0.0
    assert s.left_deg is None and math.isnan(s.left_dps)
    assert not src.is_open


def test_can_and_iio_combined_stamp_once_and_reopen_only_the_missing_part(can, tmp_path):
    from transition_detector.drivers.rmd import RmdConfig, SimulatedRmd

    clock = Clock()
    src = make_source(Driver.CAN_IIO, (RmdConfig("virtual", "rmd-both", timeout_s=0.2),
                                       IioConfig(str(tmp_path / "iio:device0"))), clock)
    assert isinstance(src, Combined)
    motors = SimulatedRmd("rmd-both", lambda: (10.0, 20.0), ids=(1, 2))
    try:
        with pytest.raises(DriverError, match="IIO device"):
            src.open()
        assert src.joints.is_open and not src.loads.is_open and not src.is_open
        _fake_iio(tmp_path, left=4000, right=100)
        src.open()
        s = src.read()
        assert s.stamp_ns == clock.ns
        assert (s.left_deg, s.right_deg, s.left_n, s.right_n) == (pytest.approx(10.0), pytest.approx(20.0),
                                                                  pytest.approx(1000.0), 0.0)
        src.close()
        assert not src.joints.is_open and not src.loads.is_open
    finally:
        src.close()
        motors.close()


def _expected(rec):
    t = rec.t_s - rec.t_s[0]
    vel = [np.gradient(a, rec.t_s) for a in (rec.thigh_left_deg, rec.thigh_right_deg)]
    return [Sample(int(round(float(t[i]) * 1e9)), float(rec.thigh_left_deg[i]), float(rec.thigh_right_deg[i]),
                   float(vel[0][i]), float(vel[1][i]), float(rec.load_left_n[i]), float(rec.load_right_n[i]),
                   None if rec.mode is None else int(rec.mode[i])) for i in range(len(rec))]


def test_sim_source_plays_the_simulated_ewalk_sample_for_sample():
    from transition_detector.synth import Subject, simulate

    cfg = SimConfig("stand:1,walk:4,sit:2", seed=3, rate_hz=100)
    src = make_source(Driver.SIM, cfg)
    assert isinstance(src, SimSource) and src.recorded and isinstance(src, Source)
    with src:
        got = list(iter(src.read, None))
        assert src.read() is None
    rec = simulate(cfg.course, Subject(name="sim", rate_hz=100.0), seed=3, name="sim-seed3")
    assert [repr(s) for s in got] == [repr(s) for s in _expected(rec)]  # repr: -0.0 and bits alike
    assert got[1].stamp_ns == 10_000_000 and len({s.mode for s in got}) == 2


def test_replay_source_plays_a_recording_file_with_its_labels(tmp_path):
    from transition_detector.recording import read_csv, write_csv
    from transition_detector.synth import Subject, simulate

    path = tmp_path / "r.csv"
    write_csv(simulate("stand:1,walk:3", Subject(name="s", rate_hz=50.0), seed=1), path)
    with make_source(Driver.REPLAY, ReplayConfig(str(path))) as src:
        assert isinstance(src, ReplaySource)
        got = list(iter(src.read, None))
    assert [repr(s) for s in got] == [repr(s) for s in _expected(read_csv(path))]


@pytest.mark.parametrize("make,message", [
    (lambda p: SimConfig("fly:3"), r"course: course segment 0 'fly:3': unknown kind 'fly'"),
    (lambda p: SimConfig(""), r"course: course is empty"),
    (lambda p: SimConfig("walk:6", seed=-1), r"seed: -1"),
    (lambda p: SimConfig("walk:6", rate_hz=0.0), r"rate_hz: 0.0; must be a number > 0"),
    (lambda p: ReplayConfig(""), r"replay_file: empty; driver replay needs a recording CSV or rosbag2 folder"),
    (lambda p: ReplayConfig(str(p / "missing.csv")), r"replay_file: .*missing.csv: no such file or directory"),
    (lambda p: ImuConfig(topics=("/a", "/b", "/c")), r"imu_topics: \['/a', '/b', '/c'\]; need 4 topics"),
    (lambda p: ImuConfig(thigh_axes=("+x",)), r"imu_thigh_axes: \['\+x'\]; need 2 axis names"),
    (lambda p: ImuConfig(thigh_axes=("+x", "+q")), r"imu_thigh_axes: axis '\+q'"),
    (lambda p: ImuConfig(thigh_axes=("+x", "x")), r"imu: distal_axis '\+x' and flexion_axis 'x' must differ"),
    (lambda p: ImuConfig(shank_axis="w"), r"imu_shank_axis: axis 'w'"),
    (lambda p: ImuConfig(load_n=0.0), r"imu_load_n: 0.0; must be > 0"),
])
def test_recorded_and_imu_configs_reject_malformed_parameters_by_name(tmp_path, make, message):
    with pytest.raises(DriverConfigError, match=message):
        make(tmp_path)


def test_a_configuration_error_is_not_a_device_error_to_retry_but_still_a_driver_and_config_error():
    assert issubclass(DriverConfigError, ConfigError) and issubclass(DriverConfigError, DriverError)
    assert not issubclass(DriverError, ConfigError)
    with pytest.raises(DriverConfigError, match="driver imu"):
        make_source(Driver.IMU, ImuConfig())
    with pytest.raises(DriverConfigError, match="needs a clock"):
        make_source(Driver.IIO, IioConfig())
    with pytest.raises(ValueError):
        make_source("usb", None)
    assert [d.value for d in Driver] == ["sim", "replay", "can", "iio", "can+iio", "imu"]
