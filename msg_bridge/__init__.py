"""Conversions between ROS 2 messages and the core types.

The only package that knows ROS message types; see :mod:`msg_bridge.conversions`.
"""

from .conversions import *  # noqa: F401,F403
from .conversions import __all__  # noqa: F401
