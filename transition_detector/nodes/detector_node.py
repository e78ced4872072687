"""``detector``: the core detector as an rclpy lifecycle node.

Subscribes ``/ewalk/joint_states`` (sensor_msgs/JointState, rad) and
``/ewalk/insole/{left,right}`` (geometry_msgs/WrenchStamped, ``force.z`` N);
runs :class:`transition_detector.Detector` once per joint-state sample, with
the latest load of each foot held; publishes ``/locomotion/mode``
(std_msgs/String, reliable + transient-local, depth 1, on change) and
``/locomotion/transition`` (lifecycle_msgs/TransitionEvent, reliable, depth
20).  Driven by the subscription, not by a timer.

configure: reads and validates parameters and thresholds, creates publishers;
activate: starts detection; deactivate: stops publishing (a supervisor's
gate).  ``autostart`` (default true) configures and activates by itself.
"""

from __future__ import annotations

import sys

import rclpy
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.lifecycle import LifecycleNode, LifecycleState, TransitionCallbackReturn
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

from geometry_msgs.msg import WrenchStamped
from lifecycle_msgs.msg import TransitionEvent
from sensor_msgs.msg import JointState
from std_msgs.msg import String

import msg_bridge as mb
from transition_detector.config import PARAMETERS, load_config
from transition_detector.detector import Detector
from transition_detector.errors import ConfigError

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
EVENTS = QoSProfile(depth=20, reliability=ReliabilityPolicy.RELIABLE)


class DetectorNode(LifecycleNode):
    def __init__(self, **kwargs) -> None:
        super().__init__("transition_detector", **kwargs)
        self.declare_parameter("thresholds_file", "", ParameterDescriptor(
            description="thresholds YAML; empty = the packaged config/thresholds.yaml"))
        self.declare_parameter("backend", "threshold", ParameterDescriptor(
            description="classifier back end: threshold or model"))
        self.declare_parameter("autostart", True, ParameterDescriptor(
            description="configure and activate at start-up"))
        self.declare_parameter("load_max_age_s", 0.1, ParameterDescriptor(
            description="a held foot load older than this is stale (counted) and the sample is skipped",
            floating_point_range=[FloatingPointRange(from_value=0.001, to_value=10.0)]))
        for key, spec in PARAMETERS.items():
            self.declare_parameter(key, float(spec.default), ParameterDescriptor(
                description=f"{spec.description} [{spec.unit}]",
                floating_point_range=[FloatingPointRange(from_value=spec.lo, to_value=spec.hi)]))
        self.det: Detector | None = None
        self.active = False
        self.load = [0.0, 0.0]
        self.load_ns = [-1, -1]
        self.stale_loads = 0
        self.bad_msgs = 0
        self.mode_pub = self.tr_pub = None

    # -- lifecycle -------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        p = {k: self.get_parameter(k).value for k in PARAMETERS}
        path = self.get_parameter("thresholds_file").value or None
        backend = self.get_parameter("backend").value
        try:
            cfg = load_config(path, overrides=p)
            self.det = Detector(cfg, backend=backend)
        except ConfigError as err:
            self.get_logger().error(f"configuration rejected: {err}")
            return TransitionCallbackReturn.FAILURE
        self.max_age_ns = int(self.get_parameter("load_max_age_s").value * 1e9)
        self.mode_pub = self.create_publisher(String, "/locomotion/mode", LATCHED)
        self.tr_pub = self.create_publisher(TransitionEvent, "/locomotion/transition", EVENTS)
        self.create_subscription(JointState, "/ewalk/joint_states", self.on_joints, qos_profile_sensor_data)
        self.create_subscription(WrenchStamped, "/ewalk/insole/left", lambda m: self.on_load(0, m),
                                 qos_profile_sensor_data)
        self.create_subscription(WrenchStamped, "/ewalk/insole/right", lambda m: self.on_load(1, m),
                                 qos_profile_sensor_data)
        self.get_logger().info(f"configured: {cfg.source}, back end {backend}")
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = True
        self.mode_pub.publish(mb.mode_to_msg(self.det.mode))
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.active = False
        return super().on_deactivate(state)

    # -- data ------------------------------------------------------------------
    def on_load(self, side: int, msg: WrenchStamped) -> None:
        self.load_ns[side], self.load[side] = mb.wrench_to_load(msg)

    def on_joints(self, msg: JointState) -> None:
        det = self.det
        if det is None:
            return
        try:
            ns, thl, thr = mb.joint_state_to_thighs(msg)
        except ValueError:
            self.bad_msgs += 1
            return
        if ns - self.load_ns[0] > self.max_age_ns or ns - self.load_ns[1] > self.max_age_ns:
            self.stale_loads += 1
            return
        tr = det.update(ns * 1e-9, thl, thr, self.load[0], self.load[1])
        if tr is not None and self.active:
            self.tr_pub.publish(mb.transition_to_msg(tr, ns))
            self.mode_pub.publish(mb.mode_to_msg(tr.target))


def main(args=None) -> int:
    rclpy.init(args=args)
    node = DetectorNode()
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    rc = 0
    try:
        if node.get_parameter("autostart").value:
            if node.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                rc = 2
                return rc
            node.trigger_activate()
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return rc


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
