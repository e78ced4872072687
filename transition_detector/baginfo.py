"""``transition-detector bag-info BAG``: what ``ros2 bag info`` tells, without ROS, plus stamp gaps.

A bag is a rosbag2 directory, the recorder's folder of parts, or one ``.mcap`` file (as for
:func:`transition_detector.bagio.read_bag`).  Every message is read with the same tolerant reader as
``evaluate`` (CRCs checked, a damaged region skipped and named), so the counts are what a replay sees.
Per topic: its type, message count, rate, and for messages with a header stamp the sample period (the
median step between consecutive stamps), the largest step, the number of steps longer than two periods
(``gaps``) and of stamps that do not increase.  Topics without a header (``std_msgs/String``,
``lifecycle_msgs/TransitionEvent``) get their rate from the receive times and no gap figures.

A damaged bag (a file cut short, a skipped region, undecodable messages, fewer messages than its
``metadata.yaml`` lists) is still described as far as it reads; :attr:`BagInfo.problems` says what is
wrong and the command exits 2 after printing it.
"""

from __future__ import annotations

import math
from array import array
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import yaml

from .bagio import BagContents, _File, _mcap_files
from .errors import RecordingError

__all__ = ["TopicInfo", "BagInfo", "bag_info", "format_bag_info"]

#: a step between stamps longer than this many sample periods is a gap
GAP_PERIODS = 2.0


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag (times in integer ns; ``None`` where a figure does not apply)."""

    name: str
    type_name: str                # e.g. sensor_msgs/msg/JointState
    count: int
    rate_hz: float | None         # (count - 1) / span of the stamps (or receive times without a header)
    stamped: bool                 # the messages carry a header stamp
    period_ns: int | None = None  # median step between consecutive stamps
    largest_gap_ns: int | None = None
    gaps: int = 0                 # steps longer than GAP_PERIODS periods
    not_increasing: int = 0       # stamps equal to or before the previous one
    listed: int | None = None     # the count metadata.yaml gives


@dataclass(frozen=True)
class BagInfo:
    path: Path
    files: tuple[tuple[Path, int], ...]  # (mcap file, bytes)
    storage: str
    distro: str
    start_ns: int | None                 # receive (log) times of the first and last message
    end_ns: int | None
    messages: int
    topics: tuple[TopicInfo, ...]
    problems: tuple[str, ...] = ()       # why the bag counts as damaged (empty: it is not)
    notes: tuple[str, ...] = ()          # worth knowing, not damage

    @property
    def duration_s(self) -> float:
        return 0.0 if self.start_ns is None else (self.end_ns - self.start_ns) * 1e-9


@dataclass
class _Acc:
    """Running figures of one topic while the bag is read."""

    type_name: str = ""
    count: int = 0
    first: int | None = None
    last: int | None = None
    stamped: bool = False
    steps: array = field(default_factory=lambda: array("q"))
    not_increasing: int = 0

    def add(self, t_ns: int, stamped: bool) -> None:
        self.count += 1
        if self.count == 1:
            self.first, self.stamped = t_ns, stamped
        elif t_ns <= self.last:
            self.not_increasing += 1
        else:
            self.steps.append(t_ns - self.last)
        if self.last is None or t_ns > self.last:
            self.last = t_ns

    def info(self, name: str, listed: int | None) -> TopicInfo:
        rate = (self.count - 1) / ((self.last - self.first) * 1e-9) if self.count > 1 and self.last > self.first \
            else None
        if not self.stamped or not len(self.steps):
            return TopicInfo(name, self.type_name, self.count, rate, self.stamped, listed=listed,
                             not_increasing=self.not_increasing if self.stamped else 0)
        steps = np.frombuffer(self.steps, dtype=np.int64)
        period = int(np.median(steps))
        return TopicInfo(name, self.type_name, self.count, rate, True, period, int(steps.max()),
                         int(np.count_nonzero(steps > GAP_PERIODS * period)), self.not_increasing, listed)


def _stamp_ns(msg) -> int | None:
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None:
        return None
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _read_file(path: Path, contents: BagContents, accs: dict[str, _Acc], span: list) -> None:
    """Every readable message of one .mcap file into ``accs``; the types from its schemas."""
    f = _File(path, contents)
    for topic, log_ns, msg in f.read():
        stamp = _stamp_ns(msg)
        statuses = getattr(msg, "status", None)
        if stamp is not None and isinstance(statuses, list):
            # /diagnostics interleaves several publishers: the topic's rate from receive times, the stamp
            # figures per status name (one row each, e.g. "/diagnostics [transition_detector: detector]")
            for st in statuses:
                sub = accs.setdefault(f"{topic} [{st.name}]", _Acc(type_name="  DiagnosticStatus"))
                sub.add(stamp, True)
            stamp = None
        accs.setdefault(topic, _Acc()).add(log_ns if stamp is None else stamp, stamp is not None)
        span[2] += 1
        span[0] = log_ns if span[0] is None else min(span[0], log_ns)
        span[1] = log_ns if span[1] is None else max(span[1], log_ns)
    channels = {**f.summary_channels, **f.pending_channels}
    schemas = {**f.summary_schemas, **f.schemas}
    for topic, _enc, sid in channels.values():
        acc = accs.setdefault(topic, _Acc())
        if not acc.type_name and sid in schemas:
            acc.type_name = schemas[sid].name


def listed_metadata(files: list[Path]) -> tuple[dict, list[str], int]:
    """From each part's metadata.yaml: topic -> (type, count), storage ids and distros, parts without one."""
    listed: dict[str, list] = {}
    ids: list[str] = []
    missing = 0
    for d in sorted({f.parent for f in files}):
        meta = d / "metadata.yaml"
        if not meta.is_file():
            missing += 1
            continue
        try:
            info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
            ids.append(f"{info.get('storage_identifier', '?')}|{info.get('ros_distro', '?')}")
            for t in info.get("topics_with_message_count") or []:
                md = t["topic_metadata"]
                entry = listed.setdefault(md["name"], [md.get("type", ""), 0])
                entry[1] += int(t.get("message_count", 0))
        except (yaml.YAMLError, KeyError, TypeError, ValueError) as err:
            raise RecordingError(f"{meta}: not a rosbag2 metadata file ({type(err).__name__}: {err})") from None
    return listed, ids, missing


def bag_info(path: str | Path) -> BagInfo:
    """Describe the bag at ``path``; raises :class:`RecordingError` if it is missing or holds no MCAP data."""
    p = Path(path)
    if not p.exists():
        raise RecordingError(f"{p}: no such bag")
    if p.is_dir() and not (p / "recording.yaml").is_file() and not any(p.glob("*.mcap")) \
            and not any(q.is_dir() and any(q.glob("*.mcap")) for q in p.iterdir()):
        raise RecordingError(f"{p}: not a bag (no .mcap file in it or in a part folder)")
    files = _mcap_files(p)
    contents = BagContents(path=p)
    accs: dict[str, _Acc] = {}
    span: list = [None, None, 0]  # first and last receive time, messages
    for f in files:
        _read_file(f, contents, accs, span)
    listed, ids, missing = listed_metadata(files)
    for name, (typ, _n) in listed.items():
        acc = accs.setdefault(name, _Acc())
        acc.type_name = acc.type_name or typ
    topics = tuple(accs[n].info(n, listed[n][1] if n in listed else None) for n in sorted(accs))
    problems = [f"{name}: file cut short (no footer)" for name in contents.truncated]
    problems += contents.skipped
    problems += [f"{t}: {n} messages did not decode" for t, n in sorted(contents.bad_messages.items())]
    short = [f"{t.name} {t.count} of {t.listed}" for t in topics if t.listed is not None and t.count < t.listed]
    if short:
        problems.append("fewer messages than metadata.yaml lists: " + ", ".join(short))
    notes = []
    if missing:
        notes.append(f"{missing} of {len({f.parent for f in files})} part(s) without metadata.yaml (the recorder "
                     f"writes it at close: stopped by kill -9?); counts are from the .mcap data")
    storage, distro = (ids[0].split("|") if len(set(ids)) == 1 else ("mcap", "?")) if ids else ("mcap", "?")
    return BagInfo(p, tuple((f, f.stat().st_size) for f in files), storage, distro, span[0], span[1],
                   span[2], topics, tuple(problems), tuple(notes))


def _size(n: int) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return str(n)


def _when(ns: int | None) -> str:
    if ns is None:
        return "-"
    t = datetime.fromtimestamp(ns // 1_000_000_000, timezone.utc)
    return f"{t:%b %d %Y %H:%M:%S}.{ns % 1_000_000_000 // 1_000_000:03d} UTC ({ns // 1_000_000_000}." \
           f"{ns % 1_000_000_000:09d})"


def _ms(ns: int | None) -> str:
    return "-" if ns is None else f"{ns * 1e-6:.3f}"


def _topic_rows(topics: tuple[TopicInfo, ...]) -> list[str]:
    head = ("topic", "type", "count", "rate Hz", "period ms", "largest gap ms", f"gaps >{GAP_PERIODS:g}T",
            "not increasing")
    rows = [head]
    for t in topics:
        count = f"{t.count}" if t.listed is None or t.listed == t.count else f"{t.count} of {t.listed}"
        rate = "-" if t.rate_hz is None or not math.isfinite(t.rate_hz) else f"{t.rate_hz:.1f}"
        stamped = t.stamped and t.period_ns is not None
        name = "  " + t.name[t.name.index(" [") + 1:] if " [" in t.name else t.name
        rows.append((name, t.type_name or "?", count, rate, _ms(t.period_ns), _ms(t.largest_gap_ns),
                     str(t.gaps) if stamped else "-", str(t.not_increasing) if t.stamped else "-"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    return ["  " + "  ".join(c.ljust(w) if i < 2 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths)))
            for r in rows]


def format_bag_info(info: BagInfo) -> str:
    """The report ``bag-info`` prints (``ros2 bag info``'s fields first, then a table per topic)."""
    lines = [f"Bag:               {info.path}",
             f"Files:             {', '.join(f'{f} ({_size(n)})' for f, n in info.files)}",
             f"Bag size:          {_size(sum(n for _, n in info.files))}",
             f"Storage id:        {info.storage}",
             f"ROS distro:        {info.distro}",
             f"Duration:          {info.duration_s:.3f} s",
             f"Start:             {_when(info.start_ns)}",
             f"End:               {_when(info.end_ns)}",
             f"Messages:          {info.messages}",
             "Topic information:"]
    lines += _topic_rows(info.topics)
    lines.append(f"  (period: median step between header stamps; gaps: steps longer than {GAP_PERIODS:g} periods; "
                 f"rate of topics without a header from receive times)")
    lines += [f"Note: {n}" for n in info.notes]
    if info.problems:
        lines.append(f"DAMAGED ({len(info.problems)} problem(s); the figures above are what reads):")
        lines += [f"  {p}" for p in info.problems]
    return "\n".join(lines)
