"""Measurement harness: the detector against insole timing error and sensor faults.

Pure functions (numpy, matplotlib only for the picture; no ROS, no printing):

* :func:`timing_error_curve` -- false transitions and accuracy as every foot
  contact edge is moved (:func:`~transition_detector.faults.shift_contacts`)
  by a common shift, with and without per-edge jitter, and by jitter alone;
  :func:`curve_table` and :func:`plot_curve` present it;
* :func:`fault_table` -- each standard fault scenario
  (:func:`~transition_detector.faults.inject`) against the clean replay of
  the same recording: transitions added and lost, accuracy, and, when the
  detector reports faults (``det.active_faults``), how long it takes to
  report each one; :func:`fault_markdown` presents it;
* :func:`run_robustness` -- both on the Camargo trials and a synthetic
  held-out population, written to an output folder.

``recordings`` is a mapping ``data set name -> recordings`` (or a plain
sequence, taken as one data set called ``recordings``).  ``make_detector`` is
called for a fresh detector per replay.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

from . import faults as F
from ._atomic import atomic_write
from .evaluation import DEFAULT_WINDOW, merge_scores, replay, score, write_json_atomic
from .modes import TRANSITIONS, Transition
from .recording import Recording

__all__ = [
    "DEFAULT_SHIFTS_S",
    "DEFAULT_JITTER_S",
    "DEFAULT_JITTER_ONLY_S",
    "CAMARGO_DIR",
    "timing_error_curve",
    "curve_table",
    "plot_curve",
    "fault_table",
    "fault_markdown",
    "expected_fault_name",
    "run_robustness",
]

#: Contact-edge shifts of the timing curve (s; positive = contact seen later).
DEFAULT_SHIFTS_S = (-0.15, -0.1, -0.05, -0.025, 0.0, 0.025, 0.05, 0.1, 0.15)
#: Per-edge jitter sds combined with every shift (s).
DEFAULT_JITTER_S = (0.0, 0.025, 0.05)
#: Jitter-only perturbations (shift 0) (s).
DEFAULT_JITTER_ONLY_S = (0.025, 0.05, 0.1, 0.15)
#: Where the Camargo trials live (``<repo>/../shared/data/camargo_gt21``).
CAMARGO_DIR = Path(__file__).resolve().parents[2] / "shared" / "data" / "camargo_gt21"

_ABBR = {"sit": "Sit", "walk": "W", "stair_ascent": "SA", "stair_descent": "SD"}
_NAMES = [t.name for t in TRANSITIONS]

Progress = Callable[..., None] | None


def _short(name: str) -> str:
    a, b = name.split("_to_")
    return f"{_ABBR.get(a, a)}\u2192{_ABBR.get(b, b)}"


def _datasets(recordings) -> dict[str, list[Recording]]:
    if isinstance(recordings, Recording):
        recordings = [recordings]
    if isinstance(recordings, Mapping):
        out = {str(k): list(v) for k, v in recordings.items()}
    else:
        out = {"recordings": list(recordings)}
    if not out or not any(out.values()):
        raise ValueError("recordings: no recordings given")
    for name, recs in out.items():
        for r in recs:
            if not isinstance(r, Recording):
                raise ValueError(f"recordings[{name!r}]: expected Recording, got {type(r).__name__}")
    return {k: v for k, v in out.items() if v}


def _subseed(*parts: int) -> int:
    return int(np.random.SeedSequence([int(p) for p in parts]).generate_state(1)[0])


def _num(x, digits: int = 4):
    if x is None:
        return None
    x = float(x)
    return None if math.isnan(x) or math.isinf(x) else round(x, digits)


def _tick(progress: Progress, done: int, total: int, item: str) -> None:
    if progress is not None:
        progress(done, total, item)


# -- timing error ------------------------------------------------------------------------
def _perturbations(shifts, jitters, jitter_only) -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for j in jitters:
        for s in shifts:
            if (float(s), float(j)) not in out:
                out.append((float(s), float(j)))
    for j in jitter_only:
        if (0.0, float(j)) not in out:
            out.append((0.0, float(j)))
    return out


def _kind(shift: float, jitter: float) -> str:
    if shift == 0 and jitter == 0:
        return "none"
    if jitter == 0:
        return "shift"
    return "jitter" if shift == 0 else "shift+jitter"


def _score_row(sc) -> dict:
    per = {}
    false_by = {}
    for name in _NAMES + [n for n in sc.per if n not in _NAMES]:
        ts = sc.per.get(name)
        if ts is None:
            continue
        per[name] = {"labelled": ts.labelled, "detected": ts.detected, "accuracy_pct": _num(ts.accuracy, 2),
                     "false": ts.false}
        if ts.false:
            false_by[name] = ts.false
    labelled = sum(s.labelled for s in sc.per.values())
    detected = sum(s.detected for s in sc.per.values())
    return {
        "recordings": sc.recordings,
        "duration_s": round(sc.duration_s, 3),
        "steady_s": round(sc.steady_s, 3),
        "false": sc.total_false,
        "false_per_hour": _num(sc.false_per_hour, 2),
        "labelled": labelled,
        "detected": detected,
        "accuracy_pct": _num(100.0 * detected / labelled, 2) if labelled else None,
        "steady_accuracy_pct": _num(sc.steady_accuracy, 3),
        "per_transition": per,
        "false_by_transition": false_by,
    }


def timing_error_curve(
    recordings,
    make_detector: Callable[[], object],
    shifts_s: Sequence[float] = DEFAULT_SHIFTS_S,
    jitter_s: Sequence[float] = DEFAULT_JITTER_S,
    window: tuple[float, float] = DEFAULT_WINDOW,
    seed: int = 0,
    progress: Progress = None,
    jitter_only_s: Sequence[float] = DEFAULT_JITTER_ONLY_S,
) -> list[dict]:
    """Replay every recording after :func:`~transition_detector.faults.shift_contacts`
    for every ``(shift, jitter)`` in ``shifts_s x jitter_s`` and every
    jitter-only sd in ``jitter_only_s``, each through a fresh
    ``make_detector()`` (:func:`~transition_detector.evaluation.replay`,
    scored by :func:`~transition_detector.evaluation.score` with ``window``).

    One row per data set and perturbation: ``dataset``, ``perturbation``
    (``none``/``shift``/``jitter``/``shift+jitter``), ``shift_s``,
    ``jitter_s``, ``false``, ``false_per_hour``, ``labelled``, ``detected``,
    ``accuracy_pct`` (None when nothing is labelled), ``per_transition``
    (labelled, detected, accuracy, false per transition),
    ``false_by_transition``, ``steady_accuracy_pct``, ``edges`` and
    ``edges_clipped`` (contact edges moved, and those clipped to keep 40 ms
    phases), ``recordings``, ``duration_s``, ``steady_s``.  A recording's
    jitter draws are the same standard normals at every sd and shift (seeded
    by ``seed`` and its position), so the rows differ only by the size of the
    perturbation.
    """
    data = _datasets(recordings)
    perts = _perturbations(shifts_s, jitter_s, jitter_only_s)
    total = len(perts) * sum(len(v) for v in data.values())
    done = 0
    rows = []
    for di, (ds, recs) in enumerate(data.items()):
        for shift, jitter in perts:
            scores = []
            edges = clipped = 0
            for ri, rec in enumerate(recs):
                moved = F.shift_contacts(rec, shift, jitter_s=jitter, seed=_subseed(seed, di, ri))
                p = moved.meta["faults"][-1]["parameters"]
                for leg in F.LEGS:
                    edges += p[leg]["heel_strikes"] + p[leg]["toe_offs"]
                    clipped += p[leg]["edges_clipped"]
                rep = replay(moved, make_detector())
                scores.append(score(moved, rep.transitions, rep.mode, window))
                done += 1
                _tick(progress, done, total, f"{ds} shift {shift * 1e3:+.0f} ms jitter {jitter * 1e3:.0f} ms")
            row = {"dataset": ds, "perturbation": _kind(shift, jitter), "shift_s": shift, "jitter_s": jitter}
            row.update(_score_row(merge_scores(scores)))
            row["edges"] = edges
            row["edges_clipped"] = clipped
            rows.append(row)
    return rows


def _fmt(x, digits: int = 1) -> str:
    return "-" if x is None else f"{x:.{digits}f}"


def curve_table(rows: Sequence[dict]) -> str:
    """The timing-error rows as a markdown table (per-transition accuracy in %)."""
    head = ["data set", "perturbation", "shift ms", "jitter sd ms", "false", "false/h", "acc %", "det/lab"]
    head += [f"{_short(n)} %" for n in _NAMES] + ["false by transition"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for r in rows:
        per = r.get("per_transition", {})
        cells = [r["dataset"], r["perturbation"], f"{r['shift_s'] * 1e3:+.0f}", f"{r['jitter_s'] * 1e3:.0f}",
                 str(r["false"]), _fmt(r["false_per_hour"], 1), _fmt(r["accuracy_pct"], 1),
                 f"{r['detected']}/{r['labelled']}"]
        for n in _NAMES:
            p = per.get(n)
            cells.append(_fmt(p["accuracy_pct"], 0) if p and p["labelled"] else "-")
        fb = r.get("false_by_transition", {})
        cells.append(", ".join(f"{_short(k)} {v}" for k, v in fb.items()) or "-")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def plot_curve(rows: Sequence[dict], png_path) -> Path:
    """False transitions against the shift (one line per data set; solid: no
    jitter, dashed/dotted: with jitter), accuracy against the shift, and false
    transitions against jitter alone.  Written atomically (Agg backend)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plotting import save_figure

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6))
    styles = ["-", "--", ":", "-."]
    datasets = list(dict.fromkeys(r["dataset"] for r in rows))
    colors = {ds: f"C{i}" for i, ds in enumerate(datasets)}
    grid_j = sorted({r["jitter_s"] for r in rows if r["perturbation"] in ("none", "shift", "shift+jitter")})
    for ds in datasets:
        dur_h = next(r["duration_s"] for r in rows if r["dataset"] == ds) / 3600.0
        for k, j in enumerate(grid_j):
            sel = sorted((r for r in rows if r["dataset"] == ds and r["jitter_s"] == j
                          and r["perturbation"] != "jitter"), key=lambda r: r["shift_s"])
            sel = [r for r in sel if r["perturbation"] in ("none", "shift", "shift+jitter")]
            if len(sel) < 1:
                continue
            x = [r["shift_s"] * 1e3 for r in sel]
            label = f"{ds} ({dur_h:.2f} h)" + (f", jitter {j * 1e3:.0f} ms" if j else "")
            ax[0].plot(x, [r["false"] for r in sel], styles[k % 4], marker="o", ms=3, color=colors[ds], label=label)
            acc = [r["accuracy_pct"] for r in sel]
            if any(a is not None for a in acc):
                ax[1].plot(x, [math.nan if a is None else a for a in acc], styles[k % 4], marker="o", ms=3,
                           color=colors[ds], label=label)
        jit = sorted((r for r in rows if r["dataset"] == ds and r["shift_s"] == 0), key=lambda r: r["jitter_s"])
        if len(jit) > 1:
            ax[2].plot([r["jitter_s"] * 1e3 for r in jit], [r["false"] for r in jit], "-", marker="o", ms=3,
                       color=colors[ds], label=ds)
    ax[0].set_xlabel("contact edge shift (ms, + = contact seen later)")
    ax[0].set_ylabel("false transitions")
    ax[0].set_title("false transitions vs shift")
    ax[1].set_xlabel("contact edge shift (ms)")
    ax[1].set_ylabel("accuracy (%)")
    ax[1].set_title("accuracy vs shift (labelled data sets)")
    ax[2].set_xlabel("per-edge jitter sd (ms), no shift")
    ax[2].set_ylabel("false transitions")
    ax[2].set_title("false transitions vs jitter")
    for a in ax:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, png_path, dpi=110)


# -- faults -------------------------------------------------------------------------------
def expected_fault_name(entry: dict) -> str:
    """The ``det.active_faults`` name that reports one ``meta["faults"]`` entry:
    ``insole_<leg>_stuck``, ``insole_<leg>_zero``, ``insole_<leg>_preloaded``, ``insole_<leg>_negative``,
    ``encoder_<leg>_spike`` or ``dropout``.  An insole stuck below the default ``contact_off_n`` (the stuck
    scenario starting in a swing: ~0 N) reads as a zero one, and is reported as one.  An offset insole is
    preloaded from ``contact_off_n`` up and negative from ``-load_negative_tolerance_n`` down; between the two it
    has no name (ValueError)."""
    from .config import PARAMETERS

    kind, leg = entry["kind"], entry.get("leg")
    if kind == "stuck_insole":
        value = entry.get("parameters", {}).get("value_n")
        if value is not None and value < PARAMETERS["contact_off_n"].default:
            return f"insole_{leg}_zero"
        return f"insole_{leg}_stuck"
    if kind == "zero_insole":
        return f"insole_{leg}_zero"
    if kind == "offset_insole":
        off = entry["parameters"]["offset_n"]
        if off >= PARAMETERS["contact_off_n"].default:
            return f"insole_{leg}_preloaded"
        if off <= -PARAMETERS["load_negative_tolerance_n"].default:
            return f"insole_{leg}_negative"
        raise ValueError(f"an insole offset by {off:g} N reads within the contact and negative-load tolerances: "
                         "no fault name")
    if kind == "encoder_spikes":
        return f"encoder_{leg}_spike"
    if kind == "dropout":
        return "dropout"
    raise ValueError(f"no fault name for kind {kind!r}")


class _Run:
    __slots__ = ("transitions", "mode", "log", "fault_counts", "rejected", "reporting")

    def __init__(self, transitions, mode, log, fault_counts, rejected, reporting):
        self.transitions = transitions
        self.mode = mode
        self.log = log  # [(t_s, active_faults tuple)] at each change
        self.fault_counts = fault_counts
        self.rejected = rejected
        self.reporting = reporting


def _watch(rec: Recording, det) -> _Run:
    """Replay ``rec`` through ``det`` (public attributes only), logging
    ``det.active_faults`` whenever it changes."""
    det.reset()
    reporting = getattr(det, "active_faults", None) is not None
    n = len(rec)
    mode = np.empty(n, dtype=np.int8)
    out: list[Transition] = []
    log: list[tuple[float, tuple]] = []
    update = det.update
    last: tuple = ()
    i = 0
    if reporting:
        for row in rec.rows():
            tr = update(*row)
            if tr is not None:
                out.append(tr)
            mode[i] = det.mode
            af = det.active_faults
            if af is not last and af != last:
                last = af
                log.append((row[0], tuple(af)))
            i += 1
    else:
        for row in rec.rows():
            tr = update(*row)
            if tr is not None:
                out.append(tr)
            mode[i] = det.mode
            i += 1
    counts = getattr(det, "fault_counts", None)
    return _Run(out, mode, log, dict(counts) if counts is not None else None,
                dict(getattr(det, "rejected", {}) or {}), reporting)


def _activations(log) -> dict[str, int]:
    """How many times each name became active."""
    out: dict[str, int] = {}
    prev: tuple = ()
    for _, af in log:
        for name in af:
            if name not in prev:
                out[name] = out.get(name, 0) + 1
        prev = af
    return out


def _latency(log, t_s: np.ndarray, name: str, start: float, end: float, bound: float):
    """(report latency from ``start``, clearing time after ``end``, already
    active at ``start``) of ``name``: the first sample at or after ``start``
    (and before ``bound``) where it is active, and how long after ``end`` it
    stays active (None if never reported, or never cleared)."""
    active = False
    rep_t = None
    for t, af in log:
        if t >= start:
            break
        active = name in af
    if active:
        k = int(np.searchsorted(t_s, start))
        rep_t = float(t_s[k]) if k < len(t_s) else None
    else:
        for t, af in log:
            if t < start:
                continue
            if t >= bound:
                break
            if name in af:
                rep_t = t
                break
    if rep_t is None:
        return None, None, active
    clear = None
    state = False
    for t, af in log:
        if t <= end:
            state = name in af
            continue
        if state and name not in af:
            clear = t - end
            break
        state = name in af
    return rep_t - start, clear, active


def _match(a: Sequence[Transition], b: Sequence[Transition], tol: float) -> tuple[list, list]:
    """Greedy in time order: the transitions of ``b`` with no same-named one of
    ``a`` within ``tol`` seconds, and those of ``a`` left unmatched."""
    used = [False] * len(a)
    extra = []
    for d in b:
        hit = None
        for j, c in enumerate(a):
            if not used[j] and c.source == d.source and c.target == d.target and abs(c.t_s - d.t_s) <= tol:
                hit = j
                break
        if hit is None:
            extra.append(d)
        else:
            used[hit] = True
    return extra, [c for j, c in enumerate(a) if not used[j]]


def _tr(rec: Recording, tr: Transition) -> dict:
    return {"recording": rec.name, "transition": tr.name, "t_s": round(tr.t_s, 4), "leg": tr.leg,
            "feature": tr.feature, "value": _num(tr.value, 3)}


def _add(acc: dict, d: dict | None) -> None:
    for k, v in (d or {}).items():
        acc[k] = acc.get(k, 0) + int(v)


class _Ticker:
    """Counts finished replays and reports each to ``progress``."""

    def __init__(self, progress: Progress, total: int):
        self.progress = progress
        self.total = total
        self.done = 0

    def __call__(self, item: str) -> None:
        self.done += 1
        _tick(self.progress, self.done, self.total, item)


@dataclass
class _FaultTally:
    """What the faulted replays of one data set and fault kind add up to."""

    scores: list = field(default_factory=list)
    clean_scores: list = field(default_factory=list)
    added: list = field(default_factory=list)
    lost: list = field(default_factory=list)
    latencies: list = field(default_factory=list)
    step_latencies: list = field(default_factory=list)  # from the first step at or after the start (None: none)
    clears: list = field(default_factory=list)
    scenarios: list = field(default_factory=list)
    already_active: int = 0
    reports: dict = field(default_factory=dict)
    counts: dict = field(default_factory=dict)
    rejected: dict = field(default_factory=dict)
    reporting: bool = True
    instances: int = 0


def _clean_replays(ds: str, recs: Sequence[Recording], make_detector, window, tick: _Ticker) -> list[tuple]:
    """(run, score) of each recording replayed without faults."""
    clean = []
    for rec in recs:
        run = _watch(rec, make_detector())
        clean.append((run, score(rec, run.transitions, run.mode, window)))
        tick(f"{ds} clean {rec.name}")
    return clean


def _tally_faulted_replay(tally: _FaultTally, rec: Recording, bad: Recording, run: _Run, clean_replay, window,
                          match_tolerance_s: float) -> None:
    """Add one faulted replay ``run`` of ``bad`` (``rec`` with faults injected)
    to ``tally``, compared with ``clean_replay``, the clean ``(run, score)`` of ``rec``."""
    crun, csc = clean_replay
    tally.reporting = tally.reporting and run.reporting
    tally.scores.append(score(bad, run.transitions, run.mode, window))
    tally.clean_scores.append(csc)
    ex, lo = _match(crun.transitions, run.transitions, match_tolerance_s)
    tally.added += [_tr(bad, t) for t in ex]
    tally.lost += [_tr(rec, t) for t in lo]
    _add(tally.reports, _activations(run.log))
    _add(tally.counts, run.fault_counts)
    _add(tally.rejected, run.rejected)
    new = bad.meta["faults"][len(rec.meta.get("faults", [])):]
    _tally_report_latencies(tally, run, bad, new, rec)
    tally.scenarios += [_scenario(rec, e) for e in new]


def _tally_report_latencies(tally: _FaultTally, run: _Run, bad: Recording, new: list[dict],
                            rec: Recording) -> None:
    """Count the instances of the ``new`` fault entries and, when the detector
    reports faults, each instance's report latency and clearing time.  For an insole fault also the latency
    after the first step at or after its start (:func:`_first_step`): before it, a still foot's insole reads
    what a stuck or dead one reads."""
    spans = [(e, s, en) for e in new for s, en in F.fault_instances(e)]
    tally.instances += len(spans)
    if not run.reporting:
        return
    for k, (e, s, en) in enumerate(spans):
        bound = spans[k + 1][1] if k + 1 < len(spans) else math.inf
        la, cl, pre = _latency(run.log, bad.t_s, expected_fault_name(e), s, en, bound)
        tally.latencies.append(_num(la))
        if e["kind"] in ("stuck_insole", "zero_insole", "offset_insole"):
            step = _first_step(rec, s, en)
            tally.step_latencies.append(None if la is None or step is None else _num(max(0.0, s + la - step)))
        tally.already_active += bool(pre)
        if cl is not None:
            tally.clears.append(cl)


def _first_step(rec: Recording, start: float, end: float) -> float | None:
    """The first toe-off of either foot in the clean ``rec`` at or after ``start`` and before ``end`` (None: the
    wearer did not step), from its loads at :func:`~transition_detector.faults.contact_threshold`."""
    t = np.asarray(rec.t_s, dtype=float)
    first = math.inf
    for load in (rec.load_left_n, rec.load_right_n):
        load = np.asarray(load, dtype=float)
        _, offs = F.contact_edges(t, load, F.contact_threshold(load))
        later = offs[t[offs] >= start]
        if len(later) and t[later[0]] < min(first, end):
            first = float(t[later[0]])
    return None if first == math.inf else first


def _scenario(rec: Recording, e: dict) -> dict:
    """One injected ``meta["faults"]`` entry as listed in a row's ``scenarios``."""
    return {"recording": rec.name, "kind": e["kind"], "leg": e["leg"],
            "t_start_s": round(e["t_start_s"], 4), "t_end_s": round(e["t_end_s"], 4),
            "instances": len(F.fault_instances(e)),
            **({"value_n": round(e["parameters"]["value_n"], 2)} if "value_n" in e["parameters"] else {})}


def _fault_row(ds: str, kind: str, n_recordings: int, tally: _FaultTally, clean_reports: dict) -> dict:
    """The :func:`fault_table` row of one data set and fault kind."""
    sc, cs = _score_row(merge_scores(tally.scores)), _score_row(merge_scores(tally.clean_scores))
    lat, clears, reporting = tally.latencies, tally.clears, tally.reporting
    got = [x for x in lat if x is not None]
    steps = [x for x in tally.step_latencies if x is not None]
    return {
        "dataset": ds,
        "kind": kind,
        "recordings": n_recordings,
        "instances": tally.instances,
        "labelled": sc["labelled"],
        "detected_clean": cs["detected"],
        "detected": sc["detected"],
        "accuracy_clean_pct": cs["accuracy_pct"],
        "accuracy_pct": sc["accuracy_pct"],
        "false_clean": cs["false"],
        "false": sc["false"],
        "false_added": sc["false"] - cs["false"],
        "false_by_transition": sc["false_by_transition"],
        "added": len(tally.added),
        "lost": len(tally.lost),
        "added_transitions": tally.added,
        "lost_transitions": tally.lost,
        "steady_accuracy_clean_pct": cs["steady_accuracy_pct"],
        "steady_accuracy_pct": sc["steady_accuracy_pct"],
        "reporting": reporting,
        "reported": len(got) if reporting else None,
        "latencies_s": lat if reporting else None,
        "latency_median_s": _num(statistics.median(got)) if reporting and got else None,
        "latency_max_s": _num(max(got)) if reporting and got else None,
        "step_latencies_s": tally.step_latencies if reporting and tally.step_latencies else None,
        "step_latency_median_s": _num(statistics.median(steps)) if reporting and steps else None,
        "step_latency_max_s": _num(max(steps)) if reporting and steps else None,
        "already_active": tally.already_active if reporting else None,
        "cleared": len(clears) if reporting else None,
        "clear_median_s": _num(statistics.median(clears)) if reporting and clears else None,
        "fault_reports": tally.reports if reporting else None,
        "clean_fault_reports": clean_reports if reporting else None,
        "fault_counts": tally.counts if reporting else None,
        "rejected": tally.rejected,
        "scenarios": tally.scenarios,
    }


def fault_table(
    recordings,
    make_detector: Callable[[], object],
    kinds: Sequence[str] = F.FAULT_KINDS,
    seed: int = 0,
    window: tuple[float, float] = DEFAULT_WINDOW,
    progress: Progress = None,
    match_tolerance_s: float = 0.5,
) -> list[dict]:
    """Inject each scenario of ``kinds`` (:func:`~transition_detector.faults.inject`,
    seeded per recording from ``seed``) into each recording, replay it through
    a fresh ``make_detector()`` and compare with the clean replay.

    One row per data set and kind: ``accuracy_clean_pct``/``accuracy_pct``,
    ``false_clean``/``false`` (scored false transitions), ``added``
    (transitions of the faulted run with no same transition within
    ``match_tolerance_s`` in the clean run; listed in ``added_transitions``),
    ``lost`` (the reverse), ``steady_accuracy_clean_pct``/``steady_accuracy_pct``,
    ``instances`` (fault instances: one per stuck/zero interval, spike or
    gap), ``rejected`` (the detector's rejected-sample counters).

    Fault reporting, when the detector exposes ``active_faults`` (a tuple
    of names; ``reporting`` is False and these are None otherwise):
    ``reported`` (instances whose :func:`expected_fault_name` became active
    at or after the fault's start and before the next instance's start),
    ``latencies_s`` per instance (None = never), ``latency_median_s``,
    ``latency_max_s``, for insole faults ``step_latencies_s`` / ``step_latency_median_s`` /
    ``step_latency_max_s`` (the same, counted from the wearer's first toe-off at or after the start: a fault
    that begins under a seated or standing wearer cannot show before a foot leaves the ground; None where the
    wearer did not step before it ended), ``already_active`` (instances whose name was already
    active when they started: latency 0, e.g. a latched report),
    ``cleared`` and ``clear_median_s`` (instances whose name went inactive
    after the fault ended, and the median time it took), ``fault_reports`` (activations per name in the
    faulted runs), ``clean_fault_reports`` (activations in the clean runs:
    false alarms) and ``fault_counts`` (``det.fault_counts`` summed).  A
    dropout's latency includes the gap itself: no sample arrives before it ends.
    """
    data = _datasets(recordings)
    for k in kinds:
        if k not in F.SCENARIOS:
            raise ValueError(f"kinds: {k!r}; allowed: {', '.join(F.SCENARIOS)}")
    tick = _Ticker(progress, (len(kinds) + 1) * sum(len(v) for v in data.values()))
    rows = []
    for di, (ds, recs) in enumerate(data.items()):
        clean = _clean_replays(ds, recs, make_detector, window, tick)
        clean_reports: dict[str, int] = {}
        for run, _ in clean:
            _add(clean_reports, _activations(run.log))
        for kind in kinds:
            tally = _FaultTally()
            for ri, rec in enumerate(recs):
                bad = F.inject(rec, kind, seed=_subseed(seed, di, ri))
                run = _watch(bad, make_detector())
                _tally_faulted_replay(tally, rec, bad, run, clean[ri], window, match_tolerance_s)
                tick(f"{ds} {kind} {rec.name}")
            rows.append(_fault_row(ds, kind, len(recs), tally, clean_reports))
    return rows


def fault_markdown(rows: Sequence[dict], max_listed: int = 12) -> str:
    """The fault rows as a markdown table, then the added transitions."""
    head = ["data set", "fault", "rec", "instances", "acc % clean \u2192 faulted", "false clean \u2192 faulted",
            "added", "lost", "steady acc % clean \u2192 faulted", "reported (already active)",
            "latency median / max s", "after the first step: median / max s", "cleared (median s)",
            "names reported (faulted)", "false alarms (clean)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for r in rows:
        if r["reporting"]:
            rep = f"{r['reported']}/{r['instances']} ({r['already_active']})"
            latency = f"{_fmt(r['latency_median_s'], 3)} / {_fmt(r['latency_max_s'], 3)}"
            stepped = (f"{_fmt(r['step_latency_median_s'], 3)} / {_fmt(r['step_latency_max_s'], 3)}"
                       if r.get("step_latencies_s") else "-")
            cleared = f"{r['cleared']} ({_fmt(r['clear_median_s'], 3)})"
            alarms = ", ".join(f"{k} {v}" for k, v in (r["clean_fault_reports"] or {}).items()) or "0"
            names = ", ".join(f"{k} {v}" for k, v in sorted((r["fault_reports"] or {}).items())) or "-"
        else:
            rep, latency, stepped, cleared, alarms, names = "n/a", "n/a", "n/a", "n/a", "n/a", "n/a"
        cells = [r["dataset"], r["kind"], str(r["recordings"]), str(r["instances"]),
                 f"{_fmt(r['accuracy_clean_pct'])} \u2192 {_fmt(r['accuracy_pct'])}",
                 f"{r['false_clean']} \u2192 {r['false']}", str(r["added"]), str(r["lost"]),
                 f"{_fmt(r['steady_accuracy_clean_pct'], 2)} \u2192 {_fmt(r['steady_accuracy_pct'], 2)}",
                 rep, latency, stepped, cleared, names, alarms]
        lines.append("| " + " | ".join(cells) + " |")
    if not all(r["reporting"] for r in rows):
        lines.append("")
        lines.append("n/a: the detector does not expose `active_faults`, so report latency cannot be measured.")
    extra = [r for r in rows if r["added_transitions"]]
    if extra:
        lines += ["", "Transitions added by a fault (not in the clean replay within the match tolerance):", ""]
        for r in extra:
            items = r["added_transitions"]
            shown = "; ".join(f"{a['recording']} {_short(a['transition'])} {a['t_s']:.2f} s "
                              f"({a['feature']}={a['value']})" for a in items[:max_listed])
            more = f"; ... {len(items) - max_listed} more" if len(items) > max_listed else ""
            lines.append(f"* {r['dataset']} / {r['kind']}: {shown}{more}")
    return "\n".join(lines)


# -- the whole run -----------------------------------------------------------------------
def _default_detector():
    from .config import load_config
    from .detector import Detector

    cfg = load_config()
    return lambda: Detector(cfg)


def _camargo_paths(camargo_paths: Iterable[str | Path] | None) -> list[Path]:
    """The given trial paths, or (None) every trial in :data:`CAMARGO_DIR`, none if absent."""
    if camargo_paths is None:
        camargo_paths = sorted((CAMARGO_DIR / "ik").glob("*.mat")) if (CAMARGO_DIR / "ik").is_dir() else []
    return [Path(p) for p in camargo_paths]


def _timed(fn, *args, **kwargs):
    """(``fn(*args, **kwargs)``, the seconds it took)."""
    t0 = time.perf_counter()
    return fn(*args, **kwargs), time.perf_counter() - t0


def _load_datasets(camargo_paths: Sequence[Path], synthetic_n: int, seed: int,
                   recording_paths: Sequence[Path] = ()) -> dict[str, list[Recording]]:
    """The ``camargo``, ``synthetic`` and ``recordings`` data sets (each only if non-empty; in that order, so
    that adding recordings leaves the other two sets' seeded perturbations as they were)."""
    from .camargo import read_camargo
    from .sources import load_input, synthetic_population

    if isinstance(synthetic_n, bool) or not isinstance(synthetic_n, int) or synthetic_n < 0:
        raise ValueError(f"synthetic_n: expected an integer >= 0, got {synthetic_n!r}")
    data: dict[str, list[Recording]] = {}
    if camargo_paths:
        data["camargo"] = [read_camargo(p) for p in camargo_paths]
    if synthetic_n:
        data["synthetic"] = list(synthetic_population(synthetic_n, seed))
    if recording_paths:
        data["recordings"] = [load_input(Path(p)) for p in recording_paths]
        for p, rec in zip(recording_paths, data["recordings"]):
            if rec.mode is None:  # every detection would count as false
                raise ValueError(f"{p}: no labels (a mode column): robustness scores against the labels")
    if not data:
        raise ValueError("run_robustness: no recordings (no Camargo trials found and synthetic_n = 0)")
    return data


def _dataset_summary(data: Mapping[str, Sequence[Recording]]) -> dict[str, dict]:
    """Per data set: recording names, total duration, samples and labelled transitions."""
    return {ds: {"recordings": [r.name for r in recs], "duration_s": round(sum(r.duration_s for r in recs), 3),
                 "samples": int(sum(len(r) for r in recs)),
                 "labelled_transitions": int(sum(len(r.changes()) for r in recs))}
            for ds, recs in data.items()}


def _intro(config_source, window: tuple[float, float], seed: int, sets: Mapping[str, dict]) -> str:
    """The paragraph that opens both markdown reports."""
    return (f"Detector config: `{config_source}`; window -{window[0]:g} s / +{window[1]:g} s; seed {seed}.  "
            + "; ".join(f"{ds}: {len(v['recordings'])} recordings, {v['duration_s'] / 60:.1f} min, "
                        f"{v['labelled_transitions']} labelled transitions" for ds, v in sets.items()) + ".")


def _write_reports(out: Path, intro: str, ctable: str, ftable: str, curve: Sequence[dict]) -> dict[str, str]:
    """Write ``timing_curve.md``, ``timing_curve.png`` and ``faults.md``; their paths."""
    return {
        "timing_curve_md": str(atomic_write(out / "timing_curve.md",
                                            "# Contact timing error\n\n" + intro + "\n\n"
                                            "Every foot-contact edge moved by the shift (+ = contact seen later), "
                                            "plus per-edge Gaussian jitter; `faults.shift_contacts`.\n\n"
                                            + ctable + "\n")),
        "timing_curve_png": str(plot_curve(curve, out / "timing_curve.png")),
        "faults_md": str(atomic_write(out / "faults.md", "# Sensor faults\n\n" + intro + "\n\n"
                                      "Scenarios: `faults.inject` (30-70 % stuck/zero insole, or one preloaded "
                                      f"by {F.PRELOAD_N:g} N, +40 deg spikes every 2 s, 30-80 ms dropouts every 3 s, "
                                      "long dropouts of 120-240 ms every 5 s).\n\n" + ftable + "\n")),
    }


def run_robustness(
    camargo_paths: Iterable[str | Path] | None = None,
    synthetic_n: int = 10,
    seed: int = 1000,
    out_dir: str | Path = "out/robustness",
    make_detector: Callable[[], object] | None = None,
    shifts_s: Sequence[float] = DEFAULT_SHIFTS_S,
    jitter_s: Sequence[float] = DEFAULT_JITTER_S,
    jitter_only_s: Sequence[float] = DEFAULT_JITTER_ONLY_S,
    kinds: Sequence[str] = F.SCENARIOS,
    window: tuple[float, float] = DEFAULT_WINDOW,
    progress: Progress = None,
    recording_paths: Sequence[str | Path] = (),
) -> dict:
    """Timing curve and fault table on the Camargo trials (``camargo_paths``:
    their ``ik/*.mat`` files; None = every trial in :data:`CAMARGO_DIR`, none
    if absent; ``[]`` = skip), ``synthetic_n`` synthetic subjects
    (:func:`~transition_detector.sources.synthetic_population` with ``seed``,
    held out from training's seed 0) and any other labelled recordings
    (``recording_paths``: CSV files or bags, read by
    :func:`~transition_detector.sources.load_input`; the data set
    ``recordings``).  ``make_detector`` defaults to the packaged configuration
    (``Detector.from_yaml()``, read once).

    Writes ``timing_curve.md``, ``timing_curve.png``, ``faults.md`` and
    ``robustness.json`` (every number) into ``out_dir`` and returns the same
    data as a dict (``datasets``, ``timing_curve``, ``faults``, ``seconds``,
    ``files``, ``timing_table``, ``fault_table``).
    """
    t_all = time.perf_counter()
    make = make_detector or _default_detector()
    data, t_load = _timed(_load_datasets, _camargo_paths(camargo_paths), synthetic_n, seed, recording_paths)
    curve, t_curve = _timed(timing_error_curve, data, make, shifts_s=shifts_s, jitter_s=jitter_s, window=window,
                            seed=seed, progress=progress, jitter_only_s=jitter_only_s)
    frows, t_faults = _timed(fault_table, data, make, kinds=kinds, seed=seed, window=window, progress=progress)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    probe = make()
    config_source = getattr(getattr(probe, "config", None), "source", None)
    sets = _dataset_summary(data)
    intro = _intro(config_source, window, seed, sets)
    ctable = curve_table(curve)
    ftable = fault_markdown(frows)
    files = _write_reports(out, intro, ctable, ftable, curve)
    seconds = {"load": round(t_load, 2), "timing_curve": round(t_curve, 2), "faults": round(t_faults, 2)}
    files["json"] = str(out / "robustness.json")
    seconds["total"] = round(time.perf_counter() - t_all, 2)
    result = {"config": config_source, "window_s": list(window), "seed": seed, "datasets": sets,
              "fault_reporting": bool(getattr(probe, "active_faults", None) is not None), "timing_curve": curve,
              "faults": frows, "seconds": seconds, "files": files}
    write_json_atomic(_clean_json(result), out / "robustness.json")
    result["timing_table"] = ctable
    result["fault_table"] = ftable
    return result


def _clean_json(x):
    if isinstance(x, dict):
        return {str(k): _clean_json(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean_json(v) for v in x]
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return None if not math.isfinite(float(x)) else float(x)
    return x
