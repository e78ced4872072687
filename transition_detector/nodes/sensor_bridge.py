"""``sensor_bridge``: the eWalk's sensors on ROS topics.

Publishes ``/ewalk/joint_states`` (sensor_msgs/JointState, ``left_hip`` and
``right_hip``, rad and rad/s, stamp = time of measurement) and
``/ewalk/insole/{left,right}`` (geometry_msgs/WrenchStamped, ``force.z`` N),
all with sensor-data QoS; ``/ground_truth/mode`` (std_msgs/String, latched)
when the source carries labels; ``/diagnostics`` once a second.

``driver`` picks the source:

* ``sim``     - the synthetic eWalk walking ``course`` in real time (or ``speed``
  times faster), with its ground-truth labels (the default);
* ``replay``  - a recording CSV or rosbag2 (``replay_file``) at ``speed`` x real time;
* ``can``     - the hip motors over CAN (RMD X8 Pro, python-can), no loads;
* ``iio``     - the FSR insoles through IIO sysfs, no angles;
* ``can+iio`` - both: the exoskeleton itself;
* ``imu``     - four sensor_msgs/Imu topics (``imu_topics``: left thigh, right
  thigh, left shank, right shank) instead of encoders and insoles: thigh
  angles from the thigh IMUs (orientation filter + start-up alignment on
  quiet standing, :mod:`transition_detector.imu`), and **loads synthesised
  from the shank gyroscopes' contact** (``imu_load_n`` in contact, 0 in
  swing: no force is measured).  Nothing is published on the joint-state
  topic until both thighs have been aligned (stand still ``0.5 s``); then one
  JointState per pair of thigh samples, stamped with the later one's stamp,
  and one insole message per shank sample with its stamp.

The node is: the parameters -> the driver's frozen, validated configuration
(:mod:`transition_detector.drivers`; a malformed one exits 2 with
``sensor_bridge: error: ...`` before anything opens) -> its
:class:`~transition_detector.drivers.Source` -> a paced loop -> publish.
For sim and replay the stamps are ``start + t`` in the recording's time base,
so they advance ``speed`` times faster than the wall clock; the loads of a
sample are published before its joint state, with the same stamp.  A device
error (absent, unplugged, silent) is logged (throttled), reported on
/diagnostics as ERROR, and retried every ``retry_period_s``; the node never
exits on one.
"""

from __future__ import annotations

import math
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import String

import msg_bridge as mb
from transition_detector.drivers import Driver, DriverConfigError, DriverError, Sample, Source, make_source
from transition_detector.drivers.iio import IioConfig
from transition_detector.drivers.imu import ImuConfig
from transition_detector.drivers.recorded import ReplayConfig, SimConfig
from transition_detector.drivers.rmd import RmdConfig
from transition_detector.errors import TransitionDetectorError
from transition_detector.nodes.common import (DIAG, DIAGNOSTICS_TOPIC, ERROR, JOINT_TOPIC, LATCHED, LOAD_TOPICS, OK,
                                              SENSOR, TRUTH_TOPIC, WARN, Params, diagnostic_array, run_node, topic_key)
from transition_detector.synth import DEMO_COURSE


class SensorBridge(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__("sensor_bridge", **kwargs)
        P = Params(self)
        self.driver = P.declare("driver", "sim", "sensor source", choices=Driver)
        self.rate_hz = P.declare("rate_hz", 200.0, "sample rate: sim subject's rate, can/iio polling rate [Hz]",
                                 20.0, 5000.0)
        self.course = P.declare("course", DEMO_COURSE, "sim: course, e.g. 'stand:2,walk:6,stairs_up:8,walk:4'")
        self.seed = P.declare("seed", 7, "sim: seed of the virtual subject's noise and steps", 0, 2**31 - 1)
        self.speed = P.declare("speed", 1.0, "sim/replay: playback speed, x real time", 0.05, 50.0)
        self.replay_file = P.declare("replay_file", "", "replay: recording CSV or rosbag2 folder")
        self.exit_at_end = P.declare("exit_at_end", True, "sim/replay: exit when the course or file ends")
        self.start_delay_s = P.declare("start_delay_s", 1.0, "sim/replay: wait before the first sample [s]",
                                       0.0, 60.0)
        self.can_interface = P.declare("can_interface", "socketcan", "python-can interface (socketcan, virtual, ...)")
        self.can_channel = P.declare("can_channel", "can0", "CAN channel")
        self.can_ids = P.declare("can_ids", [1, 2], "RMD motor ids (left, right), 1..32")
        self.gear_ratio = P.declare("gear_ratio", 1.0, "motor output shaft turns per hip turn", 0.01, 1000.0)
        self.direction = P.declare("direction", [1.0, 1.0], "+1/-1 per side (left, right) so flexion is positive")
        self.zero_deg = P.declare("zero_deg", [0.0, 0.0], "homing zero per side (left, right): reading with the "
                                  "thigh vertical [deg]")
        self.can_timeout_s = P.declare("can_timeout_s", 0.004, "reply timeout per motor request [s]", 0.0002, 1.0)
        self.iio_device = P.declare("iio_device", "/sys/bus/iio/devices/iio:device0", "IIO ADC device folder")
        self.iio_channels = P.declare("iio_channels", [0, 1], "ADC channels of the left and right insole")
        self.iio_left_counts = P.declare("iio_left_counts", [100.0, 4000.0], "left cell calibration: counts")
        self.iio_left_newtons = P.declare("iio_left_newtons", [0.0, 1000.0], "left cell calibration: newtons")
        self.iio_right_counts = P.declare("iio_right_counts", [100.0, 4000.0], "right cell calibration: counts")
        self.iio_right_newtons = P.declare("iio_right_newtons", [0.0, 1000.0], "right cell calibration: newtons")
        self.wait_for_subscribers = P.declare("wait_for_subscribers", 1, "sim/replay: start only when this many "
                                              "nodes subscribe to the joint states (at most 60 s; 0 = at once)",
                                              0, 100)
        self.retry_period_s = P.declare("retry_period_s", 1.0, "wait between attempts to reopen a failed device [s]",
                                        0.05, 60.0)
        if self.driver == "imu":
            self._declare_imu(P)
        P.check()
        self.config = self._driver_config()  # a malformed driver parameter stops here: exit 2, never retried
        self.source: Source | None = None if self.driver is Driver.IMU else \
            make_source(self.driver, self.config, self._now_ns)
        self.pub_j = self.create_publisher(JointState, JOINT_TOPIC, SENSOR)
        self.pub_l = [self.create_publisher(WrenchStamped, t, SENSOR) for t in LOAD_TOPICS]
        self.pub_truth = self.create_publisher(String, TRUTH_TOPIC, LATCHED)
        self.pub_diag = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, DIAG)
        self._jmsg, self._lmsg = JointState(), [WrenchStamped(), WrenchStamped()]
        self.published = 0
        self.topic_counts = {JOINT_TOPIC: 0, LOAD_TOPICS[0]: 0, LOAD_TOPICS[1]: 0}
        self.window = 0
        self.late = 0
        self.errors = 0
        self.last_error = ""
        self.level = OK
        self.next_diag = time.monotonic() + 1.0
        self.finished = False

    def _declare_imu(self, P: Params) -> None:
        """Declared only for this driver until config/nodes.yaml lists them (the params-file test compares that
        file with the defaults a sim bridge declares)."""
        self.imu_topics = P.declare("imu_topics", ["/imu/thigh_left", "/imu/thigh_right", "/imu/shank_left",
                                                   "/imu/shank_right"],
                                    "imu: sensor_msgs/Imu topics: left thigh, right thigh, left shank, right shank")
        self.imu_thigh_axes = P.declare("imu_thigh_axes", ["+x", "+z"], "imu: thigh sensor axes (distal, flexion), "
                                        "e.g. Camargo's ['+x', '+z']")
        self.imu_shank_axis = P.declare("imu_shank_axis", "+z", "imu: shank gyroscope axis whose positive rotation "
                                        "is the forward swing")
        self.imu_standing_deg = P.declare("imu_standing_deg", 5.0, "imu: thigh angle assigned to the start-up "
                                          "standing posture [deg]", -30.0, 30.0)
        self.imu_load_n = P.declare("imu_load_n", 350.0, "imu: synthesised load of a foot in contact [N]",
                                    41.0, 5000.0)

    # -- publishing ----------------------------------------------------------
    def publish_sample(self, ns: int, thl: float, thr: float, vl: float, vr: float,
                       ll: float | None, lr: float | None) -> None:
        counts = self.topic_counts
        if ll is not None:
            self.pub_l[0].publish(mb.load_to_wrench(ns, ll, "left_insole", self._lmsg[0]))
            self.pub_l[1].publish(mb.load_to_wrench(ns, lr, "right_insole", self._lmsg[1]))
            counts[LOAD_TOPICS[0]] += 1
            counts[LOAD_TOPICS[1]] += 1
        if thl is not None:
            self.pub_j.publish(mb.thighs_to_joint_state(ns, thl, thr, vl, vr, "", self._jmsg))
            counts[JOINT_TOPIC] += 1
        self.published += 1
        self.window += 1

    def diagnostics(self, force: bool = False) -> None:
        now = time.monotonic()
        if now < self.next_diag and not force:
            return
        dt = now - self.next_diag + 1.0
        if not self.context.ok():  # stopping: the publisher is gone with the context
            return
        vals = {"driver": self.driver, "output_rate_hz": f"{self.window / max(dt, 1e-9):.1f}",
                "samples_published": self.published, "late_samples": self.late, "device_errors": self.errors,
                "finished": self.finished}
        vals.update({f"published{topic_key(t)}": n for t, n in self.topic_counts.items()})
        if self.last_error:
            vals["last_error"] = self.last_error
        msg = {OK: "ok", WARN: self.last_error or "falling behind", ERROR: self.last_error or "error"}[self.level]
        self.pub_diag.publish(diagnostic_array(self.get_clock().now().to_msg(), "transition_detector: sensor_bridge",
                                               self.level, msg, vals))
        self.window = 0
        self.next_diag = now + 1.0

    def device_error(self, err: Exception) -> None:
        self.errors += 1
        self.level = ERROR
        self.last_error = str(err)
        self.get_logger().error(f"{err}; retrying every {self.retry_period_s:g} s",
                                throttle_duration_sec=5.0)

    # -- the source ----------------------------------------------------------
    def _driver_config(self):
        """The chosen driver's frozen configuration, checked (:class:`DriverConfigError` names the parameter)."""
        d = self.driver
        if d is Driver.SIM:
            return SimConfig(self.course, self.seed, self.rate_hz)
        if d is Driver.REPLAY:
            return ReplayConfig(self.replay_file)
        if d is Driver.IMU:
            return ImuConfig(tuple(self.imu_topics), tuple(self.imu_thigh_axes), self.imu_shank_axis,
                             self.imu_standing_deg, self.imu_load_n, self.rate_hz)
        rmd = iio = None
        if d in (Driver.CAN, Driver.CAN_IIO):
            rmd = RmdConfig(self.can_interface, self.can_channel, tuple(self.can_ids), self.gear_ratio,
                            tuple(self.direction), tuple(self.zero_deg), self.can_timeout_s)
        if d in (Driver.IIO, Driver.CAN_IIO):
            iio = IioConfig(self.iio_device, tuple(self.iio_channels), tuple(self.iio_left_counts),
                            tuple(self.iio_left_newtons), tuple(self.iio_right_counts), tuple(self.iio_right_newtons))
        return (rmd, iio) if d is Driver.CAN_IIO else rmd or iio

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _publish(self, stamp_ns: int, s: Sample) -> None:
        self.publish_sample(stamp_ns, s.left_deg, s.right_deg, s.left_dps, s.right_dps, s.left_n, s.right_n)

    def _sleep_until(self, executor, due: float) -> float:
        """Spin and sleep until the monotonic time ``due``; returns the time it woke."""
        while True:
            now = time.monotonic()
            if now >= due:
                return now
            if due - now > 0.02:
                executor.spin_once(timeout_sec=min(due - now - 0.01, 0.1))
                self.diagnostics()
            else:
                time.sleep(max(due - now - 0.0002, 0.0))

    def _wait_for_subscribers(self, executor) -> None:
        """A replay nobody hears is lost: wait (at most 60 s) for ``wait_for_subscribers`` subscribers."""
        want = self.wait_for_subscribers
        if not want:
            return
        give_up = time.monotonic() + 60.0
        while rclpy.ok() and time.monotonic() < give_up and self.pub_j.get_subscription_count() < want:
            executor.spin_once(timeout_sec=0.05)
        if self.pub_j.get_subscription_count() < want:
            raise DriverError(f"wait_for_subscribers: only {self.pub_j.get_subscription_count()} of "
                              f"{want} subscribers after 60 s")

    def play(self, executor) -> None:
        """sim and replay: publish the whole recording, paced by its stamps against the wall clock."""
        src = self.source
        with src:
            rec = src.recording
            self.get_logger().info(f"{self.driver}: {rec.name}, {len(rec)} samples, {rec.duration_s:.1f} s at "
                                   f"{rec.rate_hz:.0f} Hz, x{self.speed:g}")
            self._wait_for_subscribers(executor)
            wall0 = time.monotonic() + self.start_delay_s
            stamp0 = self._now_ns() + int(self.start_delay_s * 1e9)
            late_s = 2 * (1.0 / max(rec.rate_hz, 1.0)) / self.speed
            truth = None
            while (s := src.read()) is not None:
                due = wall0 + s.stamp_ns * 1e-9 / self.speed
                if self._sleep_until(executor, due) - due > late_s:
                    self.late += 1
                if not rclpy.ok():
                    return
                if s.mode is not None and s.mode != truth:
                    truth = s.mode
                    self.pub_truth.publish(mb.mode_to_msg(truth))
                self._publish(stamp0 + s.stamp_ns, s)
                self.diagnostics()
        self.finished = True
        self.diagnostics(force=True)
        self.get_logger().info(f"{self.driver}: end of {rec.name} after {self.published} samples")

    def poll(self, executor) -> None:
        """can / iio / can+iio: open the devices (retried every retry_period_s), poll them at rate_hz."""
        src, period = self.source, 1.0 / self.rate_hz
        next_t = retry_at = 0.0
        try:
            while rclpy.ok():
                if not src.is_open:
                    if time.monotonic() >= retry_at:
                        if self._open_devices():
                            next_t = time.monotonic()
                            continue
                        retry_at = time.monotonic() + self.retry_period_s
                    executor.spin_once(timeout_sec=min(self.retry_period_s, 0.1))
                    self.diagnostics()
                    continue
                next_t = self._tick(executor, next_t, period)
                try:
                    s = src.read()
                except DriverError as err:
                    self.device_error(err)
                    src.close()  # reopened (and checked again) after retry_period_s
                    retry_at = time.monotonic() + self.retry_period_s
                    continue
                self.level = OK  # the device answers again (last_error stays in the diagnostics values)
                self._publish(s.stamp_ns, s)
                self.diagnostics()
        finally:
            src.close()

    def _open_devices(self) -> bool:
        try:
            self.source.open()
        except DriverConfigError:
            raise
        except (DriverError, OSError, ValueError) as err:
            self.device_error(err)
            return False
        self.level, self.last_error = OK, ""
        self.get_logger().info(f"{self.driver}: devices open, polling at {self.rate_hz:g} Hz")
        return True

    def _tick(self, executor, next_t: float, period: float) -> float:
        """Spin until the poll due at ``next_t``; returns when the next one is due (a late one restarts the beat)."""
        now = time.monotonic()
        if next_t - now > 0.002:
            executor.spin_once(timeout_sec=next_t - now - 0.001)
        wait = next_t - time.monotonic()
        if wait > 0:
            time.sleep(wait)
        if time.monotonic() - next_t > 2 * period:
            self.late += 1
            next_t = time.monotonic()
        return next_t + period

    def run_imu(self, executor) -> None:
        """imu: subscribe the four Imu topics, publish joint states and synthesised loads."""
        from sensor_msgs.msg import Imu

        from transition_detector.drivers.imu import ImuHips

        topics = list(self.config.topics)
        hips = ImuHips.from_config(self.config)
        self.imu = hips
        last = [-1, -1]  # stamp (ns) of each thigh's latest aligned sample
        sent = [-1]

        def stamp(m) -> int:
            return int(m.header.stamp.sec) * 1_000_000_000 + int(m.header.stamp.nanosec)

        def thigh(leg: int, m) -> None:
            ns = stamp(m)
            a, g = m.linear_acceleration, m.angular_velocity
            ang = hips.thigh_sample(leg, ns * 1e-9, (a.x, a.y, a.z), (g.x, g.y, g.z))
            if math.isnan(ang):
                return
            last[leg] = ns
            if min(last) > sent[0]:
                sent[0] = max(last)
                self.pub_j.publish(mb.thighs_to_joint_state(sent[0], hips.angle[0], hips.angle[1], hips.rate_dps[0],
                                                            hips.rate_dps[1], "", self._jmsg))
                self.topic_counts[JOINT_TOPIC] += 1
                self.published += 1
                self.window += 1

        def shank(leg: int, m) -> None:
            ns = stamp(m)
            g = m.angular_velocity
            ld = hips.shank_sample(leg, ns * 1e-9, (g.x, g.y, g.z))
            self.pub_l[leg].publish(mb.load_to_wrench(ns, ld, ("left_insole", "right_insole")[leg], self._lmsg[leg]))
            self.topic_counts[LOAD_TOPICS[leg]] += 1

        self._imu_subs = [
            self.create_subscription(Imu, topics[0], lambda m: thigh(0, m), SENSOR),
            self.create_subscription(Imu, topics[1], lambda m: thigh(1, m), SENSOR),
            self.create_subscription(Imu, topics[2], lambda m: shank(0, m), SENSOR),
            self.create_subscription(Imu, topics[3], lambda m: shank(1, m), SENSOR),
        ]
        self.get_logger().info(f"imu: {topics}, filter {hips.backend}; stand still to align the thighs")
        logged = False
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
            if not logged and hips.aligned:
                logged = True
                self.get_logger().info("imu: both thighs aligned on standing, publishing")
            self.level = OK if hips.aligned else WARN
            self.last_error = "" if hips.aligned else "imu: waiting for quiet standing to align the thighs"
            self.diagnostics()


def _run(node: SensorBridge) -> None:
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    if node.driver is Driver.IMU:
        node.run_imu(executor)
    elif node.source.recorded:
        node.play(executor)
        while rclpy.ok() and not node.exit_at_end:
            executor.spin_once(timeout_sec=0.1)
            node.diagnostics()
        time.sleep(0.2)  # let reliable late messages (ground truth) go out
    else:
        node.poll(executor)


def main(args=None) -> int:
    return run_node("sensor_bridge", SensorBridge, _run, args, errors=(TransitionDetectorError,))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
