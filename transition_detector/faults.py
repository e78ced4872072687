"""Sensor faults and insole timing error, as pure ``Recording -> Recording`` functions.

Each function returns a new :class:`~transition_detector.recording.Recording`
(new arrays; the input is never modified) and appends one description per
fault instance to ``meta["faults"]``, a list of dicts::

    {"kind": "zero_insole", "leg": "left", "t_start_s": 12.3, "t_end_s": 40.1,
     "parameters": {...}}

``leg`` is ``"left"``, ``"right"`` or ``"both"`` (timing error and dropouts
act on every channel).  Labels (``mode``) are kept, except that
:func:`dropout` removes the labels of the samples it removes.  No ROS, no
clock: numpy only.

* :func:`shift_contacts` -- insole timing error: every foot-contact edge moved
  by a common shift plus per-edge Gaussian jitter (a piecewise-linear time
  warp of each foot's load whose knots are the contact edges);
* :func:`stuck_insole` -- one foot's load frozen at a value;
* :func:`zero_insole` -- one foot reads 0 N (broken cable, dead cell);
* :func:`offset_insole` -- one foot reads a constant too much or too little (an
  insole pressed in the shoe, or its zero taken with the foot loaded);
* :func:`encoder_spikes` -- single-sample spikes on one thigh angle;
* :func:`dropout` / :func:`dropouts` -- samples missing (a gap in time).

:func:`inject` applies the standard scenario of each kind in
:data:`SCENARIOS` (documented there); the harness in
:mod:`transition_detector.robustness` measures the detector against them.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Sequence

import numpy as np

from .recording import Recording

__all__ = [
    "FAULT_KINDS",
    "SCENARIOS",
    "LEGS",
    "CONTACT_THRESHOLD_N",
    "MIN_PHASE_S",
    "contact_threshold",
    "contact_edges",
    "shift_contacts",
    "stuck_insole",
    "zero_insole",
    "offset_insole",
    "encoder_spikes",
    "dropout",
    "dropouts",
    "inject",
    "fault_instances",
]

LEGS = ("left", "right")

#: The four fault kinds of the standard evaluation.
FAULT_KINDS = ("stuck_insole", "zero_insole", "encoder_spikes", "dropout")

#: Every scenario :func:`inject` knows: the four kinds plus the loaded variant of the stuck insole, dropouts
#: longer than the short ones (a bus or transport stall of a tenth to a quarter of a second) and a preloaded insole.
SCENARIOS = FAULT_KINDS + ("stuck_insole_loaded", "long_dropout", "preloaded_insole")

#: The preload of the ``preloaded_insole`` scenario (N): over the default ``contact_off_n``, so the foot never
#: reads as leaving the ground.
PRELOAD_N = 30.0

#: Default contact threshold (N) of :func:`shift_contacts`, see :func:`contact_threshold`.
CONTACT_THRESHOLD_N = 20.0

#: A stance or a swing is never made shorter than this by :func:`shift_contacts` (s).
MIN_PHASE_S = 0.040

#: Runs above (below) the threshold shorter than this are noise, not a stance (swing) (s).
_DEBOUNCE_S = 0.020


# -- validation ----------------------------------------------------------------
def _check_rec(rec: Recording) -> None:
    if not isinstance(rec, Recording):
        raise ValueError(f"rec: expected a Recording, got {type(rec).__name__}")
    if len(rec) < 2:
        raise ValueError(f"{rec.name}: a fault needs a recording of at least 2 samples, got {len(rec)}")


def _check_leg(leg: str) -> str:
    if leg not in LEGS:
        raise ValueError(f"leg: {leg!r}; allowed: left, right")
    return leg


def _finite(name: str, x) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number, got {x!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {v}")
    return v


def _nonneg(name: str, x) -> float:
    v = _finite(name, x)
    if v < 0:
        raise ValueError(f"{name}: must be >= 0, got {v:g}")
    return v


def _positive(name: str, x) -> float:
    v = _finite(name, x)
    if not v > 0:
        raise ValueError(f"{name}: must be > 0, got {v:g}")
    return v


def _in_rec(rec: Recording, name: str, t) -> float:
    v = _finite(name, t)
    t0, t1 = float(rec.t_s[0]), float(rec.t_s[-1])
    if not t0 <= v <= t1:
        raise ValueError(f"{name}: {v:g} s outside the recording [{t0:g}, {t1:g}] s of {rec.name}")
    return v


def _interval(rec: Recording, t_start_s, t_end_s) -> tuple[float, float]:
    a = _in_rec(rec, "t_start_s", t_start_s)
    b = float(rec.t_s[-1]) if t_end_s is None else _in_rec(rec, "t_end_s", t_end_s)
    if not b > a:
        raise ValueError(f"t_end_s: {b:g} s must be after t_start_s {a:g} s")
    return a, b


def _seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: expected an integer >= 0, got {seed!r}")
    return int(seed)


# -- building the result -----------------------------------------------------------
def _with(rec: Recording, entries: Sequence[dict], **arrays) -> Recording:
    """A copy of ``rec`` with ``arrays`` replaced (every array is a new one) and
    ``entries`` appended to ``meta["faults"]``."""
    cols = {
        "t_s": rec.t_s, "thigh_left_deg": rec.thigh_left_deg, "thigh_right_deg": rec.thigh_right_deg,
        "load_left_n": rec.load_left_n, "load_right_n": rec.load_right_n, "mode": rec.mode,
    }
    for k, v in arrays.items():
        cols[k] = v
    new = {k: (None if v is None else np.array(v, copy=True)) for k, v in cols.items()}
    meta = dict(rec.meta)
    meta["faults"] = [dict(e) for e in rec.meta.get("faults", [])] + [dict(e) for e in entries]
    return replace(rec, meta=meta, **new)


def _entry(kind: str, leg: str, t_start: float, t_end: float, **parameters) -> dict:
    return {"kind": kind, "leg": leg, "t_start_s": float(t_start), "t_end_s": float(t_end),
            "parameters": parameters}


def _load_attr(leg: str) -> str:
    return f"load_{leg}_n"


def _thigh_attr(leg: str) -> str:
    return f"thigh_{leg}_deg"


# -- foot contact ----------------------------------------------------------------------
def contact_threshold(load_n: np.ndarray) -> float:
    """The default contact threshold of one foot: :data:`CONTACT_THRESHOLD_N` (20 N).

    Why not 30 % of the foot's median loaded value: in the synthetic eWalk
    that is ~105 N, above a seated foot's 57-75 N, so sitting down would read
    as a toe-off and be shifted too; on the Camargo trials the unloaded foot
    reads 0 +- 0.2 N.  20 N is above the synthetic load noise (sd 5 N) except
    for rare single samples, which the 20 ms debounce of
    :func:`contact_edges` ignores, and below every real stance.  Pass
    ``threshold_n`` to :func:`shift_contacts` for another sensor.
    """
    return CONTACT_THRESHOLD_N


def contact_edges(t_s: np.ndarray, load_n: np.ndarray, threshold_n: float) -> tuple[np.ndarray, np.ndarray]:
    """Indices of heel strikes (first sample at or above ``threshold_n``) and
    toe-offs (first sample below), after a 20 ms debounce: a run above the
    threshold shorter than 20 ms is noise (not a stance), then a run below it
    inside a stance shorter than 20 ms is a dip (not a swing).  A recording
    that starts (ends) in contact has no heel strike (toe-off) there."""
    t = np.asarray(t_s, dtype=float)
    on = np.asarray(load_n, dtype=float) >= threshold_n
    n = len(on)
    if n == 0:
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    for value in (True, False):
        starts, ends = _runs(on, value)
        for s, e in zip(starts, ends):
            if value is False and (s == 0 or e == n):
                continue  # a swing at either end of the recording is not a dip
            dur = (t[e] if e < n else t[-1]) - t[s]
            if dur < _DEBOUNCE_S:
                on[s:e] = not value
    d = np.diff(on.astype(np.int8))
    return np.flatnonzero(d == 1) + 1, np.flatnonzero(d == -1) + 1


def _runs(mask: np.ndarray, value: bool) -> tuple[np.ndarray, np.ndarray]:
    m = np.concatenate([[False], mask == value, [False]]).astype(np.int8)
    d = np.diff(m)
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def _retime(t: np.ndarray, load: np.ndarray, edges: np.ndarray,
            delta: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Warp ``load`` in time so that the edge at ``t[edges[k]]`` moves to
    ``t[edges[k]] + delta[k]``, linearly in between (the first and last samples
    stay put).  Each phase (the time between two knots) keeps at least
    ``min(MIN_PHASE_S, its original length)``.  Returns the new load, the
    achieved edge times and how many edges had to be clipped."""
    t0, t1 = float(t[0]), float(t[-1])
    old = np.concatenate([[t0], t[edges], [t1]])
    want = np.concatenate([[t0], t[edges] + delta, [t1]])
    m = np.minimum(MIN_PHASE_S, np.diff(old))  # minimum length of each phase
    new = want.copy()
    for k in range(1, len(new) - 1):  # forward: each phase at least its minimum
        new[k] = max(new[k], new[k - 1] + m[k - 1])
    for k in range(len(new) - 2, 0, -1):  # backward: leave room for the rest
        new[k] = min(new[k], new[k + 1] - m[k])
    clipped = int(np.count_nonzero(np.abs(new[1:-1] - want[1:-1]) > 1e-9))
    if np.array_equal(new, old):
        return load.copy(), new[1:-1], clipped
    src = np.interp(t, new, old)  # output time -> source time (monotone piecewise linear)
    out = np.interp(src, t, load)
    return np.maximum(out, 0.0), new[1:-1], clipped


def shift_contacts(
    rec: Recording,
    shift_s: float,
    jitter_s: float = 0.0,
    seed: int = 0,
    threshold_n: float | None = None,
) -> Recording:
    """Insole timing error: every foot-contact edge moved by ``shift_s``
    (positive = contact seen later) plus per-edge Gaussian jitter of sd
    ``jitter_s``, independently per foot.  Angles and labels are untouched.

    Per foot the contact edges are found with :func:`contact_edges` at
    ``threshold_n`` (default :func:`contact_threshold`, 20 N).  The load is
    then re-timed by a monotone piecewise-linear time warp whose knots are
    the edges: each stance's load profile is moved (and, with jitter,
    stretched) so that it starts and ends at the new edge times, each swing
    likewise; values are interpolated from the original samples (so >= 0
    and no higher than a neighbour).  A shift that would leave a stance or a
    swing shorter than 40 ms (or reach past the ends of the recording) is
    clipped, so no stance vanishes and no two merge; the number of clipped
    edges is in the fault's parameters.  With a uniform shift every complete
    stance is moved rigidly, and the edges land within one sample of the
    shifted time.  Typical insole timing error: +-25 to +-150 ms.
    """
    _check_rec(rec)
    shift = _finite("shift_s", shift_s)
    jitter = _nonneg("jitter_s", jitter_s)
    seed = _seed(seed)
    if threshold_n is not None:
        threshold_n = _positive("threshold_n", threshold_n)
    t = np.asarray(rec.t_s, dtype=float)
    rng = np.random.default_rng([seed, 0x5C])
    arrays = {}
    params: dict = {"shift_s": shift, "jitter_s": jitter, "seed": seed}
    for leg in LEGS:
        load = np.asarray(getattr(rec, _load_attr(leg)), dtype=float)
        thr = contact_threshold(load) if threshold_n is None else threshold_n
        hs, to = contact_edges(t, load, thr)
        edges = np.sort(np.concatenate([hs, to]))
        delta = shift + (rng.normal(0.0, jitter, len(edges)) if jitter > 0 else np.zeros(len(edges)))
        if len(edges):
            new_load, _, clipped = _retime(t, load, edges, delta)
        else:
            new_load, clipped = load.copy(), 0
        arrays[_load_attr(leg)] = new_load
        params[leg] = {"threshold_n": thr, "heel_strikes": int(len(hs)), "toe_offs": int(len(to)),
                       "edges_clipped": clipped}
    return _with(rec, [_entry("shift_contacts", "both", t[0], t[-1], **params)], **arrays)


# -- insole faults --------------------------------------------------------------------
def _span(t: np.ndarray, a: float, b: float) -> slice:
    """Samples with a <= t <= b (b = the last sample: to the end)."""
    return slice(int(np.searchsorted(t, a, side="left")), int(np.searchsorted(t, b, side="right")))


def _insole_span(rec: Recording, leg: str, t_start_s, t_end_s) -> tuple[float, float, np.ndarray, slice]:
    """Validated ``(a, b)`` interval, a copy of that foot's load and the slice of its samples in ``[a, b]``."""
    _check_rec(rec)
    _check_leg(leg)
    a, b = _interval(rec, t_start_s, t_end_s)
    load = np.array(getattr(rec, _load_attr(leg)), dtype=float)
    return a, b, load, _span(np.asarray(rec.t_s, dtype=float), a, b)


def stuck_insole(rec: Recording, leg: str, t_start_s: float, t_end_s: float | None = None,
                 value_n: float | None = None) -> Recording:
    """That foot's load is constant from ``t_start_s`` to ``t_end_s`` (None =
    the end of the recording): ``value_n`` if given (e.g. a saturated or
    loaded reading), else the reading of the first sample at or after
    ``t_start_s``."""
    a, b, load, sl = _insole_span(rec, leg, t_start_s, t_end_s)
    if value_n is not None:
        value_n = _nonneg("value_n", value_n)
    v = float(load[sl.start]) if value_n is None else value_n
    load[sl] = v
    e = _entry("stuck_insole", leg, a, b, value_n=v, samples=sl.stop - sl.start,
               given_value=value_n is not None)
    return _with(rec, [e], **{_load_attr(leg): load})


def zero_insole(rec: Recording, leg: str, t_start_s: float, t_end_s: float | None = None) -> Recording:
    """That foot reads 0 N from ``t_start_s`` to ``t_end_s`` (None = the end)."""
    a, b, load, sl = _insole_span(rec, leg, t_start_s, t_end_s)
    load[sl] = 0.0
    e = _entry("zero_insole", leg, a, b, samples=sl.stop - sl.start)
    return _with(rec, [e], **{_load_attr(leg): load})


def offset_insole(rec: Recording, leg: str, t_start_s: float, t_end_s: float | None = None,
                  offset_n: float = PRELOAD_N) -> Recording:
    """That foot reads ``offset_n`` more (less, if negative) from ``t_start_s`` to ``t_end_s`` (None = the end):
    an insole pressed in the shoe, or one whose zero was taken with weight on it.  Readings are not clipped at
    0 N: an insole's amplifier reads below zero."""
    a, b, load, sl = _insole_span(rec, leg, t_start_s, t_end_s)
    off = _finite("offset_n", offset_n)
    if off == 0:
        raise ValueError("offset_n: must not be 0")
    load[sl] += off
    e = _entry("offset_insole", leg, a, b, offset_n=off, samples=sl.stop - sl.start)
    return _with(rec, [e], **{_load_attr(leg): load})


# -- encoder spikes -------------------------------------------------------------------
def encoder_spikes(rec: Recording, leg: str, times_s: Sequence[float] | None = None, amplitude_deg: float = 40.0,
                   every_s: float | None = None, seed: int = 0) -> Recording:
    """Single-sample spikes of ``+amplitude_deg`` on that thigh's angle, at the
    samples nearest ``times_s``, or every ``every_s`` seconds from a random
    phase in ``[0, every_s)`` (seeded); give exactly one of the two.  The
    fault's ``parameters["times_s"]`` lists the spiked samples' times."""
    _check_rec(rec)
    _check_leg(leg)
    amp = _finite("amplitude_deg", amplitude_deg)
    if amp == 0:
        raise ValueError("amplitude_deg: must not be 0")
    seed = _seed(seed)
    t = np.asarray(rec.t_s, dtype=float)
    if (times_s is None) == (every_s is None):
        raise ValueError("encoder_spikes: give exactly one of times_s and every_s")
    if every_s is not None:
        every = _positive("every_s", every_s)
        phase = float(np.random.default_rng([seed, 0xE5]).uniform(0.0, every))
        want = np.arange(t[0] + phase, t[-1] + 1e-12, every)
    else:
        if isinstance(times_s, (str, bytes)) or not hasattr(times_s, "__iter__"):
            raise ValueError(f"times_s: expected a sequence of times, got {times_s!r}")
        want = np.array([_in_rec(rec, f"times_s[{i}]", x) for i, x in enumerate(times_s)], dtype=float)
        if len(want) == 0:
            raise ValueError("times_s: empty; give at least one spike time")
    idx = np.clip(np.searchsorted(t, want), 1, len(t) - 1)
    idx = np.where(np.abs(t[idx - 1] - want) <= np.abs(t[idx] - want), idx - 1, idx)
    idx = np.unique(idx)
    theta = np.array(getattr(rec, _thigh_attr(leg)), dtype=float)
    theta[idx] += amp
    ts = [round(float(x), 6) for x in t[idx]]
    e = _entry("encoder_spikes", leg, ts[0] if ts else t[0], ts[-1] if ts else t[0],
               amplitude_deg=amp, every_s=every_s, seed=seed, times_s=ts)
    return _with(rec, [e], **{_thigh_attr(leg): theta})


# -- dropouts --------------------------------------------------------------------------
def _drop(rec: Recording, gaps: Sequence[tuple[float, float]], params: dict) -> Recording:
    t = np.asarray(rec.t_s, dtype=float)
    keep = np.ones(len(t), dtype=bool)
    entries = []
    for a, d in gaps:
        m = (t >= a) & (t < a + d)
        keep &= ~m
        entries.append(_entry("dropout", "both", a, a + d, duration_s=d, samples=int(m.sum()), **params))
    if keep.sum() < 2:
        raise ValueError(f"dropout: would leave fewer than 2 samples of {rec.name}")
    cols = {k: getattr(rec, k)[keep] for k in ("t_s", "thigh_left_deg", "thigh_right_deg", "load_left_n",
                                              "load_right_n")}
    cols["mode"] = rec.mode[keep] if rec.mode is not None else None
    return _with(rec, entries, **cols)


def dropout(rec: Recording, t_start_s: float, duration_s: float) -> Recording:
    """Remove the samples with ``t_start_s <= t < t_start_s + duration_s`` (the
    recording gets a gap in time; their labels go with them)."""
    _check_rec(rec)
    a = _in_rec(rec, "t_start_s", t_start_s)
    d = _positive("duration_s", duration_s)
    _in_rec(rec, "t_start_s + duration_s", a + d)
    return _drop(rec, [(a, d)], {})


def dropouts(rec: Recording, every_s: float, duration_s: float | tuple[float, float], seed: int = 0) -> Recording:
    """A dropout every ``every_s`` seconds from a random phase in
    ``[0, every_s)``; ``duration_s`` is a length or a ``(lo, hi)`` range drawn
    uniformly per gap (seeded).  Gaps that would run past the end are left out.
    One ``meta["faults"]`` entry per gap."""
    _check_rec(rec)
    every = _positive("every_s", every_s)
    seed = _seed(seed)
    if isinstance(duration_s, (tuple, list)):
        if len(duration_s) != 2:
            raise ValueError(f"duration_s: expected a length or a (lo, hi) pair, got {duration_s!r}")
        lo, hi = _positive("duration_s[0]", duration_s[0]), _positive("duration_s[1]", duration_s[1])
        if hi < lo:
            raise ValueError(f"duration_s: lo {lo:g} > hi {hi:g}")
    else:
        lo = hi = _positive("duration_s", duration_s)
    if hi >= every:
        raise ValueError(f"duration_s: {hi:g} s must be shorter than every_s {every:g} s")
    rng = np.random.default_rng([seed, 0xD0])
    t0, t1 = float(rec.t_s[0]), float(rec.t_s[-1])
    starts = np.arange(t0 + rng.uniform(0.0, every), t1, every)
    durs = rng.uniform(lo, hi, len(starts)) if hi > lo else np.full(len(starts), lo)
    gaps = [(float(a), float(d)) for a, d in zip(starts, durs) if a + d <= t1]
    if not gaps:
        raise ValueError(f"dropouts: {rec.name} ({rec.duration_s:g} s) is too short for a gap every {every:g} s")
    return _drop(rec, gaps, {"every_s": every, "seed": seed})


# -- standard scenarios ---------------------------------------------------------------
def inject(rec: Recording, kind: str, seed: int = 0) -> Recording:
    """The standard scenario of ``kind`` (one of :data:`SCENARIOS`), seeded:

    * ``stuck_insole``: one foot (seeded random leg) stuck at its reading at
      30 % of the recording, from 30 % to 70 % of its duration (in swing
      that is ~0 N, in stance a loaded value);
    * ``stuck_insole_loaded``: the same, stuck at that foot's median loaded
      reading (samples >= 20 N), as a saturated or jammed cell gives;
    * ``zero_insole``: one foot (seeded random leg) reads 0 N from 30 % to
      70 % of the duration;
    * ``preloaded_insole``: one foot (seeded random leg) reads
      :data:`PRELOAD_N` more from 30 % to 70 % of the duration;
    * ``encoder_spikes``: single-sample spikes of +40 deg on one thigh
      (seeded random leg) every 2 s from a random phase;
    * ``dropout``: gaps of 30-80 ms (uniform per gap) every 3 s from a random
      phase (all channels; below the default ``max_gap_s`` of 0.25 s, so the
      detector does not restart).
    * ``long_dropout``: gaps of 120-240 ms every 5 s from a random phase (all
      channels; up to the default ``max_gap_s`` they are bridged, past it the
      events restart).
    """
    _check_rec(rec)
    seed = _seed(seed)
    if kind not in SCENARIOS:
        raise ValueError(f"kind: {kind!r}; allowed: {', '.join(SCENARIOS)}")
    rng = np.random.default_rng([seed, SCENARIOS.index(kind)])
    leg = LEGS[int(rng.integers(0, 2))]
    sub = int(rng.integers(0, 2**31))
    t0, dur = float(rec.t_s[0]), rec.duration_s
    a, b = t0 + 0.3 * dur, t0 + 0.7 * dur
    if kind == "stuck_insole":
        return stuck_insole(rec, leg, a, b)
    if kind == "stuck_insole_loaded":
        load = np.asarray(getattr(rec, _load_attr(leg)), dtype=float)
        loaded = load[load >= CONTACT_THRESHOLD_N]
        value = float(np.median(loaded)) if len(loaded) else float(load.max())
        return stuck_insole(rec, leg, a, b, value_n=value)
    if kind == "zero_insole":
        return zero_insole(rec, leg, a, b)
    if kind == "preloaded_insole":
        return offset_insole(rec, leg, a, b, PRELOAD_N)
    if kind == "encoder_spikes":
        return encoder_spikes(rec, leg, amplitude_deg=40.0, every_s=2.0, seed=sub)
    if kind == "long_dropout":
        return dropouts(rec, every_s=5.0, duration_s=(0.120, 0.240), seed=sub)
    return dropouts(rec, every_s=3.0, duration_s=(0.030, 0.080), seed=sub)


def fault_instances(entry: dict) -> list[tuple[float, float]]:
    """The (start, end) times of each instance of one ``meta["faults"]`` entry
    (one per spike for ``encoder_spikes``)."""
    if entry.get("kind") == "encoder_spikes":
        return [(float(x), float(x)) for x in entry["parameters"]["times_s"]]
    return [(float(entry["t_start_s"]), float(entry["t_end_s"]))]
