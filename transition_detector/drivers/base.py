"""What every source of samples shares: the sample, the interface, the two kinds of error.

A :class:`Source` is opened, read one :class:`Sample` at a time and closed; it is a
context manager (``with source: source.read()``).  Two kinds of failure are kept
apart on purpose:

* :class:`DriverConfigError` - a driver parameter is malformed (two motors with
  one id, a direction of 0.5, a calibration table that goes down).  Raised when
  the configuration is built, before anything is opened; retrying cannot help.
* :class:`DriverError` - a device is missing, silent or answering nonsense.
  Raised by ``open()``/``read()``; the caller closes the source and retries.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, Callable, NamedTuple, Sequence

from ..errors import ConfigError, TransitionDetectorError

__all__ = ["DriverError", "DriverConfigError", "JointReading", "LoadReading", "Sample", "Clock", "Source",
           "DeviceSource", "Combined", "pair", "positive", "numbers", "shown"]

#: a clock in integer nanoseconds (the caller's: the ROS clock in the bridge); drivers never read one themselves
Clock = Callable[[], int]


class DriverError(TransitionDetectorError):
    """A device is missing, silent or answering nonsense (the message says which)."""


class DriverConfigError(DriverError, ConfigError):
    """A driver parameter is malformed; the message names the parameter and what it allows."""


class JointReading(NamedTuple):
    left_deg: float
    right_deg: float
    left_dps: float
    right_dps: float


class LoadReading(NamedTuple):
    left_n: float
    right_n: float


class Sample(NamedTuple):
    """One sample of a source: what ``sensor_bridge`` publishes for it.

    ``stamp_ns`` is the time of measurement: a recording's own time since its first
    sample for a recorded source, the source's clock for a device.  Angles are
    ``None`` for a source without encoders (its rates are then NaN), loads ``None``
    for one without insoles; ``mode`` is the ground truth (a ``Mode`` value) where
    the source carries labels.
    """

    stamp_ns: int
    left_deg: float | None
    right_deg: float | None
    left_dps: float
    right_dps: float
    left_n: float | None
    right_n: float | None
    mode: int | None = None


class Source(ABC):
    """``open()``, ``read()`` one sample, ``close()``; ``with source:`` opens and closes it.

    ``recorded`` sources (sim, replay) are finite: ``read()`` returns ``None`` after
    the last sample, and the caller paces them by their stamps.  Device sources are
    polled by the caller at its rate and stamp each sample with their clock.
    """

    recorded = False

    def __init__(self) -> None:
        self._open = False

    @property
    def is_open(self) -> bool:
        return self._open

    def open(self) -> None:  # noqa: A003 - the interface is open/read/close
        """Open the device or load the recording; :class:`DriverError` if it is not there."""
        self._open = True

    @abstractmethod
    def read(self) -> Sample | None:
        """The next sample (``None``: a recording ended); :class:`DriverError` when a device fails."""

    def close(self) -> None:
        """Release the device; closing a closed source does nothing."""
        self._open = False

    def __enter__(self) -> Source:
        self.open()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class DeviceSource(Source):
    """A device polled on demand: ``open()`` connects (:meth:`connect`), :meth:`read` stamps with
    ``clock()`` just before it polls (:meth:`poll`), ``close()`` lets go (:meth:`disconnect`)."""

    name = "device"

    def __init__(self, config: Any, clock: Clock) -> None:
        super().__init__()
        self.config, self.clock = config, clock
        self.device: Any = None

    @property
    def is_open(self) -> bool:
        return self.device is not None

    def open(self) -> None:  # noqa: A003 - the interface is open/read/close
        if self.device is None:
            self.device = self.connect()

    def read(self) -> Sample:
        return self.sample(self.clock())

    def sample(self, stamp_ns: int) -> Sample:
        """Poll the device now; the sample carries ``stamp_ns``."""
        if self.device is None:
            raise DriverError(f"{self.name}: not open")
        return self.poll(self.device, stamp_ns)

    def close(self) -> None:
        device, self.device = self.device, None
        if device is not None:
            self.disconnect(device)

    @abstractmethod
    def connect(self) -> Any:
        """Open the device and check that it answers; :class:`DriverError` if it does not."""

    @abstractmethod
    def poll(self, device: Any, stamp_ns: int) -> Sample:
        """One sample from the open ``device``."""

    def disconnect(self, device: Any) -> None:
        """Release ``device`` (nothing to do by default)."""


class Combined(Source):
    """The hip motors and the insoles as one source (``can+iio``: the exoskeleton).

    ``open()`` opens the parts not yet open (a failed part is retried alone);
    a failed read closes both, as the bridge always did.  One stamp per sample,
    read just before the motors are polled.
    """

    def __init__(self, joints: DeviceSource, loads: DeviceSource, clock: Clock) -> None:
        super().__init__()
        self.joints, self.loads, self.clock = joints, loads, clock

    @property
    def is_open(self) -> bool:
        return self.joints.is_open and self.loads.is_open

    def open(self) -> None:  # noqa: A003 - the interface is open/read/close
        for part in (self.joints, self.loads):
            if not part.is_open:
                part.open()

    def read(self) -> Sample:
        ns = self.clock()
        j = self.joints.sample(ns)
        ld = self.loads.sample(ns)
        return Sample(ns, j.left_deg, j.right_deg, j.left_dps, j.right_dps, ld.left_n, ld.right_n)

    def close(self) -> None:
        self.joints.close()
        self.loads.close()


def pair(name: str, value: Any, kind: type = float) -> tuple:
    """``value`` as a (left, right) tuple of ``kind``; :class:`DriverConfigError` naming ``name`` otherwise.

    ``int`` accepts integral numbers only; ``float`` accepts ints and finite floats; bools are refused.
    """
    try:
        items = list(value)
    except TypeError:
        items = None
    if items is None or len(items) != 2:
        raise DriverConfigError(f"{name}: {shown(value)}; need two values (left, right)")
    out = []
    for v in items:
        ok = isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
        if kind is int:
            ok = ok and float(v).is_integer()
        if not ok:
            raise DriverConfigError(f"{name}: {list(items)}; need two {'integers' if kind is int else 'numbers'} "
                                    "(left, right)")
        out.append(kind(v))
    return tuple(out)


def shown(value: Any) -> str:
    """A parameter value as the message shows it: a sequence as a list, anything else as its repr."""
    if isinstance(value, (str, bytes)):
        return repr(value)
    try:
        return str(list(value))
    except TypeError:
        return repr(value)


def positive(name: str, value: Any) -> float:
    """``value`` as a finite float > 0, or :class:`DriverConfigError`."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
        raise DriverConfigError(f"{name}: {value!r}; must be a number > 0")
    return float(value)


def numbers(name: str, value: Sequence[Any]) -> tuple[float, ...]:
    """``value`` as a tuple of finite floats, or :class:`DriverConfigError`."""
    try:
        items = list(value)
    except TypeError:
        raise DriverConfigError(f"{name}: {value!r}; need a list of numbers") from None
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in items):
        raise DriverConfigError(f"{name}: {items}; need finite numbers")
    return tuple(float(v) for v in items)
