"""Reading and writing the package's rosbag2 MCAP recordings without ROS
(``mcap-ros2-support`` decodes, ``rosbags`` writes).

A recording is either one rosbag2 directory (``metadata.yaml`` + ``*.mcap``)
or a split set: a folder of such directories written by one run of the
recorder (``part_0000/``, ``part_0001/``, ... plus ``recording.yaml``), read as
one.  ``metadata.yaml`` is not needed for reading.

Reading never gives up on a damaged file and never raises anything but
:class:`~transition_detector.errors.RecordingError` (for a file that is no MCAP
at all).  Each ``.mcap`` file is read record by record:

* a file cut short (``kill -9``, a full disk) yields every chunk before the
  cut; ``BagContents.truncated`` names it;
* a chunk whose CRC does not match (the recorder writes CRCs; files without
  them are read unchecked), that does not decompress or whose records do not
  parse is skipped; bytes that are no record are skipped up to the next chunk
  whose header is consistent; a message that does not decode is counted per
  topic in ``BagContents.bad_messages``;
* every skipped region is one line in ``BagContents.skipped`` (file, byte
  offset, what), carried into ``Recording.meta["skipped"]``;
* what is read but cannot be used is counted too (``BagContents.bad_joint_msgs``,
  ``unknown_labels``; the samples pairing drops): every count is in the
  Recording's ``meta`` (:func:`bag_to_recording`) and :attr:`BagStream.meta`
  alike, and ``evaluate`` reports them per bag.

Writing (:class:`BagWriter`, the recorder's): rosbags' writer with chunk CRCs,
schemas and channels in a chunk of their own, and a footer after every chunk,
so between chunks the file on disk is a complete MCAP that the ``mcap``
package's standard reader also reads (after ``kill -9`` too).

Turning a bag into a :class:`~transition_detector.recording.Recording` applies
the detector node's own pairing rule (:mod:`transition_detector.pairing`): each
joint-state sample takes, per foot, the latest load stamped at or before it; a
sample with a missing load, or one older than ``load_max_age_s``, is skipped.
The recording's ``t_s`` counts from its first sample (for plots and scores);
``meta["stamps_ns"]`` keeps the stamps, on which
:func:`~transition_detector.evaluation.replay` runs the detector in the node's
time base (:func:`~transition_detector.pairing.stamp_s`).
Ground-truth labels (``std_msgs/String`` has no stamp) take effect at the first
joint-state sample the recorder logged after the label message.
"""

from __future__ import annotations

import heapq
import math
import os
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from msg_bridge.contract import (DIAGNOSTICS_TOPIC, JOINT_NAMES, JOINT_TOPIC, LOAD_TOPICS, MODE_TOPIC,
                                 TRANSITION_TOPIC, TRUTH_TOPIC)
from msg_bridge.decode import joint_state_to_thighs, transition_event_fields, transition_name_labels, wrench_to_load

from .errors import RecordingError
from .modes import Mode
from .pairing import LOAD_MAX_AGE_S, pair_loads, stamp_s
from .recording import Recording

__all__ = ["BagContents", "BagWriter", "read_bag", "bag_to_recording", "is_bag", "LiveTransition", "compare_live",
           "compare_stamps", "live_detections", "BagStream", "NotStreamable",
           "JOINT_TOPIC", "LOAD_TOPICS", "TRUTH_TOPIC", "MODE_TOPIC", "TRANSITION_TOPIC", "DIAGNOSTICS_TOPIC"]


@dataclass
class LiveTransition:
    stamp_ns: int  # stamp of the sensor sample that caused it
    name: str      # e.g. walk_to_stair_ascent
    log_ns: int    # when the recorder received it


@dataclass
class BagContents:
    path: Path
    joint_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    joint_log_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    thigh_deg: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    load_ns: tuple = (np.zeros(0, np.int64), np.zeros(0, np.int64))
    load_n: tuple = (np.zeros(0), np.zeros(0))
    truth: list[tuple[int, Mode]] = field(default_factory=list)   # (log ns, mode)
    live_modes: list[tuple[int, Mode]] = field(default_factory=list)
    live_transitions: list[LiveTransition] = field(default_factory=list)
    topics: dict[str, int] = field(default_factory=dict)
    truncated: list[str] = field(default_factory=list)   # files without their footer (cut short)
    skipped: list[str] = field(default_factory=list)     # one line per unreadable region
    bad_messages: dict[str, int] = field(default_factory=dict)  # topic -> messages that did not decode
    chunks_read: int = 0
    bad_joint_msgs: int = 0     # joint-state messages without the two hip joints
    unknown_labels: int = 0     # ground-truth labels that name no mode (ignored)

    def count_bad(self, topic: str) -> None:
        """One more message of ``topic`` that did not decode (kept in :attr:`bad_messages`)."""
        self.bad_messages[topic] = self.bad_messages.get(topic, 0) + 1


def is_bag(p: Path) -> bool:
    return p.is_dir() and ((p / "metadata.yaml").is_file() or (p / "recording.yaml").is_file()
                           or any(p.glob("*.mcap"))) or p.suffix == ".mcap"


def _mcap_files(p: Path) -> list[Path]:
    if p.suffix == ".mcap":
        return [p]
    if (p / "recording.yaml").is_file() or not any(p.glob("*.mcap")):
        parts = sorted(q for q in p.iterdir() if q.is_dir() and any(q.glob("*.mcap")))
        files = [f for q in parts for f in sorted(q.glob("*.mcap"))]
    else:
        files = sorted(p.glob("*.mcap"))
    if not files:
        raise RecordingError(f"{p}: no .mcap file in this bag")
    return files


_MAGIC = b"\x89MCAP0\r\n"
# op codes (MCAP spec)
_HEADER, _FOOTER, _SCHEMA, _CHANNEL, _MESSAGE, _CHUNK, _DATA_END = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x0F
_KNOWN_OPS = frozenset(range(0x01, 0x10))
_MAX_CHUNK = 1 << 31  # larger uncompressed sizes are taken as corruption, never allocated
_RELEASE_BYTES = 16 << 20  # read pages of the map handed back this often


class _Cut(Exception):
    """A record runs past the end of its buffer."""


def _u16(b, o):
    return int.from_bytes(b[o:o + 2], "little")


def _u32(b, o):
    return int.from_bytes(b[o:o + 4], "little")


def _u64(b, o):
    return int.from_bytes(b[o:o + 8], "little")


def _str(b, o, end):
    n = _u32(b, o)
    if o + 4 + n > end:
        raise _Cut
    return bytes(b[o + 4:o + 4 + n]).decode("utf-8"), o + 4 + n


class _File:
    """One .mcap file read record by record, tolerant of cuts and corruption:
    every complete chunk whose CRC matches is read; a cut-off end, a chunk that
    fails its CRC or does not decompress, and bytes that are no record are
    skipped and reported (one line each in ``skipped``)."""

    def __init__(self, path: Path, out: "BagContents") -> None:
        self.path, self.out = path, out
        self.schemas: dict[int, object] = {}
        self.channels: dict[int, tuple[str, object]] = {}
        self.pending_channels: dict[int, tuple[str, str, int]] = {}
        # the summary's copies (no CRC): used only for what the data section lacks
        self.summary_schemas: dict[int, object] = {}
        self.summary_channels: dict[int, tuple[str, str, int]] = {}
        self.in_summary = False
        from mcap_ros2.decoder import DecoderFactory

        self.factory = DecoderFactory()

    def skip(self, offset: int, what: str) -> None:
        self.out.skipped.append(f"{self.path.name}: byte {offset}: {what}")

    # -- records ---------------------------------------------------------------
    def schema(self, b, o, end) -> None:
        from mcap.records import Schema

        sid = _u16(b, o)
        name, o = _str(b, o + 2, end)
        enc, o = _str(b, o, end)
        n = _u32(b, o)
        if o + 4 + n > end:
            raise _Cut
        rec = Schema(id=sid, data=bytes(b[o + 4:o + 4 + n]), encoding=enc, name=name)
        (self.summary_schemas if self.in_summary else self.schemas).setdefault(sid, rec)

    def channel(self, b, o, end) -> None:
        cid, sid = _u16(b, o), _u16(b, o + 2)
        topic, o = _str(b, o + 4, end)
        enc, o = _str(b, o, end)
        if self.in_summary:
            self.summary_channels.setdefault(cid, (topic, enc, sid))
        elif cid not in self.channels:
            self.pending_channels[cid] = (topic, enc, sid)

    def decoder(self, cid: int):
        ch = self.channels.get(cid)
        if ch is not None:
            return ch
        if cid in self.pending_channels:
            topic, enc, sid = self.pending_channels[cid]
        elif cid in self.summary_channels:
            topic, enc, sid = self.summary_channels[cid]
        else:
            return None, None
        schema = self.schemas.get(sid) or self.summary_schemas.get(sid)
        import contextlib
        import io

        try:
            with contextlib.redirect_stderr(io.StringIO()):  # the msg parser prints on bad definitions
                dec = self.factory.decoder_for(enc, schema)
        except Exception:  # noqa: BLE001 - a corrupt schema: the channel's messages are skipped and counted
            dec = None
        self.channels[cid] = (topic, dec)
        return topic, dec

    def message(self, b, o, end):
        if end - o < 22:
            raise _Cut
        topic, dec = self.decoder(_u16(b, o))
        if topic is None:
            self.out.count_bad("<unknown channel>")
            return None
        if dec is None:
            self.out.count_bad(topic)
            return None
        try:
            msg = dec(bytes(b[o + 22:end]))
        except Exception:  # noqa: BLE001 - undecodable bytes (a bag without CRCs): counted, never raised
            self.out.count_bad(topic)
            return None
        return topic, _u64(b, o + 6), msg

    def records(self, b, start: int, end: int, top: bool):
        """Yield decoded messages of the records in ``b[start:end]``; raises ``_Cut``
        where a record does not parse.  At the top level ``self.pos`` is the record
        being read, ``self.safe`` the end of the last good chunk and ``self.stop``
        the data end once reached."""
        o = start
        while o < end:
            if top:
                self.pos = o
            if end - o < 9:
                raise _Cut
            op, n = b[o], _u64(b, o + 1)
            body, nxt = o + 9, o + 9 + n
            if op not in _KNOWN_OPS or nxt > end:
                raise _Cut
            if op == _MESSAGE:
                m = self.message(b, body, nxt)
                if m is not None:
                    yield m
            elif op == _SCHEMA:
                self.schema(b, body, nxt)
            elif op == _CHANNEL:
                self.channel(b, body, nxt)
            elif op == _CHUNK and top:
                if not self._chunk_plausible(b, o, end):
                    raise _Cut
                yield from self.chunk(b, o, body, nxt)
                self.safe = nxt
                self._release(nxt)
            elif op in (_DATA_END, _FOOTER) and top:
                self.stop = o
                return
            o = nxt
        if top:
            self.pos = o

    def chunk(self, b, at: int, o: int, end: int):
        size, crc = _u64(b, o + 16), _u32(b, o + 24)
        comp, p = _str(b, o + 28, end)
        data = b[p + 8:end]
        if size > _MAX_CHUNK:
            self.skip(at, f"chunk claims {size} bytes uncompressed, {end - at} bytes skipped")
            return
        try:
            raw = _decompress(bytes(data), comp, size)
        except Exception as err:  # noqa: BLE001 - zstd/lz4 errors on corrupt bytes
            self.skip(at, f"chunk does not decompress ({type(err).__name__}), {end - at} bytes skipped")
            return
        if crc:
            from binascii import crc32

            if crc32(raw) != crc:
                self.skip(at, f"chunk CRC mismatch, {end - at} bytes skipped")
                return
        msgs = []
        try:
            for m in self.records(raw, 0, len(raw), top=False):
                msgs.append(m)
        except (_Cut, UnicodeDecodeError):
            self.skip(at, f"chunk records corrupt, {end - at} bytes ({len(msgs)} decoded messages) skipped")
            return
        self.out.chunks_read += 1
        yield from msgs

    # -- the file --------------------------------------------------------------
    def read(self):
        import mmap

        with open(self.path, "rb") as fh:
            size = fh.seek(0, 2)
            if size == 0:
                self.out.truncated.append(self.path.name)
                return
            with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as mm:
                self.mm, self.released = mm, 0
                b = memoryview(mm)
                try:
                    yield from self._read(mm, b, size)
                finally:
                    b.release()

    def _release(self, upto: int) -> None:
        """Unmap the pages before ``upto`` (read; they stay in the page cache and fault back in if read again),
        every :data:`_RELEASE_BYTES`: a long file read through the map stays out of this process's RSS."""
        import mmap

        end = upto - upto % mmap.PAGESIZE
        if end - self.released < _RELEASE_BYTES:
            return
        try:
            self.mm.madvise(mmap.MADV_DONTNEED, self.released, end - self.released)
        except (AttributeError, OSError, ValueError):  # no madvise here: only the RSS grows
            pass
        self.released = end

    def _read(self, mm, b, size: int):
        if bytes(b[:8]) != _MAGIC:
            if size < 17 or b[8] != _HEADER:
                raise RecordingError(f"{self.path}: not an MCAP file (no MCAP magic at its start)")
            self.skip(0, "bad magic, read anyway")
        complete = size >= 16 and bytes(b[size - 8:]) == _MAGIC
        if complete:
            self._summary(b, size)
        o = self.safe = 8
        self.stop = None
        while o < size:
            try:
                yield from self.records(b, o, size, top=True)
            except (_Cut, UnicodeDecodeError):
                pass
            else:
                if self.stop is None:
                    break  # ended on a record boundary without a data end: cut short there
            if self.stop is not None:  # the data section is over
                return
            bad = self.pos
            # resume at the next plausible chunk after the last good one (a corrupt
            # length may have jumped over good chunks)
            nxt = self._resync(mm, b, self.safe, size, not_at=bad)
            if nxt is None:
                if complete:
                    self.skip(bad, f"no valid record from here to the end ({size - bad} bytes)")
                elif size - bad > 0:
                    self.skip(bad, f"file cut short: {size - bad} bytes of an incomplete record dropped")
                break
            self.skip(bad, f"no valid record here; resumed at byte {nxt}")
            o = nxt
        if not complete:
            self.out.truncated.append(self.path.name)

    @staticmethod
    def _chunk_plausible(b, o: int, size: int) -> bool:
        """A chunk record whose header is consistent with its length."""
        if size - o < 9 + 40:
            return False
        n = _u64(b, o + 1)
        cl = _u32(b, o + 9 + 28)
        if cl > 8 or o + 9 + 32 + cl + 8 > size:
            return False
        if bytes(b[o + 9 + 32:o + 9 + 32 + cl]) not in (b"", b"zstd", b"lz4"):
            return False
        return 32 + cl + 8 + _u64(b, o + 9 + 32 + cl) == n and o + 9 + n <= size

    def _resync(self, mm, b, o: int, size: int, not_at: int) -> int | None:
        """The next offset from ``o`` where a plausible chunk or the data end starts
        (never ``not_at``, the record that just failed)."""
        while True:
            i = mm.find(b"\x06", o, size)
            j = mm.find(b"\x0f\x04\x00\x00\x00\x00\x00\x00\x00", o, size)
            while j != -1 and j <= not_at:
                j = mm.find(b"\x0f\x04\x00\x00\x00\x00\x00\x00\x00", j + 1, size)
            if j != -1 and (i == -1 or j < i):
                return j
            if i == -1:
                return None
            if i != not_at and self._chunk_plausible(b, i, size) and i >= self.safe:
                return i
            o = i + 1

    def _summary(self, b, size: int) -> None:
        """Schemas and channels from the summary section (a complete file): the
        first chunk, which holds them, may be the corrupt one."""
        f = size - 8 - 29
        if f < 8 or b[f] != _FOOTER or _u64(b, f + 1) != 20:
            return
        start = _u64(b, f + 9)
        if not 8 <= start < f:
            return
        self.in_summary = True
        try:
            for _ in self.records(b, start, f, top=False):
                pass
        except (_Cut, UnicodeDecodeError):
            pass
        finally:
            self.in_summary = False


def _decompress(data: bytes, comp: str, size: int) -> bytes:
    if comp == "":
        raw = data
    elif comp == "zstd":
        import io

        import zstandard

        reader = zstandard.ZstdDecompressor().stream_reader(io.BytesIO(data))
        parts, got = [], 0
        while got <= size:
            piece = reader.read(size + 1 - got)
            if not piece:
                break
            parts.append(piece)
            got += len(piece)
        raw = b"".join(parts)
    elif comp == "lz4":
        import lz4.frame

        raw = lz4.frame.decompress(data)
    else:
        raise ValueError(f"compression {comp!r}")
    if len(raw) != size:
        raise ValueError(f"{len(raw)} bytes, header says {size}")
    return raw


def _stream(path: Path, out: BagContents):
    """Yield ``(topic, log_ns, decoded)`` from one file (see :class:`_File`)."""
    yield from _File(path, out).read()


def _joint(out: BagContents, m):
    """``(stamp ns, thigh left, thigh right)`` of a joint-state message, or None (counted in ``out``)."""
    try:
        return joint_state_to_thighs(m)
    except ValueError:
        out.bad_joint_msgs += 1
    except (AttributeError, TypeError):  # decoded with a damaged schema: counted
        out.count_bad(JOINT_TOPIC)
    return None


def _load(out: BagContents, topic: str, m):
    """``(stamp ns, load N)`` of a wrench message, or None (counted in ``out``)."""
    try:
        return wrench_to_load(m)
    except (AttributeError, TypeError, ValueError):  # decoded with a damaged schema: counted
        out.count_bad(topic)
    return None


def _label(m) -> Mode | None:
    """The mode a ``std_msgs/String`` names, or None (an unknown label is ignored, as ever)."""
    try:
        return Mode.from_label(m.data)
    except (AttributeError, TypeError, ValueError):
        return None


def _live_transition(out: BagContents, m, log_ns: int) -> LiveTransition | None:
    try:
        return LiveTransition(*transition_event_fields(m), log_ns)
    except (AttributeError, TypeError, ValueError):
        out.count_bad(TRANSITION_TOPIC)
    return None


def read_bag(path: str | Path) -> BagContents:
    """Everything the package's topics carry in one recording (see module doc)."""
    p = Path(path)
    if not p.exists():
        raise RecordingError(f"{p}: no such bag")
    out = BagContents(path=p)
    jn, jl, th = [], [], []
    ln: tuple[list, list] = ([], [])
    lv: tuple[list, list] = ([], [])
    for f in _mcap_files(p):
        for topic, log_ns, m in _stream(f, out):
            out.topics[topic] = out.topics.get(topic, 0) + 1
            if topic == JOINT_TOPIC:
                j = _joint(out, m)
                if j is not None:
                    jn.append(j[0])
                    jl.append(log_ns)
                    th.append((j[1], j[2]))
            elif topic in LOAD_TOPICS:
                x = _load(out, topic, m)
                if x is not None:
                    side = LOAD_TOPICS.index(topic)
                    ln[side].append(x[0])
                    lv[side].append(x[1])
            elif topic in (TRUTH_TOPIC, MODE_TOPIC):
                mode = _label(m)
                if mode is not None:
                    (out.truth if topic == TRUTH_TOPIC else out.live_modes).append((log_ns, mode))
                elif topic == TRUTH_TOPIC:
                    out.unknown_labels += 1
            elif topic == TRANSITION_TOPIC:
                lt = _live_transition(out, m, log_ns)
                if lt is not None:
                    out.live_transitions.append(lt)
    out.joint_ns = np.asarray(jn, dtype=np.int64)
    out.joint_log_ns = np.asarray(jl, dtype=np.int64)
    out.thigh_deg = np.asarray(th, dtype=float).reshape(-1, 2)
    out.load_ns = tuple(np.asarray(x, dtype=np.int64) for x in ln)
    out.load_n = tuple(np.asarray(x, dtype=float) for x in lv)
    return out


def bag_to_recording(bag: BagContents, load_max_age_s: float = LOAD_MAX_AGE_S) -> Recording:
    """The sensor samples the detector node would have run on, labelled by the ground truth
    (loads paired by :func:`transition_detector.pairing.pair_loads`, the node's own rule)."""
    if len(bag.joint_ns) == 0:
        raise RecordingError(f"{bag.path}: no {JOINT_TOPIC} messages with joints {JOINT_NAMES}")
    order = np.argsort(bag.joint_ns, kind="stable")
    ns = bag.joint_ns[order]
    keep = np.ones(len(ns), dtype=bool)
    loads = []
    max_age = int(load_max_age_s * 1e9)
    for side in (0, 1):
        if len(bag.load_ns[side]) == 0:
            raise RecordingError(f"{bag.path}: no {LOAD_TOPICS[side]} messages")
        values, ok = pair_loads(ns, bag.load_ns[side], bag.load_n[side], max_age)
        keep &= ok
        loads.append(values)
    # duplicate stamps: the node's core rejects the repeat, so does the replay
    repeated = np.diff(ns) == 0
    keep[1:] &= ~repeated
    t0 = int(ns[keep][0]) if keep.any() else int(ns[0])
    ns_k = ns[keep]
    t = (ns_k - t0) * 1e-9
    mode = None
    if bag.truth:
        log_sorted = bag.joint_log_ns[order][keep]
        mode = np.full(len(t), int(bag.truth[0][1]), dtype=np.int8)
        for log_ns, m in bag.truth[1:]:
            i = int(np.searchsorted(log_sorted, log_ns, side="left"))
            mode[i:] = int(m)
    th = bag.thigh_deg[order][keep]
    return Recording(t, th[:, 0], th[:, 1], loads[0][keep], loads[1][keep], mode=mode, name=bag.path.name,
                     subject=bag.path.name,
                     meta={"source": "rosbag2", "t0_ns": t0, "stamps_ns": ns_k,
                           **_loss_meta(bag, int((~keep).sum()), int(repeated.sum())),
                           "live_recorded": TRANSITION_TOPIC in bag.topics or MODE_TOPIC in bag.topics,
                           "live_transitions": [(x.stamp_ns, x.name) for x in bag.live_transitions]})


def _loss_meta(bag: BagContents, dropped: int, repeated: int) -> dict:
    """What a Recording's ``meta`` says was read but not used: ``skipped_stale_load`` joint samples dropped
    in pairing (``repeated`` of them for a stamp equal to the one before, the rest for a load missing or older
    than ``load_max_age_s``), the files cut short, the skipped regions, the messages that did not decode per
    topic, the joint states without the hip joints, the unknown labels, and the messages read per topic."""
    return {"skipped_stale_load": dropped, "skipped_repeated_stamp": repeated, "truncated": list(bag.truncated),
            "skipped": list(bag.skipped), "bad_messages": dict(bag.bad_messages),
            "bad_joint_messages": bag.bad_joint_msgs, "unknown_labels": bag.unknown_labels,
            "topics": dict(bag.topics)}


def compare_live(rec: Recording, offline: list) -> dict:
    """Replay against the detector's live output recorded in the same bag:
    the same transitions at the same sample stamps, or the first difference."""
    stamps = rec.meta["stamps_ns"]
    off = [(int(stamps[int(np.searchsorted(rec.t_s, t.t_s))]), t.name) for t in offline]
    return compare_stamps(off, rec.meta.get("live_transitions", []))


def compare_stamps(off: list, live: list) -> dict:
    """:func:`compare_live` on ``(stamp ns, name)`` pairs: the replay's against the live output's."""
    live = [(int(a), b) for a, b in live]
    first = None
    for i in range(max(len(off), len(live))):
        a = off[i] if i < len(off) else None
        b = live[i] if i < len(live) else None
        if a != b:
            first = {"index": i, "replay": a, "live": b}
            break
    return {"identical": first is None, "replay": len(off), "live": len(live), "first_difference": first}


def live_detections(rec: Recording) -> tuple[list, np.ndarray]:
    """The live transitions as detections on ``rec``'s time base, and the mode they imply per sample."""
    t0 = rec.meta["t0_ns"]
    out = []
    mode = np.full(len(rec), int(Mode.WALK), dtype=np.int8)
    for ns, name in rec.meta.get("live_transitions", []):
        tr = _live_detection(name, (ns - t0) * 1e-9)
        out.append(tr)
        mode[int(np.searchsorted(rec.t_s, tr.t_s)):] = int(tr.target)
    return out, mode


def _live_detection(name: str, t_s: float):
    """A live transition as a detection at ``t_s`` on the recording's time."""
    from .modes import Transition

    src, dst = transition_name_labels(name)
    return Transition(Mode.from_label(src), Mode.from_label(dst), t_s, "", "", math.nan, math.nan)


# -- streaming -----------------------------------------------------------------

class NotStreamable(Exception):
    """The bag's order is one :class:`BagStream` cannot vouch for (the reason is the message): read it whole
    (:func:`read_bag` + :func:`bag_to_recording`) instead."""


class BagStream:
    """A bag's samples one at a time, exactly as :func:`bag_to_recording` and
    :func:`~transition_detector.evaluation.replay` see them, in memory bounded by ``hold_s``.

    Iterating yields, per sample kept, ``(stamp s, thigh left, thigh right, load left, load right, label,
    t_s, stamp ns, live mode, live detections due)`` (the rows of
    :func:`~transition_detector.evaluation.evaluate_rows`); :attr:`meta` is then ``bag_to_recording``'s
    ``meta`` without ``stamps_ns``, :meth:`live_tail` the live detections after the last sample.

    A joint sample is held until ``hold_s`` of receive time has passed after it (or ``hold_max`` samples
    wait), so loads, labels and live output that arrive late still reach it.  The whole-bag rules are
    sorts and searches; a bag whose order they would change after a sample was let go (a joint stamp older
    than one let go, a load stamped at or before it, a label or live transition that belongs to it, labels
    that start after it), or one ``bag_to_recording`` refuses, raises :class:`NotStreamable`."""

    def __init__(self, path: str | Path, load_max_age_s: float = LOAD_MAX_AGE_S, hold_s: float = 1.0,
                 hold_max: int = 20000) -> None:
        self.path = Path(path)
        self.name = self.path.name
        self.max_age = int(load_max_age_s * 1e9)
        self.hold_ns, self.hold_max = int(hold_s * 1e9), hold_max
        self.out = BagContents(path=self.path)   # the counters; no per-sample arrays
        self.meta: dict | None = None
        self.joints: list = []                   # heap of held (stamp, seq, log, thigh l, thigh r)
        self.loads: tuple[list, list] = ([], [])  # heaps of (stamp, seq, N) not yet paired
        self.cur: list = [None, None]            # per foot the latest load at or before the last sample
        self.n_loads = [0, 0]
        self.n_joints = self.seq = self.stale = self.repeated = 0
        self.max_log = -math.inf
        self.last_ns = self.t0 = None            # stamp of the last sample let go; of the first kept
        self.floor_ns = -math.inf                # loads paired early (hold_max) reach up to this stamp
        self.last_log = -math.inf                # receive time of the last kept sample
        self.prev_t, self.run_ns = math.nan, 0
        self.label = None                        # the label of the last kept sample
        self.first_truth: Mode | None = None
        self.truths: deque = deque()             # (log, mode) not yet reached
        self.last_truth_log = -math.inf
        self.live_mode = int(Mode.WALK)
        self.live: deque = deque()               # (stamp, name) not yet reached
        self.last_live_ns = -math.inf

    def __iter__(self):
        if not self.path.exists():
            raise RecordingError(f"{self.path}: no such bag")
        out, joints, hold = self.out, self.joints, self.hold_ns
        for f in _mcap_files(self.path):
            for topic, log_ns, m in _stream(f, out):
                out.topics[topic] = out.topics.get(topic, 0) + 1
                if log_ns > self.max_log:
                    self.max_log = log_ns
                self._message(topic, log_ns, m)
                while joints and (self.max_log - joints[0][2] > hold or len(joints) > self.hold_max):
                    row = self._let_go(heapq.heappop(joints))
                    if row is not None:
                        yield row
        while joints:
            row = self._let_go(heapq.heappop(joints))
            if row is not None:
                yield row
        self._finish()

    def _message(self, topic: str, log_ns: int, m) -> None:
        out = self.out
        if topic == JOINT_TOPIC:
            j = _joint(out, m)
            if j is not None:
                if (self.last_ns is not None and j[0] < self.last_ns) or j[0] < self.floor_ns:
                    raise NotStreamable(f"a joint sample stamped {j[0]} arrived after later ones were replayed")
                self.n_joints += 1
                self.seq += 1
                heapq.heappush(self.joints, (j[0], self.seq, log_ns, j[1], j[2]))
        elif topic in LOAD_TOPICS:
            x = _load(out, topic, m)
            if x is not None:
                self._load(LOAD_TOPICS.index(topic), x[0], x[1])
        elif topic == TRUTH_TOPIC:
            mode = _label(m)
            if mode is not None:
                self._truth(log_ns, mode)
            else:
                out.unknown_labels += 1
        elif topic == TRANSITION_TOPIC:
            lt = _live_transition(out, m, log_ns)
            if lt is not None:
                self._live(lt)

    def _load(self, side: int, ns: int, value: float) -> None:
        if self.last_ns is not None and ns <= self.last_ns:
            raise NotStreamable(f"a load stamped {ns} arrived after the sample stamped {self.last_ns} was replayed")
        self.n_loads[side] += 1
        self.seq += 1
        h = self.loads[side]
        heapq.heappush(h, (ns, self.seq, value))
        while len(h) > self.hold_max and (not self.joints or h[0][0] <= self.joints[0][0]):
            self._take(side, heapq.heappop(h))  # no joint samples: pair early, refuse older joints later
            self.floor_ns = max(self.floor_ns, self.cur[side][0])

    def _take(self, side: int, x: tuple) -> None:
        """``x`` becomes the foot's load unless one stamped later already is (the stable sort's rule)."""
        cur = self.cur[side]
        if cur is None or x[0] >= cur[0]:
            self.cur[side] = x

    def _truth(self, log_ns: int, mode: Mode) -> None:
        if self.first_truth is None:
            if self.t0 is not None:
                raise NotStreamable("the ground truth starts after samples were replayed unlabelled")
            self.first_truth = self.label = mode  # the first label holds from the first sample on
            return
        if log_ns < self.last_truth_log or (self.t0 is not None and log_ns <= self.last_log):
            raise NotStreamable("a ground-truth label arrived out of order")
        self.last_truth_log = log_ns
        self.truths.append((log_ns, mode))

    def _live(self, lt: LiveTransition) -> None:
        self.out.live_transitions.append(lt)
        ns = lt.stamp_ns
        if ns < self.last_live_ns or (self.t0 is not None and (ns - self.t0) * 1e-9 <= self.prev_t):
            raise NotStreamable("a live transition arrived out of order")
        self.last_live_ns = ns
        self.live.append((ns, lt.name))

    def _let_go(self, item: tuple):
        """The row of the held sample ``item`` (the next in stamp order), or None when it is not kept."""
        ns, _, log_ns, a, b = item
        dup = ns == self.last_ns
        self.last_ns = ns
        ok = True
        for side in (0, 1):
            h = self.loads[side]
            while h and h[0][0] <= ns:
                self._take(side, heapq.heappop(h))
            cur = self.cur[side]
            ok = ok and cur is not None and ns - cur[0] <= self.max_age
        if dup or not ok:
            self.stale += 1
            self.repeated += dup
            return None
        if self.t0 is None:
            self.t0 = ns
        if log_ns < self.last_log:
            raise NotStreamable("joint samples received out of stamp order")
        self.last_log = log_ns
        while self.truths and self.truths[0][0] <= log_ns:
            self.label = self.truths.popleft()[1]
        t = (ns - self.t0) * 1e-9
        if t != self.prev_t:  # evaluation.replay's transition stamp: the first sample at this time
            self.prev_t, self.run_ns = t, ns
        due = ()
        live = self.live
        if live and (live[0][0] - self.t0) * 1e-9 <= t:  # live_detections' rule: from the first sample at or after
            due = []
            while live and (live[0][0] - self.t0) * 1e-9 <= t:
                lns, name = live.popleft()
                due.append(_live_detection(name, (lns - self.t0) * 1e-9))
                self.live_mode = int(due[-1].target)
        return (stamp_s(ns), a, b, self.cur[0][2], self.cur[1][2],
                None if self.label is None else int(self.label), t, self.run_ns, self.live_mode, due)

    def live_tail(self) -> list:
        """The live detections after the last sample (after iterating)."""
        return [_live_detection(name, (ns - self.t0) * 1e-9) for ns, name in self.live]

    def _finish(self) -> None:
        out = self.out
        if not self.n_joints or not all(self.n_loads) or self.t0 is None:
            raise NotStreamable("no sample to replay: bag_to_recording says why")
        self.meta = {"source": "rosbag2", "t0_ns": self.t0, **_loss_meta(out, self.stale, self.repeated),
                     "live_recorded": TRANSITION_TOPIC in out.topics or MODE_TOPIC in out.topics,
                     "live_transitions": [(x.stamp_ns, x.name) for x in out.live_transitions]}


# -- writing -------------------------------------------------------------------

#: What ends the file after every chunk: a data end and a footer without a
#: summary, so the file on disk is a complete MCAP between chunks (after a
#: ``kill -9`` too) and the ``mcap`` package's standard reader reads it; the next
#: chunk overwrites it, ``close()`` replaces it by the full summary.
_TAIL = (bytes([_DATA_END]) + (4).to_bytes(8, "little") + bytes(4)
         + bytes([_FOOTER]) + (20).to_bytes(8, "little") + bytes(20) + _MAGIC)


def _write_message_indexes(sm, bio, msgs) -> list:
    """A chunk's message-index records (MCAP op 0x07), one per channel; their (channel, offset) pairs."""
    from io import BytesIO

    offsets = []
    for cid, items in msgs.items():
        offsets.append((cid, bio.tell()))
        rec = BytesIO()
        sm.write_uint16(rec, cid)
        sm.write_uint32(rec, len(items) * 16)
        for ts, offset in items:
            sm.write_uint64(rec, ts)
            sm.write_uint64(rec, offset)
        sm.write_record(bio, 0x07, rec)
    return offsets


def _chunk_index(sm, times, span, offsets, index_length, compression, compressed, raw):
    """The chunk-index record body kept for the summary: times, where the chunk and its indexes are, sizes."""
    from io import BytesIO

    rec = BytesIO()
    for v in (*times, span[0], span[1] - span[0]):
        sm.write_uint64(rec, v)
    sm.write_uint32(rec, len(offsets) * 10)
    for cid, offset in offsets:
        sm.write_uint16(rec, cid)
        sm.write_uint64(rec, offset)
    sm.write_uint64(rec, index_length)
    sm.write_string(rec, compression)
    sm.write_uint64(rec, compressed)
    sm.write_uint64(rec, raw)
    return rec


def _storage_class():
    """rosbags' MCAP storage (0.11.9, pinned) with chunk CRCs and a footer after
    every chunk; ``test_bag_faults`` fails if rosbags' internals change."""
    from binascii import crc32
    from collections import defaultdict
    from io import BytesIO

    from rosbags.rosbag2 import storage_mcap as sm

    class CheckedMcapWriter(sm.McapWriter):
        pending = 0  # messages not yet in a chunk handed to the OS

        def write(self, connection, timestamp: int, data) -> None:
            self.pending += 1
            super().write(connection, timestamp, data)

        def close_chunk(self) -> None:
            chunk = self.chunk
            raw = chunk.bio.getvalue()
            start, end = (chunk.message_start_time, chunk.message_end_time) if chunk.msgs else (0, 0)
            rec = BytesIO()
            sm.write_uint64(rec, start)
            sm.write_uint64(rec, end)
            sm.write_uint64(rec, len(raw))
            sm.write_uint32(rec, crc32(raw))
            compressed = self.compressor(raw)
            sm.write_string(rec, self.compression)
            sm.write_uint64(rec, len(compressed))
            rec.write(compressed)
            chunk_start = self.bio.tell()
            sm.write_record(self.bio, 0x06, rec)
            chunk_end = self.bio.tell()
            offsets = _write_message_indexes(sm, self.bio, chunk.msgs)
            self.chunks.append(_chunk_index(sm, (start, end), (chunk_start, chunk_end), offsets,
                                            self.bio.tell() - chunk_end, self.compression, len(compressed), len(raw)))
            self.chunk = sm.PendingChunk(2**63 - 1, 0, BytesIO(), defaultdict(list))
            # a complete file until the next chunk: seek() hands the tail to the OS
            pos = self.bio.tell()
            self.bio.write(_TAIL)
            self.bio.seek(pos)
            self.pending = 0

    return CheckedMcapWriter


class BagWriter:
    """The recorder's rosbag2 MCAP output: parts of one run, each a rosbag2
    directory written by ``rosbags`` with CRC-checked zstd (or plain) chunks.

    ``topics`` maps topic -> (ROS type name, rosbags ``Qos`` or None).  Not
    thread-safe: one writer thread calls everything."""

    def __init__(self, root: Path, topics: dict, split_bytes: int = 0, split_ns: int = 0,
                 compression: str = "zstd") -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        class _Writer(Writer):
            STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: _storage_class()}

        self._writer_cls = _Writer
        self.root = Path(root)
        self.topics = topics
        self.split_bytes = split_bytes
        self.split_ns = split_ns
        self.compression = compression
        self.store = get_typestore(Stores.ROS2_JAZZY)
        self.parts: list[str] = []
        self.writer = None
        self.conns: dict[str, object] = {}
        self.part_start_ns = 0
        self.counts: dict[str, int] = dict.fromkeys(topics, 0)
        self.bytes = 0
        self.part_bytes = 0
        self.lost = 0  # written here but never on disk (the chunk in memory at a write error)

    def _open(self, first_ns: int) -> None:
        from rosbags.rosbag2 import StoragePlugin

        name = f"part_{len(self.parts):04d}"
        self.parts.append(name)
        self._write_index()
        self.writer = self._writer_cls(self.root / name, version=9, storage_plugin=StoragePlugin.MCAP)
        if self.compression == "zstd":  # per chunk, inside the MCAP file (rosbag2's storage compression)
            from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

            self.writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self.writer.open()
        self.conns = {t: self.writer.add_connection(t, tn, typestore=self.store,
                                                    offered_qos_profiles=[q] if q is not None else [])
                      for t, (tn, q) in self.topics.items()}
        # schemas and channels in a chunk of their own: a corrupt data chunk cannot take them along
        self.writer.storage.close_chunk()
        self.part_start_ns = first_ns
        self.part_bytes = 0

    def _write_index(self) -> None:
        from ._atomic import atomic_write

        text = "# transition_detector recorder: one run, in parts (each a rosbag2 directory)\n"
        text += "parts:\n" + "".join(f"  - {p}\n" for p in self.parts)
        atomic_write(self.root / "recording.yaml", text)

    def write(self, topic: str, data: bytes, log_ns: int) -> None:
        if self.writer is None:
            self._open(log_ns)
        elif (self.split_bytes and self.part_bytes >= self.split_bytes) or \
                (self.split_ns and log_ns - self.part_start_ns >= self.split_ns):
            self.close()
            self._open(log_ns)
        self.writer.write(self.conns[topic], log_ns, data)
        self.counts[topic] += 1
        self.bytes += len(data)
        self.part_bytes += len(data) + 40

    def flush(self) -> None:
        """Put the pending chunk on disk (``fsync``)."""
        if self.writer is None:
            return
        storage = self.writer.storage
        if storage.chunk.bio.tell():
            storage.close_chunk()
        storage.bio.flush()
        os.fsync(storage.bio.fileno())

    def close(self) -> None:
        if self.writer is not None:
            self.writer, w = None, self.writer
            try:
                w.close()
            except BaseException:
                self.writer = w  # abandon() closes the file and counts what was lost
                self.abandon()
                raise

    def abandon(self) -> None:
        """After a write error (disk full): close the file as it is, without the
        summary; what reached the disk reads up to its last complete chunk."""
        w, self.writer = self.writer, None
        if w is not None and w.storage is not None:
            self.lost += w.storage.pending
            try:
                w.storage.bio.close()
            except OSError:
                pass
