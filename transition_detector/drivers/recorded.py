"""Recorded sources: the synthetic eWalk (``sim``) and a recording file (``replay``).

Both are finite and carry their own time: sample ``i``'s stamp is
``round((t_i - t_0) * 1e9)`` ns after the first sample, and the caller paces the
samples by it (``speed`` times real time).  Angular rates are the recording's
``numpy.gradient`` over its own stamps (0 for a one-sample recording); ``mode``
is its ground truth where it has one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..recording import Recording
from .base import DriverConfigError, Sample, Source

__all__ = ["SimConfig", "ReplayConfig", "RecordingSource", "SimSource", "ReplaySource"]


@dataclass(frozen=True)
class SimConfig:
    """The synthetic eWalk: ``course`` (``"stand:2,walk:6,stairs_up:8"``), noise ``seed``, ``rate_hz``."""

    course: str
    seed: int = 7
    rate_hz: float = 200.0

    def __post_init__(self) -> None:
        from ..synth import parse_course

        try:
            parse_course(self.course)
        except ConfigError as err:
            raise DriverConfigError(f"course: {err}") from None
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**31:
            raise DriverConfigError(f"seed: {self.seed!r}; must be an integer in 0..{2**31 - 1}")
        if isinstance(self.rate_hz, bool) or not isinstance(self.rate_hz, (int, float)) or \
                not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise DriverConfigError(f"rate_hz: {self.rate_hz!r}; must be a number > 0")
        object.__setattr__(self, "rate_hz", float(self.rate_hz))


@dataclass(frozen=True)
class ReplayConfig:
    """A recording CSV, a rosbag2 folder (or the recorder's split set) or a Camargo trial."""

    path: Path

    def __post_init__(self) -> None:
        if not str(self.path):
            raise DriverConfigError("replay_file: empty; driver replay needs a recording CSV or rosbag2 folder")
        path = Path(self.path)
        if not path.exists():
            raise DriverConfigError(f"replay_file: {path}: no such file or directory")
        object.__setattr__(self, "path", path)


class RecordingSource(Source):
    """A :class:`~transition_detector.recording.Recording` played sample by sample."""

    recorded = True

    def __init__(self) -> None:
        super().__init__()
        self.recording: Recording | None = None
        self._i = 0
        self._n = 0

    def load(self) -> Recording:
        raise NotImplementedError

    def open(self) -> None:  # noqa: A003 - the interface is open/read/close
        rec = self.load()
        t = rec.t_s - rec.t_s[0]
        vel = [np.gradient(a, rec.t_s) if len(a) > 1 else np.zeros(len(a))
               for a in (rec.thigh_left_deg, rec.thigh_right_deg)]
        cols = (rec.thigh_left_deg, rec.thigh_right_deg, vel[0], vel[1], rec.load_left_n, rec.load_right_n)
        self._cols = [c.tolist() for c in cols]
        self._ns = [int(round(x * 1e9)) for x in t.tolist()]
        self._mode = rec.mode.tolist() if rec.mode is not None else None
        self.recording, self._i, self._n = rec, 0, len(rec)
        super().open()

    def read(self) -> Sample | None:
        i = self._i
        if i >= self._n:
            return None
        self._i = i + 1
        c = self._cols
        return Sample(self._ns[i], c[0][i], c[1][i], c[2][i], c[3][i], c[4][i], c[5][i],
                      self._mode[i] if self._mode is not None else None)

    def close(self) -> None:
        self._i = self._n
        super().close()


class SimSource(RecordingSource):
    """``sim``: the synthetic eWalk walking the course of a :class:`SimConfig`."""

    def __init__(self, config: SimConfig) -> None:
        super().__init__()
        self.config = config

    def load(self) -> Recording:
        from ..synth import Subject, simulate

        c = self.config
        return simulate(c.course, Subject(name="sim", rate_hz=c.rate_hz), seed=c.seed, name=f"sim-seed{c.seed}")


class ReplaySource(RecordingSource):
    """``replay``: the file of a :class:`ReplayConfig`."""

    def __init__(self, config: ReplayConfig) -> None:
        super().__init__()
        self.config = config

    def load(self) -> Recording:
        from ..sources import load_input

        return load_input(self.config.path)
