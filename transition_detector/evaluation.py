"""Sample-by-sample replay and scoring the way the paper does.

Accuracy (the paper's Eq. 1): A = correctly detected transitions / labelled
transitions x 100, where a labelled transition ``A -> B`` at ``t_c`` counts as
detected only if the detector makes the same ``A -> B`` transition inside the
tolerance window ``[t_c - before, t_c + after]``; a right steady-state mode
afterwards does not make up for a missed moment.  Each detection matches at
most one label (greedy, in time order).  A detection that matches no label is
a false transition.  Steady state is the time outside every window.
"""

from __future__ import annotations

import json
import math
import os
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator, Sequence

import numpy as np

from ._atomic import atomic_write
from .detector import Detector
from .modes import TRANSITIONS, Mode, Transition
from .pairing import stamp_s
from .recording import LabelChange, Recording

__all__ = ["Replay", "replay", "Score", "score", "merge_scores", "DEFAULT_WINDOW", "write_json_atomic",
           "StreamScore", "evaluate_stream", "replay_stream", "StreamedReplay", "evaluate_rows", "steady_sum"]

#: Default tolerance (s before, s after) around a labelled change.
DEFAULT_WINDOW = (1.0, 1.5)


@dataclass
class Replay:
    """The detector's output over one recording."""

    transitions: list[Transition]
    mode: np.ndarray  # detected mode per sample (int8)
    stale: np.ndarray  # bool per sample
    rejected: dict[str, int]
    events: list[tuple[float, str, int, float]] = field(default_factory=list)


def _rows(rec: Recording):
    """The samples for ``Detector.update``: a bag's in the node's time base (its stamps through
    :func:`~transition_detector.pairing.stamp_s`), any other recording's on its own ``t_s``."""
    stamps = rec.meta.get("stamps_ns") if rec.meta else None
    if stamps is None or len(stamps) != len(rec):
        return rec.rows()
    t = [stamp_s(ns) for ns in np.asarray(stamps, dtype=np.int64).tolist()]
    cols = (rec.thigh_left_deg, rec.thigh_right_deg, rec.load_left_n, rec.load_right_n)
    return zip(t, *(np.asarray(c, dtype=float).tolist() for c in cols))


def replay(rec: Recording, detector: Detector, keep_events: bool = False) -> Replay:
    """Run ``detector`` (reset first) over every sample of ``rec``.

    Times in the result (transitions, events) are on ``rec.t_s``, whatever time base the detector ran on."""
    detector.reset()
    t_rec = rec.t_s.tolist()
    here = [0]  # index of the sample being run (events are stamped with it)
    events: list = []
    if keep_events:
        detector.set_event_sink(lambda t, leg, kind, x, feats: events.append((t_rec[here[0]], leg, int(kind), x)))
    n = len(rec)
    mode = np.empty(n, dtype=np.int8)
    stale = np.empty(n, dtype=bool)
    out: list[Transition] = []
    update = detector.update
    i = 0
    try:
        for row in _rows(rec):
            here[0] = i
            tr = update(*row)
            if tr is not None:
                out.append(tr if tr.t_s == t_rec[i] else tr._replace(t_s=t_rec[i]))
            mode[i] = detector.mode
            stale[i] = detector.stale
            i += 1
    finally:
        if keep_events:
            detector.set_event_sink(None)
    return Replay(out, mode, stale, dict(detector.rejected), events)


@dataclass
class TransitionScore:
    labelled: int = 0
    detected: int = 0
    false: int = 0
    delays_s: list[float] = field(default_factory=list)

    @property
    def accuracy(self) -> float:
        return 100.0 * self.detected / self.labelled if self.labelled else math.nan


@dataclass
class Score:
    """Scores of one or more recordings (merge with :func:`merge_scores`)."""

    window: tuple[float, float]
    per: dict[str, TransitionScore]
    duration_s: float = 0.0
    steady_s: float = 0.0
    steady_samples: int = 0
    steady_correct: int = 0
    recordings: int = 0
    missed: list[dict] = field(default_factory=list)
    false_list: list[dict] = field(default_factory=list)

    @property
    def total_false(self) -> int:
        return sum(s.false for s in self.per.values())

    @property
    def false_per_hour(self) -> float:
        return self.total_false / (self.steady_s / 3600.0) if self.steady_s > 0 else math.nan

    @property
    def steady_accuracy(self) -> float:
        return 100.0 * self.steady_correct / self.steady_samples if self.steady_samples else math.nan

    def to_dict(self) -> dict:
        per = {}
        for name, s in self.per.items():
            d = np.asarray(s.delays_s)
            per[name] = {
                "labelled": s.labelled,
                "detected": s.detected,
                "accuracy_pct": _num(s.accuracy),
                "delay_median_s": _num(float(np.median(d))) if len(d) else None,
                "delay_median_abs_s": _num(float(np.median(np.abs(d)))) if len(d) else None,
                "delay_worst_s": _num(float(d[np.argmax(np.abs(d))])) if len(d) else None,
                "false": s.false,
                "false_per_hour": _num(s.false / (self.steady_s / 3600.0)) if self.steady_s > 0 else None,
                "delays_s": [round(x, 4) for x in s.delays_s],
            }
        return {
            "window_s": {"before": self.window[0], "after": self.window[1]},
            "recordings": self.recordings,
            "duration_s": round(self.duration_s, 3),
            "steady_state_s": round(self.steady_s, 3),
            "transitions": per,
            "total": {
                "labelled": sum(s.labelled for s in self.per.values()),
                "detected": sum(s.detected for s in self.per.values()),
                "false": self.total_false,
                "false_per_hour": _num(self.false_per_hour),
                "steady_state_mode_accuracy_pct": _num(self.steady_accuracy),
            },
            "missed": self.missed,
            "false_transitions": self.false_list,
        }

    def table(self) -> str:
        """The per-transition table as plain text (:func:`transition_detector.reporting.score_table`)."""
        from .reporting import score_table

        return score_table(self)


def _num(x: float) -> float | None:
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else round(float(x), 4)


def score(
    rec: Recording,
    detections: Sequence[Transition],
    detected_mode: np.ndarray | None = None,
    window: tuple[float, float] = DEFAULT_WINDOW,
) -> Score:
    """Score one recording's detections against its labels."""
    before, after = float(window[0]), float(window[1])
    if before < 0 or after < 0:
        raise ValueError(f"window: before and after must be >= 0 s, got {window}")
    changes = rec.changes()
    per = {t.name: TransitionScore() for t in TRANSITIONS}
    used = [False] * len(detections)
    missed = []
    for c in changes:
        key = c.name
        per.setdefault(key, TransitionScore()).labelled += 1
        hit = None
        for j, d in enumerate(detections):
            if used[j] or d.source != c.source or d.target != c.target:
                continue
            if c.t_s - before <= d.t_s <= c.t_s + after:
                hit = j
                break
            if d.t_s > c.t_s + after:
                break
        if hit is None:
            missed.append({"recording": rec.name, "transition": key, "t_s": round(c.t_s, 4)})
        else:
            used[hit] = True
            per[key].detected += 1
            per[key].delays_s.append(detections[hit].t_s - c.t_s)
    false_list = []
    for j, d in enumerate(detections):
        if not used[j]:
            per.setdefault(d.name, TransitionScore()).false += 1
            false_list.append({"recording": rec.name, "transition": d.name, "t_s": round(d.t_s, 4),
                               "leg": d.leg, "feature": d.feature, "value": round(d.value, 3)})
    t = rec.t_s
    in_window = np.zeros(len(t), dtype=bool)
    for c in changes:
        in_window |= (t >= c.t_s - before) & (t <= c.t_s + after)
    dur = rec.duration_s
    dt = np.diff(t, append=t[-1]) if len(t) else np.zeros(0)
    steady_s = steady_sum(dt, ~in_window)
    s = Score((before, after), per, duration_s=dur, steady_s=steady_s, recordings=1, missed=missed,
              false_list=false_list)
    if rec.mode is not None and detected_mode is not None:
        steady = ~in_window
        s.steady_samples = int(steady.sum())
        s.steady_correct = int((detected_mode[steady] == rec.mode[steady]).sum())
    return s


#: samples per block of the steady-state sum (:func:`steady_sum`)
STEADY_BLOCK = 4096


def steady_sum(dt: np.ndarray, steady: np.ndarray) -> float:
    """The steady-state time: ``dt`` summed where ``steady``, the same way in :func:`score` and in
    :class:`StreamScore`, so both give the very same float: per block of :data:`STEADY_BLOCK` samples (by
    sample index) the exactly rounded sum (``math.fsum``, order-free), then the exactly rounded sum of those."""
    return math.fsum(math.fsum(dt[i:i + STEADY_BLOCK][steady[i:i + STEADY_BLOCK]].tolist())
                     for i in range(0, len(dt), STEADY_BLOCK))


class _ExactSum:
    """A running sum kept exact (Shewchuk's non-overlapping partials, as ``math.fsum`` keeps them);
    :meth:`value` is ``math.fsum`` of everything added."""

    def __init__(self) -> None:
        self.partials: list[float] = []

    def add(self, x: float) -> None:
        partials = self.partials
        i = 0
        for y in partials:
            if abs(x) < abs(y):
                x, y = y, x
            hi = x + y
            lo = y - (hi - x)
            if lo:
                partials[i] = lo
                i += 1
            x = hi
        partials[i:] = [x]

    def value(self) -> float:
        return math.fsum(self.partials)


def merge_scores(scores: Iterable[Score]) -> Score:
    scores = list(scores)
    if not scores:
        raise ValueError("no scores to merge")
    out = Score(scores[0].window, {t.name: TransitionScore() for t in TRANSITIONS})
    for s in scores:
        for name, ts in s.per.items():
            o = out.per.setdefault(name, TransitionScore())
            o.labelled += ts.labelled
            o.detected += ts.detected
            o.false += ts.false
            o.delays_s += ts.delays_s
        out.duration_s += s.duration_s
        out.steady_s += s.steady_s
        out.steady_samples += s.steady_samples
        out.steady_correct += s.steady_correct
        out.recordings += s.recordings
        out.missed += s.missed
        out.false_list += s.false_list
    return out


class StreamScore:
    """:func:`score` computed on the fly, in memory bounded by the tolerance window: feed every sample with
    :meth:`add` (its stamp, its label, the detected mode after it, the transition it caused or None), then
    :meth:`finish` gives the same :class:`Score` as :func:`score` on the whole recording, float for float
    (the steady-state time by :func:`steady_sum`'s blocks; the same key order).

    A labelled change is matched once the stream is ``after`` past it; a detection is final once the stream is
    ``before + after`` past it; a sample's steady-state share once the stream is ``before`` past it.
    Detections that fall between samples (a bag's live output) go in with :meth:`add_detection`, in time
    order, before the first sample at or after them."""

    def __init__(self, window: tuple[float, float] = DEFAULT_WINDOW, name: str = "stream") -> None:
        self.before, self.after = float(window[0]), float(window[1])
        if self.before < 0 or self.after < 0:
            raise ValueError(f"window: before and after must be >= 0 s, got {window}")
        self.name = name
        self.out = Score((self.before, self.after), {t.name: TransitionScore() for t in TRANSITIONS}, recordings=1)
        self.labels: deque = deque()      # labelled changes not yet matched
        self.dets: deque = deque()        # [transition, used] not yet final, in time order
        self.samples: deque = deque()     # [dt, correct, in_window, t] whose steady-state share is not final
        self.label_keys: list[str] = []   # names of the labelled changes, in order (the key order of score())
        self.prev_label = None
        self.last_change = -math.inf
        self.t_first = self.t_last = None
        self.labelled = True
        self.block: list[float] = []      # steady dt of the current block of STEADY_BLOCK samples
        self.in_block = 0
        self.steady = _ExactSum()         # the blocks' sums

    def add_detection(self, detection: Transition) -> None:
        """A detection not caused by a sample of the stream (call before the first sample at or after it)."""
        self.dets.append([detection, False])

    def add(self, t: float, label, mode: int, detection: Transition | None) -> None:
        """One sample: stamp ``t`` (s), ground-truth ``label`` (a mode or None), detected ``mode``, ``detection``."""
        if self.t_first is None:
            self.t_first = t
        self.t_last = t
        if label is None:
            self.labelled = False
        elif self.prev_label is not None and label != self.prev_label:
            self._change(LabelChange(t, Mode(self.prev_label), Mode(label)))
        self.prev_label = label
        if detection is not None:
            self.dets.append([detection, False])
        samples = self.samples
        if samples:
            samples[-1][0] = t - samples[-1][0]  # the previous sample's dt, as score() takes it
        samples.append([t, label is not None and mode == label, t <= self.last_change + self.after, t])
        while self.labels and self.labels[0].t_s + self.after < t:
            self._match(self.labels.popleft())
        while self.dets and self.dets[0][0].t_s + self.before + self.after < t:
            self._final(*self.dets.popleft())
        while len(samples) > 1 and samples[0][3] < t - self.before:
            self._steady(samples.popleft())

    def _change(self, c: LabelChange) -> None:
        self.out.per.setdefault(c.name, TransitionScore()).labelled += 1
        self.label_keys.append(c.name)
        self.labels.append(c)
        self.last_change = c.t_s
        lo = c.t_s - self.before
        for smp in reversed(self.samples):
            if smp[3] < lo:
                break
            smp[2] = True

    def _match(self, c: LabelChange) -> None:
        for d in self.dets:
            tr = d[0]
            if d[1] or tr.source != c.source or tr.target != c.target:
                continue
            if c.t_s - self.before <= tr.t_s <= c.t_s + self.after:
                d[1] = True
                self.out.per[c.name].detected += 1
                self.out.per[c.name].delays_s.append(tr.t_s - c.t_s)
                return
            if tr.t_s > c.t_s + self.after:
                break
        self.out.missed.append({"recording": self.name, "transition": c.name, "t_s": round(c.t_s, 4)})

    def _final(self, d: Transition, used: bool) -> None:
        if not used:
            self.out.per.setdefault(d.name, TransitionScore()).false += 1
            self.out.false_list.append({"recording": self.name, "transition": d.name, "t_s": round(d.t_s, 4),
                                        "leg": d.leg, "feature": d.feature, "value": round(d.value, 3)})

    def _steady(self, smp: list) -> None:
        dt, correct, in_window, _ = smp
        if not in_window:
            self.block.append(dt)
            self.out.steady_samples += 1
            self.out.steady_correct += int(correct)
        self.in_block += 1
        if self.in_block == STEADY_BLOCK:
            self._flush_block()

    def _flush_block(self) -> None:
        self.steady.add(math.fsum(self.block))
        self.block.clear()
        self.in_block = 0

    def finish(self) -> Score:
        """The score of everything added (call once, at the end of the stream)."""
        while self.labels:
            self._match(self.labels.popleft())
        while self.dets:
            self._final(*self.dets.popleft())
        if self.samples:
            self.samples[-1][0] = 0.0  # the last sample lasts 0 s, as in score()
        while self.samples:
            self._steady(self.samples.popleft())
        if self.in_block:
            self._flush_block()
        out = self.out
        out.steady_s = self.steady.value()
        out.duration_s = (self.t_last - self.t_first) if self.t_first is not None else 0.0
        if not self.labelled:
            out.steady_samples = out.steady_correct = 0
        # score()'s key order: the six transitions, other labelled changes, then other false detections
        keys = [t.name for t in TRANSITIONS] + self.label_keys + [f["transition"] for f in out.false_list]
        out.per = {k: out.per[k] for k in dict.fromkeys(keys)}
        return out


def replay_stream(rows: Iterable[Sequence[float]], detector: Detector) -> Iterator[tuple]:
    """Run ``detector`` (reset first) over ``rows`` (``t_s, thigh_left, thigh_right, load_left, load_right``
    and anything after, ignored), one at a time, nothing kept: yields ``(row, transition or None, mode)``."""
    detector.reset()
    update = detector.update
    for row in rows:
        tr = update(row[0], row[1], row[2], row[3], row[4])
        yield row, tr, detector.mode


def evaluate_stream(rows: Iterable[Sequence], detector: Detector, window: tuple[float, float] = DEFAULT_WINDOW,
                    name: str = "stream") -> tuple[Score, int]:
    """Replay and score a stream of ``(t_s, thigh_left, thigh_right, load_left, load_right, label)`` samples in
    bounded memory (``label`` a mode or None); returns the :class:`Score` (as :func:`score` would give for the
    whole recording) and the number of samples."""
    sc = StreamScore(window, name)
    add = sc.add
    n = 0
    for row, tr, mode in replay_stream(rows, detector):
        add(row[0], row[5], int(mode), tr)
        n += 1
    return sc.finish(), n


@dataclass
class StreamedReplay:
    """What :func:`evaluate_rows` made of a stream: its :class:`Score`, the transitions (on the recording's
    time), per transition the stamp its row carried (``row[7]``, None without one), the number of samples,
    the detector's rejections, whether ``other`` made the very same events (None: no other), and the score of
    the live output the rows carry (None without)."""

    score: Score
    transitions: list[Transition]
    stamps: list
    samples: int
    rejected: dict
    same_as_other: bool | None = None
    live_score: Score | None = None


def evaluate_rows(rows: Iterable[Sequence], detector: Detector, window: tuple[float, float] = DEFAULT_WINDOW,
                  name: str = "stream", other: Detector | None = None, live_tail=None) -> StreamedReplay:
    """:func:`replay` (with ``other`` too) and :func:`score` of a recording read row by row, nothing per
    sample kept: the same transitions, score and comparison as on the whole recording.

    Each row is ``(t_s, thigh_left, thigh_right, load_left, load_right, label, t_rec)``: the detectors run
    on ``t_s``, transitions and scores are on ``t_rec`` (a bag's time from its first sample: ``replay``'s
    rule; a CSV's own ``t_s``).  With ``live_tail`` (a callable returning the live detections after the
    last sample) each row also carries ``stamp_ns, live_mode, live_detections`` (those due at this sample),
    and the live output is scored beside."""
    detector.reset()
    if other is not None:
        other.reset()
    sc = StreamScore(window, name)
    live = StreamScore(window, name) if live_tail is not None else None
    found: list = []
    stamps: list = []
    same = True
    n = 0
    update, add = detector.update, sc.add
    for row in rows:
        t = row[6]
        tr = update(row[0], row[1], row[2], row[3], row[4])
        mode = int(detector.mode)
        if tr is not None:
            if tr.t_s != t:
                tr = tr._replace(t_s=t)
            found.append(tr)
            stamps.append(row[7] if len(row) > 7 else None)
        add(t, row[5], mode, tr)
        if other is not None and same:
            same = _same_step(other, row, t, tr, mode)
        if live is not None:
            for d in row[9]:
                live.add_detection(d)
            live.add(t, row[5], row[8], None)
        n += 1
    if live is not None:
        for d in live_tail():
            live.add_detection(d)
    return StreamedReplay(sc.finish(), found, stamps, n, dict(detector.rejected),
                          None if other is None else same, live.finish() if live is not None else None)


def _same_step(other: Detector, row: Sequence, t: float, tr: Transition | None, mode: int) -> bool:
    """``other`` on the same sample: the same transition (``replay``'s time rule) and the same mode."""
    tr2 = other.update(row[0], row[1], row[2], row[3], row[4])
    if tr2 is not None and tr2.t_s != t:
        tr2 = tr2._replace(t_s=t)
    if (tr is None) != (tr2 is None) or (tr is not None and tuple(tr) != tuple(tr2)):
        return False
    return int(other.mode) == mode


def write_json_atomic(data: dict, path: str | os.PathLike, make_parents: bool = True) -> Path:
    """Write JSON through a temporary file renamed into place."""
    return atomic_write(path, json.dumps(data, indent=2) + "\n", make_parents=make_parents)
