"""Conversions between ROS messages and the core types (the only place message types are known)."""
