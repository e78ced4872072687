"""The ROS contract of the package, in one place: topic names, joint names, units.

No ROS import here: the core's bag reader (:mod:`transition_detector.bagio`) uses it as the nodes do.
The QoS profiles are :mod:`msg_bridge.qos` (they need rclpy); message decoding is
:mod:`msg_bridge.decode` (message objects) and :mod:`msg_bridge.cdr` (wire bytes).
"""

from __future__ import annotations

import math

__all__ = ["JOINT_TOPIC", "LOAD_TOPICS", "TRUTH_TOPIC", "MODE_TOPIC", "MODE_ID_TOPIC", "TRANSITION_TOPIC",
           "ICF_TOPIC", "DIAGNOSTICS_TOPIC", "JOINT_NAMES", "DEG_PER_RAD", "RAD_PER_DEG"]

#: ``sensor_msgs/JointState``: both thigh angles (rad) with one stamp.
JOINT_TOPIC = "/ewalk/joint_states"
#: ``geometry_msgs/WrenchStamped`` per foot (left, right): the vertical load in ``force.z`` (N).
LOAD_TOPICS = ("/ewalk/insole/left", "/ewalk/insole/right")
#: ``std_msgs/String``: the ground-truth mode label (no stamp).
TRUTH_TOPIC = "/ground_truth/mode"
#: ``std_msgs/String``: the detected mode label.
MODE_TOPIC = "/locomotion/mode"
#: ``std_msgs/UInt8``: the detected mode as its integer (``transition_detector.modes.Mode``: sit 0, walk 1,
#: stair_ascent 2, stair_descent 3), latched like ``MODE_TOPIC``: a mode a plot can draw.
MODE_ID_TOPIC = "/locomotion/mode_id"
#: ``lifecycle_msgs/TransitionEvent``: each detected transition, stamped with its sensor sample.
TRANSITION_TOPIC = "/locomotion/transition"
#: ``geometry_msgs/Vector3Stamped`` (debug, ``icf_debug``): per classifier event, ``vector.x`` the ICF value,
#: ``vector.y`` its cut, ``vector.z`` the index in ``TRANSITIONS`` of the transition it was tested for.
ICF_TOPIC = "/locomotion/icf"
DIAGNOSTICS_TOPIC = "/diagnostics"

#: Joint names of the eWalk's hips in ``/ewalk/joint_states`` (left, right).
JOINT_NAMES = ("left_hip", "right_hip")

#: Topics in rad (REP 103), the core in degrees: the one conversion factor each way.
DEG_PER_RAD = 180.0 / math.pi
RAD_PER_DEG = math.pi / 180.0
