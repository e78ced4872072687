"""Sensor drivers of the eWalk, with no ROS in them.

Every source of samples is a :class:`Source` (``open()``, ``read()`` one
:class:`Sample`, ``close()``, a context manager) built from a frozen, validated
configuration; :func:`make_source` builds the one a :class:`Driver` names:

* :mod:`.recorded` - ``sim`` (the synthetic eWalk on a course) and ``replay``
  (a recording CSV or a rosbag2), finite and paced by their own stamps;
* :mod:`.rmd`      - ``can``: the hip motors (MyActuator/Gyems RMD X8 Pro) over CAN, python-can;
* :mod:`.iio`      - ``iio``: the FSR insoles through the Linux IIO ADC sysfs interface;
  ``can+iio`` is both (:class:`Combined`);
* :mod:`.imu`      - ``imu``: four IMUs instead of encoders and insoles.  Their samples
  arrive as messages at their own times, so :class:`~.imu.ImuHips` is fed
  (``thigh_sample``/``shank_sample``) rather than polled; its
  :class:`~.imu.ImuConfig` is validated the same way.

Drivers never read a clock: a device source stamps with the clock it is given.
A malformed configuration raises :class:`DriverConfigError` when it is built; a
missing or failing device raises :class:`DriverError` from ``open``/``read``.
"""

from __future__ import annotations

import enum

from .base import (Clock, Combined, DeviceSource, DriverConfigError, DriverError, JointReading, LoadReading, Sample,
                   Source)

__all__ = ["Driver", "DriverError", "DriverConfigError", "JointReading", "LoadReading", "Sample", "Clock", "Source",
           "DeviceSource", "Combined", "make_source"]


class Driver(enum.StrEnum):
    """The ``driver`` parameter of ``sensor_bridge``."""

    SIM = "sim"
    REPLAY = "replay"
    CAN = "can"
    IIO = "iio"
    CAN_IIO = "can+iio"
    IMU = "imu"


def make_source(driver: Driver, config, clock: Clock | None = None) -> Source:
    """The source of ``driver`` from its configuration.

    ``config`` is a :class:`~.recorded.SimConfig`, :class:`~.recorded.ReplayConfig`,
    :class:`~.rmd.RmdConfig` or :class:`~.iio.IioConfig`, and for ``can+iio`` a
    ``(RmdConfig, IioConfig)`` pair; device sources need ``clock``.
    """
    driver = Driver(driver)
    if driver is Driver.SIM:
        from .recorded import SimSource

        return SimSource(config)
    if driver is Driver.REPLAY:
        from .recorded import ReplaySource

        return ReplaySource(config)
    if driver is Driver.IMU:
        raise DriverConfigError("driver imu: the IMUs are fed with messages (drivers.imu.ImuHips), not polled")
    if clock is None:
        raise DriverConfigError(f"driver {driver}: a device source needs a clock")
    from .iio import IioSource
    from .rmd import RmdSource

    if driver is Driver.CAN:
        return RmdSource(config, clock)
    if driver is Driver.IIO:
        return IioSource(config, clock)
    rmd, iio = config
    return Combined(RmdSource(rmd, clock), IioSource(iio, clock), clock)
