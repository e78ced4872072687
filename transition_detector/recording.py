"""Labelled recordings: the in-memory form and the CSV file format.

CSV format (one header row, comma separated, ``.`` decimal point)::

    time_s,thigh_left_deg,thigh_right_deg,load_left_n,load_right_n,mode
    0.000,4.98,5.12,351.2,348.7,walk

* ``time_s`` strictly increasing seconds; angles in degrees, flexion positive;
  loads in newtons (a source with no load cells may write contact as 0 or a
  body-weight load);
* ``mode`` is optional: ``sit walk stair_ascent stair_descent`` (the observer's
  ground truth);
* extra columns are ignored; lines starting with ``#`` are comments.
"""

from __future__ import annotations

import io
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, NamedTuple, Sequence

import numpy as np

from ._atomic import atomic_write
from .errors import RecordingError
from .modes import Mode

__all__ = ["Recording", "LabelChange", "read_csv", "iter_csv", "write_csv", "COLUMNS", "label_changes"]

COLUMNS = ("time_s", "thigh_left_deg", "thigh_right_deg", "load_left_n", "load_right_n")
MODE_COLUMN = "mode"


class LabelChange(NamedTuple):
    """A labelled transition: the ground truth changes at ``t_s``."""

    t_s: float
    source: Mode
    target: Mode

    @property
    def name(self) -> str:
        return f"{self.source.label}_to_{self.target.label}"


@dataclass
class Recording:
    """Time series of one trial, both legs, with optional per-sample labels."""

    t_s: np.ndarray
    thigh_left_deg: np.ndarray
    thigh_right_deg: np.ndarray
    load_left_n: np.ndarray
    load_right_n: np.ndarray
    mode: np.ndarray | None = None  # int8 Mode values, or None if unlabelled
    name: str = "recording"
    subject: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.t_s)
        for attr in COLUMNS[1:]:
            if len(getattr(self, attr)) != n:
                raise RecordingError(f"{self.name}: column {attr} has {len(getattr(self, attr))} rows, time_s has {n}")
        if self.mode is not None and len(self.mode) != n:
            raise RecordingError(f"{self.name}: mode has {len(self.mode)} rows, time_s has {n}")

    def __len__(self) -> int:
        return len(self.t_s)

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0]) if len(self.t_s) > 1 else 0.0

    @property
    def rate_hz(self) -> float:
        return (len(self.t_s) - 1) / self.duration_s if self.duration_s > 0 else math.nan

    def rows(self) -> Iterator[tuple[float, float, float, float, float]]:
        """The samples as plain Python floats, ready for ``Detector.update``."""
        return zip(
            self.t_s.tolist(),
            self.thigh_left_deg.tolist(),
            self.thigh_right_deg.tolist(),
            self.load_left_n.tolist(),
            self.load_right_n.tolist(),
        )

    def changes(self) -> list[LabelChange]:
        """The labelled transitions (empty when unlabelled)."""
        return label_changes(self.t_s, self.mode)


def label_changes(t_s: Sequence[float], mode: np.ndarray | None) -> list[LabelChange]:
    if mode is None or len(mode) < 2:
        return []
    m = np.asarray(mode)
    idx = np.flatnonzero(m[1:] != m[:-1]) + 1
    return [LabelChange(float(t_s[i]), Mode(int(m[i - 1])), Mode(int(m[i]))) for i in idx]


def read_csv(path: str | os.PathLike, subject: str | None = None) -> Recording:
    """Read a recording CSV; malformed input raises :class:`RecordingError`
    naming the file, line and column."""
    p = Path(path)
    data: list[list] = [[] for _ in range(6)]
    appends = [d.append for d in data]
    for row in iter_csv(p):
        for put, v in zip(appends, row):
            put(v)
    arrays = [np.asarray(d, dtype=float) for d in data[:5]]
    labelled = data[5][0] is not None
    return Recording(
        *arrays,
        mode=np.asarray(data[5], dtype=np.int8) if labelled else None,
        name=p.stem,
        subject=subject if subject is not None else p.stem,
    )


def iter_csv(path: str | os.PathLike) -> Iterator[tuple[float, float, float, float, float, int | None]]:
    """The samples of a recording CSV one at a time, nothing kept: ``(time_s, thigh_left_deg,
    thigh_right_deg, load_left_n, load_right_n, mode)`` (``mode`` an int ``Mode`` value, None without a
    mode column).  The checks and errors of :func:`read_csv` (which reads through this), each raised when
    its line is reached; "no data rows" at the end."""
    p = Path(path)
    try:
        fh = p.open(newline="")
    except OSError as err:
        raise RecordingError(f"{p}: cannot open: {err.strerror}") from err
    n = 0
    with fh:
        reader = _numbered_rows(fh)
        cols, mcol, width = _read_header(p, reader)
        for row in _samples(p, reader, cols, mcol, width):
            n += 1
            yield row
    if not n:
        raise RecordingError(f"{p}: no data rows after the header")


def _read_header(p: Path, reader) -> tuple[list[int], int | None, int]:
    """(field index of each of ``COLUMNS``, of the mode column or None, number of fields)."""
    try:
        header_line, header = next(reader)
    except StopIteration:
        raise RecordingError(f"{p}: line 1: empty file, expected header {','.join(COLUMNS)}[,mode]") from None
    header = [h.strip() for h in header]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise RecordingError(
            f"{p}: line {header_line}: header lacks column {missing[0]!r}; need {','.join(COLUMNS)}[,mode]"
        )
    cols = [header.index(c) for c in COLUMNS]
    mcol = header.index(MODE_COLUMN) if MODE_COLUMN in header else None
    return cols, mcol, len(header)


def _samples(p: Path, reader, cols: list[int], mcol: int | None,
             width: int) -> Iterator[tuple[float, float, float, float, float, int | None]]:
    """The data rows: the values of ``COLUMNS`` and the mode label (None without a mode column);
    blank rows are skipped, time must strictly increase."""
    labels = {m.label: int(m) for m in Mode}
    prev_t = -math.inf
    for lineno, row in reader:
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) < width:
            raise RecordingError(f"{p}: line {lineno}: {len(row)} fields, header has {width}")
        t, a, b, c, d = _parse_numbers(p, lineno, row, cols)
        if not t > prev_t:
            raise RecordingError(
                f"{p}: line {lineno}, column {cols[0] + 1} (time_s): {t} does not increase (previous {prev_t})"
            )
        prev_t = t
        yield t, a, b, c, d, (_parse_mode(p, lineno, row, mcol, labels) if mcol is not None else None)


def _parse_numbers(p: Path, lineno: int, row: list[str], cols: list[int]) -> list[float]:
    """The numbers in fields ``cols`` of one row, in ``COLUMNS`` order: time finite; a sensor cell may be empty or
    ``nan`` (missing, NaN), never another non-number or an infinity."""
    values = []
    for ci, name in zip(cols, COLUMNS):
        cell = row[ci].strip()
        if name != "time_s" and (cell == "" or cell.lower() == "nan"):
            values.append(math.nan)  # a sensor reading missing from this sample: the detector drops the sample
            continue
        try:
            v = float(cell)
        except ValueError:
            raise RecordingError(f"{p}: line {lineno}, column {ci + 1} ({name}): {cell!r} is not a number") from None
        if not math.isfinite(v):
            raise RecordingError(f"{p}: line {lineno}, column {ci + 1} ({name}): {cell!r} is not finite")
        values.append(v)
    return values


def _parse_mode(p: Path, lineno: int, row: list[str], mcol: int, labels: dict[str, int]) -> int:
    """The ``Mode`` value of one row's mode field (case-insensitive label)."""
    label = row[mcol].strip().lower()
    if label not in labels:
        raise RecordingError(
            f"{p}: line {lineno}, column {mcol + 1} (mode): {row[mcol]!r}; allowed: {' '.join(labels)}"
        )
    return labels[label]


def _numbered_rows(fh) -> Iterator[tuple[int, list[str]]]:
    """(line number, fields) of each non-comment line; the format has no quoting."""
    for i, line in enumerate(fh, start=1):
        if line.lstrip().startswith("#"):
            continue
        yield i, line.rstrip("\r\n").split(",")


def write_csv(rec: Recording, path: str | os.PathLike) -> Path:
    """Write atomically: a temporary file renamed into place when complete,
    so an interrupted write never leaves a file that looks whole."""
    p = Path(path)
    buf = io.StringIO()
    header = list(COLUMNS) + ([MODE_COLUMN] if rec.mode is not None else [])
    buf.write(",".join(header) + "\n")
    labels = [m.label for m in Mode]
    cols = [rec.t_s, rec.thigh_left_deg, rec.thigh_right_deg, rec.load_left_n, rec.load_right_n]
    for i in range(len(rec)):
        fields = [f"{rec.t_s[i]:.6f}"] + [f"{c[i]:.4f}" for c in cols[1:]]
        if rec.mode is not None:
            fields.append(labels[int(rec.mode[i])])
        buf.write(",".join(fields) + "\n")
    atomic_write(p, buf.getvalue())
    return p
