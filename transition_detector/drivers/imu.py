"""IMUs instead of encoders and insoles (issue 12), with no ROS in it.

:class:`ImuHips` turns two thigh IMUs and two shank gyroscopes into the
package's contract: per sample, the two thigh angles (deg, flexion positive)
with their rates (deg/s), and per foot a **synthesised load** (N): ``load_n``
while the shank gyroscope says the foot is in contact, 0 in swing (no insole
measures anything; the detector's HS/TO thresholds just see clean edges).
See :mod:`transition_detector.imu` for the filters, the start-up alignment
and the lag.

Thigh angles are NaN until that thigh has been aligned on ``align_hold_s``
of quiet standing: the caller publishes nothing until both are aligned.
Accelerations come in m/s^2 (sensor_msgs/Imu, REP 145) and are divided by
g here; angular rates in rad/s.

The IMUs are not polled: their samples arrive as messages at their own times,
so the caller feeds :meth:`ImuHips.thigh_sample`/:meth:`ImuHips.shank_sample`
instead of calling a ``read()``.  :class:`ImuConfig` is checked like every
driver's configuration (:class:`~.base.DriverConfigError` naming the parameter).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from ..imu import G, GyroContact, ThighAngle, axis_vector
from .base import DriverConfigError

__all__ = ["ImuConfig", "ImuHips"]

LEGS = ("left", "right")


class ImuHips:
    def __init__(self, thigh_axes: Sequence[str] = ("+x", "+z"), shank_axis: str = "+z",
                 standing_deg: float = 5.0, load_n: float = 350.0, backend: str = "tilt",
                 rate_hz: float = 200.0, thigh_axes_right: Sequence[str] | None = None,
                 shank_axis_right: str | None = None) -> None:
        try:
            ta = [tuple(thigh_axes), tuple(thigh_axes_right or thigh_axes)]
            sa = [axis_vector(shank_axis), axis_vector(shank_axis_right or shank_axis)]
            if any(len(x) != 2 for x in ta):
                raise ValueError(f"thigh axes need two names (distal, flexion), got {ta}")
            self.thigh = [ThighAngle(a[0], a[1], standing_deg=standing_deg, backend=backend, rate_hz=rate_hz)
                          for a in ta]
            self.flex = [axis_vector(a[1]) for a in ta]
        except (ValueError, TypeError) as err:
            raise DriverConfigError(f"imu: {err}") from None
        self.shank_axis = sa
        self.contact = [GyroContact(load_n=load_n), GyroContact(load_n=load_n)]
        self.angle = [math.nan, math.nan]
        self.rate_dps = [math.nan, math.nan]
        self.t_thigh = [math.nan, math.nan]
        self.load = [float(load_n), float(load_n)]
        self.backend = self.thigh[0].backend

    @classmethod
    def from_config(cls, config: ImuConfig) -> ImuHips:
        c = config
        return cls(c.thigh_axes, c.shank_axis, c.standing_deg, c.load_n, "tilt", c.rate_hz)

    @property
    def aligned(self) -> bool:
        return all(t.aligned for t in self.thigh)

    def thigh_sample(self, leg: int, t_s: float, acc_mps2: Sequence[float], gyr_rad_s: Sequence[float]) -> float:
        """One thigh IMU sample; returns that thigh's angle (NaN until aligned)."""
        acc = [float(a) / G for a in acc_mps2]
        gyr = [float(g) for g in gyr_rad_s]
        if not all(math.isfinite(v) for v in acc + gyr) or not math.isfinite(t_s):
            return self.angle[leg]
        a = self.thigh[leg].update(t_s, acc, gyr)
        f = self.flex[leg]
        self.angle[leg] = a
        self.rate_dps[leg] = math.degrees(f[0] * gyr[0] + f[1] * gyr[1] + f[2] * gyr[2])
        self.t_thigh[leg] = t_s
        return a

    def shank_sample(self, leg: int, t_s: float, gyr_rad_s: Sequence[float]) -> float:
        """One shank gyroscope sample; returns that foot's synthesised load (N)."""
        s = self.shank_axis[leg]
        w = s[0] * float(gyr_rad_s[0]) + s[1] * float(gyr_rad_s[1]) + s[2] * float(gyr_rad_s[2])
        self.load[leg] = self.contact[leg].update(t_s, w)
        return self.load[leg]


@dataclass(frozen=True)
class ImuConfig:
    """The ``imu`` driver's settings (the bridge's ``imu_*`` parameters and ``rate_hz``).

    Checked when built: four topic names (left thigh, right thigh, left shank,
    right shank), two thigh axes (distal, flexion) that differ, a shank axis, a
    finite standing angle and a load > 0.
    """

    topics: tuple[str, ...] = ("/imu/thigh_left", "/imu/thigh_right", "/imu/shank_left", "/imu/shank_right")
    thigh_axes: tuple[str, ...] = ("+x", "+z")
    shank_axis: str = "+z"
    standing_deg: float = 5.0
    load_n: float = 350.0
    rate_hz: float = 200.0

    def __post_init__(self) -> None:
        topics = tuple(self.topics)
        if len(topics) != 4 or not all(isinstance(t, str) and t for t in topics):
            raise DriverConfigError(f"imu_topics: {list(topics)}; need 4 topics (thigh left, thigh right, "
                                    "shank left, shank right)")
        axes = tuple(self.thigh_axes)
        if len(axes) != 2:
            raise DriverConfigError(f"imu_thigh_axes: {list(axes)}; need 2 axis names (distal, flexion)")
        for name, v in (("imu_thigh_axes", axes[0]), ("imu_thigh_axes", axes[1]), ("imu_shank_axis", self.shank_axis)):
            try:
                axis_vector(v)
            except ValueError as err:
                raise DriverConfigError(f"{name}: {err}") from None
        if not math.isfinite(self.standing_deg):
            raise DriverConfigError(f"imu_standing_deg: {self.standing_deg!r}; must be finite")
        if not (math.isfinite(self.load_n) and self.load_n > 0):
            raise DriverConfigError(f"imu_load_n: {self.load_n!r}; must be > 0")
        object.__setattr__(self, "topics", topics)
        object.__setattr__(self, "thigh_axes", axes)
        ImuHips.from_config(self)  # the filters' own checks (distal and flexion axes differ, ...)
