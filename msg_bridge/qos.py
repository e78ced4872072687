"""The QoS profiles of the package's topics, named once (every publisher and subscription uses these)."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data

__all__ = ["SENSOR", "SENSOR_IN", "LATCHED", "EVENTS", "DEBUG", "DIAG"]

#: sensor streams: best effort, volatile, keep last 5
SENSOR = qos_profile_sensor_data
#: what the detector and recorder subscribe with: compatible with SENSOR, but a
#: deeper queue so a short stall of the receiving process loses no sample
SENSOR_IN = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT,
                       durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
#: latched state (ground truth, mode): reliable, transient local, depth 1
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: transitions: reliable, keep last 20
EVENTS = QoSProfile(depth=20, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)
#: debug streams (the ICF values per event): reliable, volatile, keep last 100
DEBUG = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                   history=HistoryPolicy.KEEP_LAST)
DIAG = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
