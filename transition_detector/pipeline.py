"""The command pipelines as functions that return data: train, evaluate, crossval, simulate, the offline demo.

The command line (:mod:`transition_detector.cli`) parses arguments, calls these and prints what
:mod:`transition_detector.reporting` makes of the result; the ROS demo calls :func:`evaluate` on its bag.
Nothing here prints or draws (a plot is a callback the caller passes in).
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Sequence

from .errors import TransitionDetectorError

__all__ = ["TrainRun", "train_to_folder", "EvaluationRun", "evaluation_items", "FileItem", "evaluate", "crossval",
           "simulate_to_csv", "OfflineDemo", "offline_demo", "parse_shifts", "bag_unused", "UNUSED_COUNTS"]


def parse_shifts(text: str, what: str) -> list[float]:
    """Comma-separated seconds (``-0.05,0,0.05``)."""
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise TransitionDetectorError(f"{what} {text!r}: comma-separated seconds") from None


# -- train ----------------------------------------------------------------------

@dataclass
class TrainRun:
    """What ``train`` made: the training result, where its data came from, the held-back validation."""

    result: object  # training.TrainResult
    origin: str
    validation: dict  # "synthetic"/"real" -> Score of the whole state machine on the held-back recordings
    out: Path
    seconds: float


def _training_recordings(inputs, synthetic: int, seed: int, repeats: int, real_weight: float,
                         quiet: bool) -> tuple[list, list[str]]:
    from .sources import Progress, expand_inputs, load_input, synthetic_population

    recs = [load_input(p) for p in expand_inputs(inputs)] if inputs else []
    origin = []
    if recs:
        origin.append(f"{len(recs)} real recordings ({', '.join(r.name for r in recs[:6])}"
                      f"{', ...' if len(recs) > 6 else ''}), real weight {real_weight:g}")
    if synthetic:
        prog = Progress(synthetic, "simulate", enabled=not quiet)
        for k, r in enumerate(synthetic_population(synthetic, seed, repeats=repeats)):
            recs.append(r)
            prog(k + 1, synthetic, r.name)
        origin.append(f"synthetic population: {synthetic} subjects, seed {seed}, repeats {repeats}")
    return recs, origin


def _augment(recs: list, shifts: Sequence[float], origin: list[str]) -> None:
    """Add copies of the synthetic recordings with every foot contact moved by each shift."""
    from .faults import shift_contacts
    from .training import is_real

    synth = [r for r in recs if not is_real(r)]
    for k, x in enumerate(shifts):
        for r in synth:
            a = shift_contacts(r, x, seed=k)
            a.name = f"{r.name}"  # the same recording, so the split keeps copies in one part
            recs.append(a)
    origin.append(f"synthetic copies with contacts moved by {', '.join(f'{x * 1e3:+.0f}' for x in shifts)} ms")


def _write_models(res, out: Path) -> dict[str, str]:
    """Each model as ``models/<name>.joblib`` (through a temporary file); returns the sha256 of each."""
    import joblib

    (out / "models").mkdir(parents=True, exist_ok=True)
    digests = {}
    for name, model in res.models.items():
        tmp = out / "models" / f".{name}.joblib.part"
        joblib.dump(model, tmp)
        digests[name] = hashlib.sha256(tmp.read_bytes()).hexdigest()
        tmp.replace(out / "models" / f"{name}.joblib")
    return digests


_THRESHOLDS_HEADER = (
    "# Thresholds made by `transition-detector train` (see docs/RESULTS.md).\n"
    "# Each classifier decides 'transition' when lo < feature <= hi for one of its intervals,\n"
    "# and every one of its gates (other features of the same event) agrees.\n"
    "# A model file is code (a pickle): it is loaded only from beside this file, with its sha256.\n")


def _write_thresholds(res, events, out: Path, digests: dict, training: dict) -> Path:
    import yaml

    from ._atomic import atomic_write

    def entry(name, ch):
        return {
            "feature": ch["feature"],
            "algorithm": ch["algorithm"],
            "intervals": [[float(lo), float(hi)] for lo, hi in ch["intervals"]],
            "model": f"models/{name}.joblib",
            "sha256": digests[name],
            "validation_score": round(float(ch["test_bal_acc"]), 4),
        }

    classifiers = {}
    for name, ch in res.chosen.items():
        classifiers[name] = entry(name, ch)
        if ch["gates"]:
            classifiers[name]["gates"] = [entry(f"{name}.{g['feature']}", g) for g in ch["gates"]]
    doc = {"detector": {k: getattr(events, k) for k in events.__dataclass_fields__},
           "classifiers": classifiers, "training": training}
    return atomic_write(out / "thresholds.yaml", _THRESHOLDS_HEADER + yaml.safe_dump(doc, sort_keys=False))


def _validate_held_back(res, recs: list, thresholds: Path) -> dict:
    """The whole state machine, threshold back end, on the recordings held back from training."""
    from .config import load_config
    from .detector import Detector
    from .evaluation import merge_scores, replay, score
    from .training import is_real

    held_names = set(res.split["held_back"])
    held = [r for r in recs if r.name in held_names and not r.meta.get("faults")]
    det = Detector(load_config(thresholds))
    vals = {}
    for kind in ("synthetic", "real"):
        part = [r for r in held if is_real(r) == (kind == "real")]
        if part:
            vals[kind] = merge_scores([score(r, (rp := replay(r, det)).transitions, rp.mode) for r in part])
    return vals


def train_to_folder(inputs: Sequence[str], out: str | Path, synthetic: int = 50, seed: int = 0, repeats: int = 2,
                    real_weight: float = 1.0, augment_shifts: str = "", config: str | None = None,
                    quiet: bool = False, command: str = "transition-detector train") -> TrainRun:
    """Train on ``inputs`` plus ``synthetic`` virtual subjects; write ``thresholds.yaml`` and ``models/`` to ``out``."""
    from .config import load_config
    from .sources import Progress
    from .training import train

    if synthetic < 0 or repeats < 1 or seed < 0:
        raise TransitionDetectorError("train: --synthetic must be >= 0, --repeats >= 1, --seed >= 0")
    if not (0.0 <= real_weight <= 1000.0):
        raise TransitionDetectorError(f"train: --real-weight {real_weight}; allowed 0..1000")
    base = load_config(config)
    recs, origin = _training_recordings(inputs, synthetic, seed, repeats, real_weight, quiet)
    if len(recs) < 3:
        raise TransitionDetectorError(f"train: {len(recs)} recordings; need at least 3 to split by recording")
    shifts = parse_shifts(augment_shifts, "train: --augment-shifts")
    if any(not (-0.5 <= x <= 0.5) or x == 0 for x in shifts):
        raise TransitionDetectorError("train: --augment-shifts: each shift non-zero, within +-0.5 s")
    if shifts:
        _augment(recs, shifts, origin)
    origin_text = "; ".join(origin)
    t0 = time.perf_counter()
    try:
        res = train(recs, base.events, seed=seed, real_weight=real_weight,
                    progress=Progress(len(recs), "events  ", enabled=not quiet))
    except ValueError as err:
        raise TransitionDetectorError(f"train: {err}") from None
    out = Path(out)
    digests = _write_models(res, out)
    training = {"data": origin_text, "seed": seed, "split_by_recording": {k: len(v) for k, v in res.split.items()},
                "command": command}
    thresholds = _write_thresholds(res, base.events, out, digests, training)
    vals = _validate_held_back(res, recs, thresholds)
    return TrainRun(res, origin_text, vals, out, time.perf_counter() - t0)


# -- evaluate -------------------------------------------------------------------

@dataclass
class EvaluationRun:
    """Scores of a replay of recordings (and, for bags with the node's live output, of that output)."""

    source: str
    backend: str
    config_source: str
    total: object  # evaluation.Score
    per_recording: list[dict]
    compared: int | None = None  # recordings run through both back ends (None: not asked)
    backend_mismatches: list[str] = field(default_factory=list)
    live_total: object | None = None  # Score of the live output, when the bags hold it
    live_mismatches: list[str] = field(default_factory=list)
    streamed: list[str] = field(default_factory=list)  # recordings read row by row (not in the JSON: same scores)

    @property
    def returncode(self) -> int:
        """1 when the back ends or live and replay disagree, else 0."""
        return 1 if self.backend_mismatches or self.live_mismatches else 0

    def to_dict(self) -> dict:
        out = self.total.to_dict()
        out.update({"backend": self.backend, "config": self.config_source, "source": self.source,
                    "per_recording": self.per_recording})
        if self.compared is not None:
            out["backends_identical"] = not self.backend_mismatches
            out["backend_mismatches"] = self.backend_mismatches
        if self.live_total is not None:
            out["live"] = self.live_total.to_dict()
            out["live_identical_to_replay"] = not self.live_mismatches
            out["live_mismatches"] = self.live_mismatches
        return out


def _synthetic_loaders(n: int, seed: int, rate: float | None, rom, warmup: int) -> list:
    """:func:`~transition_detector.sources.synthetic_population`'s subjects as zero-argument loaders (each
    simulates its subject when called, in whichever process calls it): the same recordings, made lazily."""
    from functools import partial

    import numpy as np

    from .synth import ROM_RANGE, population, random_course, simulate

    out = []
    for i, subj in enumerate(population(n, seed, rate_hz=rate, rom_range=rom or ROM_RANGE)):
        rng = np.random.default_rng([seed, i, 1])
        c = random_course(rng, repeats=2)
        if warmup:
            c = [("stand", 2.0), ("walk", float(warmup)), ("stand", 1.0)] + list(c)
        out.append(partial(simulate, c, subj, seed=int(rng.integers(0, 2**31)), name=f"{subj.name}"))
    return out


def evaluation_items(inputs: Sequence[str], synthetic: int | None = None, seed: int = 1000,
                     rate: float | None = None, rom_range=None, warmup: int = 0) -> tuple[list, int, str]:
    """``(loaders, how many, a description)``: ``synthetic`` fresh subjects, else the ``inputs``; each item is
    a zero-argument callable returning its recording (made or read when :func:`evaluate` calls it; a file is a
    :class:`FileItem`, which :func:`evaluate` may stream instead)."""
    from .sources import expand_inputs

    if synthetic:
        rom = tuple(rom_range) if rom_range else None
        if rom is not None and not (0.1 <= rom[0] <= rom[1] <= 2.0):
            raise TransitionDetectorError(f"--rom-range: {rom[0]:g} {rom[1]:g}; need 0.1 <= LO <= HI <= 2")
        if not 0 <= warmup <= 10000:
            raise TransitionDetectorError(f"--warmup: {warmup}; allowed 0..10000 steps")
        items = _synthetic_loaders(synthetic, seed, rate, rom, warmup)
        source = (f"{synthetic} synthetic subjects, seed {seed}" + (f", ROM scale {rom[0]:g}-{rom[1]:g}" if rom else "")
                  + (f", {warmup} warm-up steps" if warmup else ""))
        return items, synthetic, source
    if inputs:
        paths = expand_inputs(inputs)
        source = ", ".join(str(p) for p in paths[:4]) + (" ..." if len(paths) > 4 else "")
        return [FileItem(p) for p in paths], len(paths), source
    raise TransitionDetectorError("evaluate: give recordings or --synthetic N")


@dataclass(frozen=True)
class FileItem:
    """A recording file to evaluate: called, it reads the whole recording
    (:func:`~transition_detector.sources.load_input`); :func:`evaluate` streams a CSV or a bag instead."""

    path: Path

    def __call__(self):
        from .sources import load_input

        return load_input(self.path)


def _entry(name: str, samples: int, duration_s: float, labelled: int, transitions, rejected: dict) -> dict:
    """One recording's line of the JSON's ``per_recording``."""
    return {"recording": name, "samples": samples, "duration_s": round(duration_s, 3),
            "labelled": labelled, "detected": [
                {"t_s": round(t.t_s, 6), "transition": t.name, "leg": t.leg, "feature": t.feature,
                 "value": round(t.value, 4)} for t in transitions],
            "rejected": rejected}


def _recording_entry(rec, rep) -> dict:
    return _entry(rec.name, len(rec), rec.duration_s, len(rec.changes()), rep.transitions, rep.rejected)


def _live(rec, rep, entry: dict, window) -> tuple[object, bool]:
    """Score of the node's live output recorded in a bag, and whether the replay equals it."""
    from .bagio import compare_live, live_detections
    from .evaluation import score

    cmp = compare_live(rec, rep.transitions)
    dets, live_mode = live_detections(rec)
    entry["live"] = cmp
    if rec.meta.get("truncated"):
        entry["truncated_files"] = rec.meta["truncated"]
    return score(rec, dets, live_mode, window=window), cmp["identical"]


#: the counts of :func:`bag_unused`, by reason (the keys of the JSON's ``per_recording[].unused``)
UNUSED_COUNTS = ("files_cut_short", "regions_skipped", "messages_undecodable", "messages_short_of_metadata",
                 "joint_states_without_hip_joints", "unknown_labels", "samples_repeated_stamp",
                 "samples_without_fresh_load")


def _listed(path: Path | None, problems: list[str]) -> dict[str, int]:
    """Per topic the message count the bag's ``metadata.yaml`` files list (none without them); an unreadable
    one is a line in ``problems``."""
    from .baginfo import listed_metadata
    from .bagio import _mcap_files
    from .errors import RecordingError

    if path is None:
        return {}
    try:
        listed = listed_metadata(_mcap_files(path))[0]
    except RecordingError as err:
        problems.append(str(err))
        return {}
    return {t: n for t, (_type, n) in listed.items()}


def bag_unused(meta: dict, path: Path | None = None) -> dict:
    """What a bag (a Recording's or :class:`~transition_detector.bagio.BagStream`'s ``meta``) held that
    ``evaluate`` could not use, counted by reason (:data:`UNUSED_COUNTS`; per topic for messages), with
    ``problems``: the lines ``bag-info`` prints for the same damage.  With the bag's ``path``, the messages
    it holds are also checked against what its ``metadata.yaml`` lists, as ``bag-info`` does."""
    problems = [f"{name}: file cut short (no footer)" for name in meta["truncated"]] + list(meta["skipped"])
    bad = dict(sorted(meta["bad_messages"].items()))
    problems += [f"{t}: {n} messages did not decode" for t, n in bad.items()]
    listed, read = _listed(path, problems), meta.get("topics", {})
    short = {t: n - read.get(t, 0) for t, n in sorted(listed.items()) if read.get(t, 0) < n}
    if short:
        problems.append("fewer messages than metadata.yaml lists: "
                        + ", ".join(f"{t} {read.get(t, 0)} of {listed[t]}" for t in short))
    repeated = meta.get("skipped_repeated_stamp", 0)
    counts = (len(meta["truncated"]), len(meta["skipped"]), bad, short, meta.get("bad_joint_messages", 0),
              meta.get("unknown_labels", 0), repeated, meta["skipped_stale_load"] - repeated)
    return {**dict(zip(UNUSED_COUNTS, counts)), "problems": problems}


def _same_events(rep, rep2) -> bool:
    return [tuple(t) for t in rep.transitions] == [tuple(t) for t in rep2.transitions] and bool(
        (rep.mode == rep2.mode).all())


@dataclass
class _Evaluated:
    """One recording's results (what a worker process sends back)."""

    name: str
    score: object
    entry: dict
    live_score: object | None = None
    live_same: bool = True
    backends_same: bool | None = None
    streamed: bool = False


def _stream_one(path: Path, det, other, window) -> _Evaluated | None:
    """A CSV or bag replayed and scored row by row (:func:`~transition_detector.evaluation.evaluate_rows`):
    what :func:`_evaluate_one` gives for the whole recording, in bounded memory; None for other kinds and
    for a bag :class:`~transition_detector.bagio.BagStream` cannot vouch for (read whole instead)."""
    from .bagio import BagStream, NotStreamable, compare_stamps, is_bag
    from .evaluation import evaluate_rows
    from .recording import iter_csv

    if is_bag(path):
        bag = BagStream(path)
        try:
            res = evaluate_rows(bag, det, window, bag.name, other, live_tail=bag.live_tail)
        except NotStreamable:
            return None
        name, meta = bag.name, bag.meta
    elif path.suffix.lower() in (".csv", ".txt"):
        name, meta = path.stem, {}
        res = evaluate_rows(((*r, r[0]) for r in iter_csv(path)), det, window, name, other)
    else:
        return None
    sc = res.score
    entry = _entry(name, res.samples, sc.duration_s, sum(t.labelled for t in sc.per.values()), res.transitions,
                   res.rejected)
    out = _Evaluated(name, sc, entry, backends_same=res.same_as_other, streamed=True)
    if meta.get("live_recorded"):
        entry["live"] = compare_stamps([(ns, t.name) for ns, t in zip(res.stamps, res.transitions)],
                                       meta["live_transitions"])
        if meta.get("truncated"):
            entry["truncated_files"] = meta["truncated"]
        out.live_score, out.live_same = res.live_score, entry["live"]["identical"]
    if meta.get("source") == "rosbag2":
        entry["unused"] = bag_unused(meta, path)
    return out


def _evaluate_one(item, det, other, window, plotter=None, n: int = 1, stream: bool = True) -> _Evaluated:
    """Replay one recording (``item``: a Recording or a loader returning one) and score it; a
    :class:`FileItem` of a CSV or bag row by row when ``stream`` and nothing draws."""
    from .evaluation import replay, score

    if stream and plotter is None and isinstance(item, FileItem):
        res = _stream_one(item.path, det, other, window)
        if res is not None:
            return res
    rec = item() if callable(item) else item
    rep = replay(rec, det, keep_events=plotter is not None and plotter.wants_more())
    res = _Evaluated(rec.name, score(rec, rep.transitions, rep.mode, window=window), _recording_entry(rec, rep))
    if rec.meta.get("live_recorded"):
        res.live_score, res.live_same = _live(rec, rep, res.entry, window)
    if rec.meta.get("source") == "rosbag2":
        res.entry["unused"] = bag_unused(rec.meta, item.path if isinstance(item, FileItem) else None)
    if other is not None:
        res.backends_same = _same_events(rep, replay(rec, other))
    if plotter is not None:
        plotter(rec, rep, n, det.config.events.sit_boundary_deg, score=res.score)
    return res


_WORKER: dict = {}


def _worker_init(config, backend: str, overrides: dict, compare_backends: bool, window, stream: bool) -> None:
    from .detector import Detector

    _WORKER["det"] = Detector.from_yaml(config, backend=backend, **overrides)
    _WORKER["other"] = Detector.from_yaml(config, backend="model" if backend == "threshold" else "threshold",
                                          **overrides) if compare_backends else None
    _WORKER["window"] = window
    _WORKER["stream"] = stream


def _worker_run(item) -> _Evaluated:
    return _evaluate_one(item, _WORKER["det"], _WORKER["other"], _WORKER["window"], stream=_WORKER["stream"])


def _results(items, n: int, jobs: int | None, det, other, window, plotter, args: tuple):
    """Each recording's :class:`_Evaluated`, in input order: in this process, or on ``jobs`` worker processes
    (None or 0 = every core) when there are several recordings and nothing to draw."""
    import os

    jobs = jobs or os.cpu_count() or 1
    if jobs < 1:
        raise TransitionDetectorError(f"--jobs: {jobs}; need >= 1 (0 = every core)")
    if jobs == 1 or n < 2 or plotter is not None:
        for item in items:
            yield _evaluate_one(item, det, other, window, plotter, n, stream=args[-1])
        return
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    import sys

    # fork is the cheapest start, but not from a process where the middleware's threads run (ROS loaded)
    methods = mp.get_all_start_methods()
    ctx = mp.get_context("fork" if "fork" in methods and "rclpy" not in sys.modules else
                         "forkserver" if "forkserver" in methods else "spawn")
    with ProcessPoolExecutor(max_workers=min(jobs, n), mp_context=ctx, initializer=_worker_init,
                             initargs=args) as pool:
        yield from pool.map(_worker_run, items)


def evaluate(items: Iterable, n: int, source: str, backend: str = "threshold", config: str | None = None,
             overrides: dict | None = None, window: tuple[float, float] | None = None,
             compare_backends: bool = False, plotter=None, quiet: bool = True,
             jobs: int | None = None, stream: bool = True) -> EvaluationRun:
    """Replay each recording through the detector and score it (see :mod:`transition_detector.evaluation`).

    ``items`` are recordings or zero-argument loaders of them (:func:`evaluation_items`).  ``jobs`` worker
    processes share the recordings (None or 0: every core; the results are the same as with 1, in the same
    order); with a ``plotter`` (:class:`transition_detector.plotting.ReplayPlots` or alike, called with each
    replay) everything runs in this process.  With ``stream`` and no ``plotter``, a CSV or bag
    (:class:`FileItem`) is read, replayed and scored row by row in bounded memory, with the very same results
    (``run.streamed`` names them); a plot needs the whole recording, so with a ``plotter`` each is read
    whole, as are Camargo trials, synthetic subjects and bags whose order a stream cannot vouch for
    (:class:`~transition_detector.bagio.BagStream`).  Each bag's ``per_recording`` entry says what it held
    that could not be used (``unused``: :func:`bag_unused`), the same on both paths."""
    from .detector import Detector
    from .evaluation import DEFAULT_WINDOW, merge_scores
    from .sources import Progress

    window = tuple(window) if window else DEFAULT_WINDOW
    if window[0] < 0 or window[1] < 0:
        raise TransitionDetectorError(f"--window: BEFORE and AFTER must be >= 0 s, got {window}")
    overrides = overrides or {}
    det = Detector.from_yaml(config, backend=backend, **overrides)
    other = Detector.from_yaml(config, backend="model" if backend == "threshold" else "threshold",
                               **overrides) if compare_backends else None
    if overrides:
        source += "; " + ", ".join(f"{k}={v:g}" for k, v in overrides.items())
    run = EvaluationRun(source, backend, det.config.source, None, [], compared=0 if other is not None else None)
    prog = Progress(n, "evaluate", enabled=not quiet and n > 1)
    scores, live_scores = [], []
    args = (config, backend, overrides, compare_backends, window, stream)
    for k, res in enumerate(_results(items, n, jobs, det, other, window, plotter, args)):
        scores.append(res.score)
        if res.streamed:
            run.streamed.append(res.name)
        if res.live_score is not None:
            live_scores.append(res.live_score)
            if not res.live_same:
                run.live_mismatches.append(res.name)
        if res.backends_same is not None:
            run.compared += 1
            if not res.backends_same:
                run.backend_mismatches.append(res.name)
        run.per_recording.append(res.entry)
        prog(k + 1, n, res.name)
    if not scores:
        raise TransitionDetectorError("evaluate: no recordings")
    run.total = merge_scores(scores)
    run.live_total = merge_scores(live_scores) if live_scores else None
    return run


# -- crossval -------------------------------------------------------------------

def _fold_row(held, cfg, shifts: Sequence[float]) -> dict:
    from .detector import Detector
    from .evaluation import replay, score
    from .faults import shift_contacts
    from .training import is_real

    row = {"held_out": held.name, "real": is_real(held), "by_shift": {}}
    for sh in shifts:
        rec = shift_contacts(held, sh) if sh else held
        rep = replay(rec, Detector(cfg))
        sc = score(rec, rep.transitions, rep.mode)
        row["by_shift"][f"{sh * 1e3:+.0f} ms"] = {
            "false": sc.total_false, "labelled": sum(t.labelled for t in sc.per.values()),
            "detected": sum(t.detected for t in sc.per.values()),
            "false_transitions": [f"{f['transition']} {f['t_s']:.2f} s" for f in sc.false_list]}
    return row


def crossval(inputs: Sequence[str], synthetic: int = 50, seed: int = 0, shifts: str = "-0.05,0,0.05",
             config: str | None = None, quiet: bool = False) -> list[dict]:
    """Leave one real recording out: train without it, score it at each contact shift; one row per fold."""
    from .config import DetectorConfig, load_config
    from .sources import Progress, expand_inputs, load_input, synthetic_population
    from .training import train

    shift_s = parse_shifts(shifts, "crossval: --shifts")
    base = load_config(config)
    real = [load_input(p) for p in expand_inputs(inputs)]
    if len(real) < 2:
        raise TransitionDetectorError("crossval: need at least 2 real recordings (one is held out per fold)")
    synth = list(synthetic_population(synthetic, seed)) if synthetic else []
    prog = Progress(len(real), "fold", enabled=not quiet)
    folds = []
    for k, held in enumerate(real):
        res = train([r for r in real if r is not held] + synth, base.events, seed=seed)
        cfg = DetectorConfig(events=base.events, classifiers=res.classifiers, source=f"fold without {held.name}")
        folds.append(_fold_row(held, cfg, shift_s))
        prog(k + 1, len(real), held.name)
    return folds


# -- simulate and the offline demo ------------------------------------------------

def simulate_to_csv(output: str | Path, course: str | None = None, rate: float = 200.0, seed: int = 0,
                    random_course: bool = False):
    """One synthetic subject walks ``course`` (or a random one); the labelled recording goes to ``output``."""
    import numpy as np

    from .recording import write_csv
    from .synth import DEMO_COURSE, population, random_course as make_course, simulate

    if Path(output).is_dir():
        raise TransitionDetectorError(f"simulate: {output} is a folder; give the CSV file to write")
    subj = population(1, seed, rate_hz=rate)[0]
    course = make_course(np.random.default_rng(seed)) if random_course else (course or DEMO_COURSE)
    rec = simulate(course, subj, seed=seed)
    write_csv(rec, output)
    return rec, subj


@dataclass
class OfflineDemo:
    """The demo course replayed through the core, without ROS."""

    recording: object
    replay: object
    score: object
    sit_boundary_deg: float


def offline_demo(course: str | None, rate_hz: float, seed: int, backend: str, config: str | None,
                 on_start: Callable[[object], None] | None = None) -> OfflineDemo:
    from .detector import Detector
    from .evaluation import replay, score
    from .synth import DEMO_COURSE, Subject, simulate

    rec = simulate(course or DEMO_COURSE, Subject(name="demo", rate_hz=rate_hz), seed=seed, name="demo")
    det = Detector.from_yaml(config, backend=backend)
    if on_start is not None:
        on_start(rec)
    rep = replay(rec, det, keep_events=True)
    return OfflineDemo(rec, rep, score(rec, rep.transitions, rep.mode), det.config.events.sit_boundary_deg)
