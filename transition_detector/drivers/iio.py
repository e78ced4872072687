"""FSR insoles through the Linux IIO ADC sysfs interface (BeagleBone Black style).

Each cell is one ADC channel, read from
``<device>/in_voltage<N>_raw`` (integer counts; the BeagleBone's AM335x ADC
is 12 bit, 0-4095).  Counts become newtons by a per-cell calibration table:
``counts`` and ``newtons`` are increasing lists of the same length, linearly
interpolated in between and clamped at the ends (an FSR is nonlinear; two
points give a linear gain and offset).  Loads below the first point are 0 N.
:class:`IioConfig` holds and checks the device, channels and tables;
:class:`IioSource` is the ``iio`` driver.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from .base import DeviceSource, DriverConfigError, DriverError, LoadReading, Sample, numbers, pair, shown

__all__ = ["IioInsoles", "IioConfig", "IioSource", "Calibration"]


class Calibration:
    """One cell's counts -> newtons table; :class:`DriverConfigError` naming ``name`` if it is malformed."""

    def __init__(self, counts: Sequence[float], newtons: Sequence[float], name: str = "cell calibration") -> None:
        c = np.asarray(numbers(f"{name} (counts)", counts), dtype=float)
        n = np.asarray(numbers(f"{name} (newtons)", newtons), dtype=float)
        if len(c) < 2 or len(c) != len(n):
            raise DriverConfigError(f"{name}: counts and newtons need the same length >= 2 "
                                    f"(got {len(c)} and {len(n)})")
        if np.any(np.diff(c) <= 0) or np.any(np.diff(n) < 0):
            raise DriverConfigError(f"{name}: counts must increase and newtons must not decrease "
                                    f"(got counts {c.tolist()}, newtons {n.tolist()})")
        self.counts, self.newtons = c, n

    def __call__(self, raw: float) -> float:
        if raw < self.counts[0]:
            return 0.0
        return float(np.interp(raw, self.counts, self.newtons))


class IioInsoles:
    """Read the left and right cells of one IIO device (``/sys/bus/iio/devices/iio:device0``)."""

    def __init__(self, device: str | os.PathLike, channels: Sequence[int], calibrations: Sequence[Calibration],
                 max_counts: int = 4095) -> None:
        self.device = Path(device)
        if len(calibrations) != 2:
            raise DriverConfigError(f"iio: {len(calibrations)} calibrations; need two (left, right)")
        self.paths = [self.device / f"in_voltage{c}_raw" for c in _channels(channels)]
        self.cal = list(calibrations)
        self.max_counts = max_counts
        self.errors = 0
        self.check()

    def check(self) -> None:
        if not self.device.is_dir():
            raise DriverError(f"IIO device {self.device} not found (is the ADC overlay loaded?)")
        for p in self.paths:
            if not p.exists():
                raise DriverError(f"IIO channel {p} not found on {self.device}")

    def _raw(self, p: Path) -> int:
        try:
            with open(p, "rb", buffering=0) as f:
                txt = f.read(32)
        except OSError as err:
            self.errors += 1
            raise DriverError(f"reading {p}: {err.strerror or err}") from err
        try:
            v = int(txt.strip())
        except ValueError:
            self.errors += 1
            raise DriverError(f"{p}: not an integer count: {txt[:16]!r}") from None
        if not 0 <= v <= self.max_counts:
            self.errors += 1
            raise DriverError(f"{p}: count {v} outside 0..{self.max_counts} (cell disconnected?)")
        return v

    def read(self) -> LoadReading:
        return LoadReading(self.cal[0](self._raw(self.paths[0])), self.cal[1](self._raw(self.paths[1])))


def _channels(channels) -> tuple[int, int]:
    try:
        ch = pair("iio_channels", channels, int)
    except DriverConfigError:
        ch = None
    if ch is None or min(ch) < 0:
        raise DriverConfigError(f"iio_channels: {shown(channels)}; need two ADC channel numbers >= 0 (left, right)")
    return ch


@dataclass(frozen=True)
class IioConfig:
    """The ``iio`` driver's settings: the device folder, two channels, a table per cell.

    Checked when built (:class:`DriverConfigError` naming the parameter): the
    tables as :class:`Calibration` does, the channels two numbers >= 0, the
    device a non-empty path.  Whether the device exists is ``open()``'s business:
    a board not plugged in yet is retried, not refused.
    """

    device: str = "/sys/bus/iio/devices/iio:device0"
    channels: tuple[int, int] = (0, 1)
    left_counts: tuple[float, ...] = (100.0, 4000.0)
    left_newtons: tuple[float, ...] = (0.0, 1000.0)
    right_counts: tuple[float, ...] = (100.0, 4000.0)
    right_newtons: tuple[float, ...] = (0.0, 1000.0)
    max_counts: int = 4095

    def __post_init__(self) -> None:
        if not str(self.device):
            raise DriverConfigError("iio_device: empty; need the IIO device folder")
        object.__setattr__(self, "channels", _channels(self.channels))
        for side in ("left", "right"):
            for what in ("counts", "newtons"):
                k = f"{side}_{what}"
                object.__setattr__(self, k, numbers(f"iio_{k}", getattr(self, k)))
        self.calibrations()

    def calibrations(self) -> tuple[Calibration, Calibration]:
        return (Calibration(self.left_counts, self.left_newtons, "iio_left_counts/iio_left_newtons"),
                Calibration(self.right_counts, self.right_newtons, "iio_right_counts/iio_right_newtons"))


class IioSource(DeviceSource):
    """The ``iio`` driver: both cells of an :class:`IioConfig` per sample; no angles."""

    name = "IIO insoles"

    def connect(self) -> IioInsoles:
        c = self.config
        return IioInsoles(c.device, c.channels, c.calibrations(), c.max_counts)

    def poll(self, device: IioInsoles, stamp_ns: int) -> Sample:
        ld = device.read()
        return Sample(stamp_ns, None, None, math.nan, math.nan, ld.left_n, ld.right_n)
