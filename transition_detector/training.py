"""Train the six transition classifiers and deploy them as thresholds.

1. Every labelled recording is replayed through the event detector (the same
   code the detector runs) and each gait event is kept with its feature value.
2. Each event is labelled per transition: the first event of a transition's
   kind after a labelled change ``A -> B`` is a positive of ``A -> B``; every
   event whose ground-truth mode is ``A`` is a negative of each transition out
   of ``A`` that runs at that kind of event.
3. Recordings (never samples) are split 72 / 18 / 10 %: train, test (model
   selection) and held back for the whole-machine validation; synthetic and
   real recordings are split separately so that each part holds both.
4. Six algorithms are fitted per transition with sample weights: the classes
   are balanced, and the real recordings' events weigh as much in total as
   the synthetic ones of their class (``real_weight``), so that real walking
   moves the cuts.  The one with the best weighted balanced accuracy on the
   test recordings is kept (ties go to the simpler model: a single cut beats
   an interval set).
4b. A transition with gates (``DEFAULT_GATES``, e.g. W->SD gated by the other
   thigh's angle at the heel strike) is a box: each gate is a 1-D classifier
   trained the same way on the events its primary cut lets through (the
   candidates the paper's feature alone cannot reject).
5. The kept model is turned into the set of feature intervals where it says
   "transition": exactly ``-b/w`` for linear models, the split points for
   trees, bisection to 1e-9 of the feature elsewhere; then checked against the
   model on every training value and a dense grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable, Sequence

import numpy as np

from .config import ClassifierConfig, DetectorConfig, EventConfig
from .detector import Detector
from .modes import DEFAULT_GATES, NEGATIVE_COST, TRANSITIONS, EventKind, Mode, TransitionSpec

__all__ = ["EventRow", "collect_events", "label_events", "split_subjects", "split_recordings", "ALGORITHMS",
           "fit_all", "model_to_intervals", "TrainResult", "train", "is_real"]

#: After a labelled stair exit, this many events are landing steps, not negatives of the entry into that
#: stair mode (label_events): the machine is still on the stairs there.  SD->W ends at the level step, the
#: second floor heel strike; SA->W fires at the first floor swing's MHF, and the one-step rule keeps W->SA
#: from that swing.
LANDING_STEPS = {Mode.STAIR_DESCENT: (EventKind.HS, 2), Mode.STAIR_ASCENT: (EventKind.MHF, 1)}

#: Gates are trained on the events within this much of the primary cut (deg or deg/s of the primary feature).
GATE_MARGIN = 3.0

#: An interval set is kept over a single cut only if its test balanced accuracy is higher by more than this.
SINGLE_CUT_MARGIN = 0.01


@dataclass(frozen=True)
class EventRow:
    subject: str
    recording: str
    t_s: float
    leg: str
    kind: EventKind
    value: float
    truth: Mode  # ground-truth mode at the event
    features: dict = None  # every feature measured at the event (FEATURES_AT)
    real: bool = False  # from a real recording (not the simulator)
    other_off_s: float = math.inf  # at a heel strike: until the other foot's next toe-off (as the detector sees it)


def is_real(rec) -> bool:
    """A recording of a person (anything the simulator did not make)."""
    return rec.meta.get("source") != "synthetic"


def never_config(events: EventConfig) -> DetectorConfig:
    """A configuration whose classifiers never fire (for event extraction)."""
    return DetectorConfig(
        events=events,
        classifiers={t.name: ClassifierConfig(t.name, ((1e300, math.inf),)) for t in TRANSITIONS},
        source="<event extraction>",
    )


def collect_events(rec, events: EventConfig) -> list[EventRow]:
    """Every gait event of ``rec`` as the detector sees it, with ground truth."""
    if rec.mode is None:
        raise ValueError(f"{rec.name}: training needs labelled recordings (a mode column)")
    rows: list[tuple] = []
    det = Detector(never_config(events),
                   event_sink=lambda t, leg, kind, x, feats: rows.append((t, leg, kind, x, feats)))
    offs: dict[str, list[float]] = {"left": [], "right": []}  # toe-offs: a foot's contact ending
    was = det.contact()
    for r in rec.rows():
        det.update(*r)
        now = det.contact()
        if now != was:
            for name, a, b in zip(("left", "right"), was, now):
                if a and not b:
                    offs[name].append(r[0])
            was = now
    t = rec.t_s
    out = []
    real = is_real(rec)
    for te, leg, kind, x, feats in rows:
        i = min(int(np.searchsorted(t, te, side="right")) - 1, len(t) - 1)
        other_off = math.inf
        if kind == EventKind.HS:
            o = offs["right" if leg == "left" else "left"]
            j = int(np.searchsorted(o, te, side="right"))
            other_off = o[j] - te if j < len(o) else math.inf
        out.append(EventRow(rec.subject, rec.name, te, leg, EventKind(kind), x, Mode(int(rec.mode[i])),
                            dict(feats), real, other_off))
    return out


def label_events(rec, rows: Sequence[EventRow], max_after_s: float = 2.0,
                 descent_confirm_s: float = 0.0) -> dict[str, list[tuple[float, int, EventRow]]]:
    """Per transition name: (feature value, 1 = change here / 0 = stay, event).

    The negatives of a stair entry leave out what the detector cannot fire at, so that they have no say
    in its cut: the landing steps after a labelled exit from that stair mode (``LANDING_STEPS``: walk by
    the label rule, stair steps to the thigh, and the machine is still on the stairs there), and, with
    ``descent_confirm_s`` > 0, a W->SD heel strike whose other foot stays down that long (a stopping step).
    """
    out: dict[str, list] = {t.name: [] for t in TRANSITIONS}
    by_source: dict[tuple[Mode, EventKind], list[TransitionSpec]] = {}
    for spec in TRANSITIONS:
        by_source.setdefault((spec.source, spec.event), []).append(spec)
    spec_of = {(s.source, s.target): s for s in TRANSITIONS}
    changes = rec.changes()
    landing: dict[Mode, set[int]] = {m: set() for m in LANDING_STEPS}  # per stair mode: ids of landing events
    for k, c in enumerate(changes):
        end = changes[k + 1].t_s if k + 1 < len(changes) else math.inf
        if c.source in LANDING_STEPS and c.target is Mode.WALK:
            kind, n = LANDING_STEPS[c.source]
            landing[c.source].update(id(r) for r in [r for r in rows if r.kind == kind and c.t_s <= r.t_s < end][:n])
        spec = spec_of.get((c.source, c.target))
        if spec is None:
            continue
        for r in rows:
            if r.kind == spec.event and c.t_s <= r.t_s < min(end, c.t_s + max_after_s) and math.isfinite(r.value):
                out[spec.name].append((r.value, 1, r))
                break
    for r in rows:
        if not math.isfinite(r.value):
            continue
        for spec in by_source.get((r.truth, r.kind), ()):
            if id(r) in landing.get(spec.target, ()) or (spec.target is Mode.STAIR_DESCENT
                                                         and r.other_off_s > descent_confirm_s > 0.0):
                continue
            out[spec.name].append((r.value, 0, r))
    return out


def split_subjects(subjects: Iterable[str], seed: int, fractions=(0.72, 0.18, 0.10)) -> tuple[list, list, list]:
    """Split subject ids (not samples) into train / test / held-back."""
    subs = sorted(set(subjects))
    rng = np.random.default_rng(seed)
    rng.shuffle(subs)
    n = len(subs)
    if n < 3:
        raise ValueError(f"need at least 3 subjects to split by subject, got {n}")
    n_test = max(1, round(fractions[1] * n))
    n_hold = max(1, round(fractions[2] * n))
    n_train = n - n_test - n_hold
    if n_train < 1:
        raise ValueError(f"{n} subjects are too few for a 72/18/10 split")
    return subs[:n_train], subs[n_train:n_train + n_test], subs[n_train + n_test:]


def split_recordings(recordings: Sequence, seed: int, fractions=(0.72, 0.18, 0.10)) -> tuple[list, list, list]:
    """Split recording names 72/18/10, synthetic and real separately (each part
    gets its share of both when there are at least three of a kind; fewer real
    recordings all go to training)."""
    parts: tuple[list, list, list] = ([], [], [])
    for real in (False, True):
        names = sorted({r.name for r in recordings if is_real(r) == real})
        if not names:
            continue
        if len(names) < 3:
            parts[0].extend(names)
            continue
        for part, chunk in zip(parts, split_subjects(names, seed, fractions)):
            part.extend(chunk)
    if not parts[0]:
        raise ValueError("no recordings to train on")
    return parts


#: Each algorithm (a name of :data:`transition_detector.config.ALGORITHMS`, the home of the names) as its
#: scikit-learn class and constructor arguments for a seed, in the preference order for ties: simplest first.
_MODELS: dict[str, tuple[str, str, Callable[[int], dict]]] = {
    "logistic_regression": ("sklearn.linear_model", "LogisticRegression",
                            lambda seed: {"C": 1.0, "class_weight": "balanced", "max_iter": 1000}),
    "linear_svm": ("sklearn.svm", "LinearSVC",
                   lambda seed: {"C": 1.0, "class_weight": "balanced", "max_iter": 20000, "random_state": seed}),
    "naive_bayes": ("sklearn.naive_bayes", "GaussianNB", lambda seed: {"priors": [0.5, 0.5]}),
    "knn": ("sklearn.neighbors", "KNeighborsClassifier", lambda seed: {"n_neighbors": 15}),
    "random_forest": ("sklearn.ensemble", "RandomForestClassifier",
                      lambda seed: {"n_estimators": 50, "max_depth": 4, "class_weight": "balanced",
                                    "random_state": seed, "n_jobs": 1}),
    "gradient_boosting": ("sklearn.ensemble", "GradientBoostingClassifier",
                          lambda seed: {"n_estimators": 50, "max_depth": 2, "random_state": seed}),
}

#: The algorithms training fits, in the preference order for ties: simplest first.
ALGORITHMS = tuple(_MODELS)


def _make(name: str, seed: int):
    import importlib

    module, cls, kwargs = _MODELS[name]
    return getattr(importlib.import_module(module), cls)(**kwargs(seed))


def _balanced_weights(y: np.ndarray) -> np.ndarray:
    n1 = max(int(y.sum()), 1)
    n0 = max(len(y) - n1, 1)
    return np.where(y == 1, len(y) / (2 * n1), len(y) / (2 * n0))


def balanced_accuracy(y: np.ndarray, p: np.ndarray) -> float:
    tpr = float(np.mean(p[y == 1] == 1)) if np.any(y == 1) else math.nan
    tnr = float(np.mean(p[y == 0] == 0)) if np.any(y == 0) else math.nan
    return float(np.nanmean([tpr, tnr]))


def fit_all(x_tr, y_tr, seed: int, weights=None) -> dict[str, object]:
    """Fit every algorithm on one transition's 1-D training data.

    ``weights`` (per event, default: classes balanced) go to every estimator
    that takes sample weights; k-NN does not, and sees the events unweighted.
    """
    X = np.asarray(x_tr, dtype=float).reshape(-1, 1)
    y = np.asarray(y_tr, dtype=int)
    w = _balanced_weights(y) if weights is None else np.asarray(weights, dtype=float)
    models = {}
    for name in ALGORITHMS:
        m = _make(name, seed)
        if name == "knn":
            m.set_params(n_neighbors=max(1, min(15, len(y))))
            m.fit(X, y)
        elif weights is None and name != "gradient_boosting":
            m.fit(X, y)  # class_weight="balanced" / equal priors do the balancing
        else:
            if hasattr(m, "class_weight"):
                m.set_params(class_weight=None)
            m.fit(X, y, sample_weight=w)
        models[name] = m
    return models


def event_weights(y: np.ndarray, real: np.ndarray, real_weight: float, negative_cost: float = 1.0) -> np.ndarray:
    """Per-event weights: within each class the real events weigh
    ``real_weight`` times the synthetic ones in total; then the negatives weigh
    ``negative_cost`` times the positives in total (1 = balanced classes)."""
    y = np.asarray(y, dtype=int)
    real = np.asarray(real, dtype=bool)
    w = np.ones(len(y))
    for c in (0, 1):
        syn = (y == c) & ~real
        rl = (y == c) & real
        if rl.any() and syn.any():
            w[rl] = real_weight * syn.sum() / rl.sum()
    tot = [w[y == c].sum() for c in (0, 1)]
    share = (negative_cost / (1.0 + negative_cost), 1.0 / (1.0 + negative_cost))
    for c in (0, 1):
        if tot[c] > 0:
            w[y == c] *= len(y) * share[c] / tot[c]
    return w


def weighted_balanced_accuracy(y: np.ndarray, p: np.ndarray, w: np.ndarray) -> float:
    """Accuracy with the events' weights (from :func:`event_weights`: with equal
    class totals this is the balanced accuracy; with a negative cost, the
    cost-weighted one)."""
    if len(y) == 0:
        return math.nan
    return float(np.sum(w * (p == y)) / np.sum(w))


def _predict(model, x: np.ndarray) -> np.ndarray:
    return model.predict(np.asarray(x, dtype=float).reshape(-1, 1)).astype(int)


def _tree_thresholds(model) -> list[float]:
    ests = getattr(model, "estimators_", None)
    if ests is None:
        return []
    flat = np.ravel(ests)
    out: list[float] = []
    for e in flat:
        tr = e.tree_
        out += [float(v) for v, f in zip(tr.threshold, tr.feature) if f >= 0]
    return out


def model_to_intervals(model, x_ref: np.ndarray) -> tuple[tuple[float, float], ...]:
    """The half-open ``(lo, hi]`` feature intervals where ``model`` predicts 1."""
    x_ref = np.asarray(x_ref, dtype=float)
    coef = getattr(model, "coef_", None)
    if coef is not None and np.ravel(coef).size == 1 and hasattr(model, "intercept_"):
        w = float(np.ravel(coef)[0])
        b = float(np.ravel(model.intercept_)[0])
        if w == 0.0:
            return ((-math.inf, math.inf),) if b > 0 else ((1e300, math.inf),)
        cut = -b / w
        return ((cut, math.inf),) if w > 0 else ((-math.inf, cut),)
    lo_r, hi_r = float(np.min(x_ref)), float(np.max(x_ref))
    span = max(hi_r - lo_r, 1.0)
    grid = np.linspace(lo_r - span, hi_r + span, 20001)
    cuts = np.unique(np.concatenate([grid, np.asarray(_tree_thresholds(model)), x_ref]))
    # evaluate at the cut points and half-way between them: for trees the
    # decision is constant between split points, so this is exact
    mids = (cuts[:-1] + cuts[1:]) / 2
    probe = np.empty(len(cuts) + len(mids) + 2)
    probe[0] = -1e9
    probe[1:-1:2] = cuts
    probe[2:-1:2] = mids
    probe[-1] = 1e9
    pred = _predict(model, probe)
    intervals: list[list[float]] = []
    for i in np.flatnonzero(pred[1:] != pred[:-1]) + 1:
        a, b = float(probe[i - 1]), float(probe[i])
        for _ in range(80):  # bisection keeps pred(a) != pred(b); ends at a split point exactly
            m = (a + b) / 2
            if m == a or m == b:
                break
            if _predict(model, [m])[0] == pred[i - 1]:
                a = m
            else:
                b = m
        if pred[i] == 1:
            intervals.append([a, math.inf])
        elif intervals:
            intervals[-1][1] = a
        else:
            intervals.append([-math.inf, a])
    if not intervals:
        return ((-math.inf, math.inf),) if pred[0] == 1 else ((1e300, math.inf),)
    return tuple((lo, hi) for lo, hi in intervals)


def interval_predict(intervals, x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    p = np.zeros(len(x), dtype=int)
    for lo, hi in intervals:
        p |= ((x > lo) & (x <= hi)).astype(int)
    return p


@dataclass
class TrainResult:
    classifiers: dict[str, ClassifierConfig]
    models: dict[str, object]  # name -> estimator; gates as "<transition>.<feature>"
    table: list[dict]  # one row per (transition, algorithm)
    chosen: dict[str, dict]
    split: dict[str, list[str]]
    counts: dict[str, dict]
    moved: dict[str, dict]  # per transition: the synthetic-only cut, the cut with real data, why
    data: dict[str, dict] = None  # per transition: feature values x, labels y, real flags, gate values


def _enough(y: np.ndarray, mask: np.ndarray, n: int = 3) -> bool:
    """At least ``n`` events of each class under ``mask``."""
    return int(np.sum(mask & (y == 0))) >= n and int(np.sum(mask & (y == 1))) >= n


def _select(x, y, w, m_tr, m_te, seed: int, label: str, table: list, single_only: bool = False) -> tuple:
    """Fit every algorithm on the training part, keep the best on the test part."""
    fitted = fit_all(x[m_tr], y[m_tr], seed, weights=w[m_tr])
    rows = []
    for rank, (name, m) in enumerate(fitted.items()):
        acc_tr = weighted_balanced_accuracy(y[m_tr], _predict(m, x[m_tr]), w[m_tr])
        acc_te = weighted_balanced_accuracy(y[m_te], _predict(m, x[m_te]), w[m_te]) if m_te.any() else math.nan
        table.append({"transition": label, "algorithm": name, "train_bal_acc": acc_tr, "test_bal_acc": acc_te})
        ivs = model_to_intervals(m, x)
        single = len(ivs) == 1 and (ivs[0][0] == -math.inf or ivs[0][1] == math.inf)
        rows.append((acc_te if not math.isnan(acc_te) else acc_tr, rank, single, name, m, acc_tr, acc_te, ivs))
    best_acc = max(r[0] for r in rows)
    # Occam: a single cut (one interval open to one side, the paper's threshold) unless an interval set is
    # better on the test recordings by more than SINGLE_CUT_MARGIN; ties go to the simpler algorithm
    pool = [r for r in rows if r[2] and r[0] >= best_acc - SINGLE_CUT_MARGIN] or \
        ([r for r in rows if r[2]] if single_only else []) or [r for r in rows if r[0] >= best_acc - 1e-3]
    _, _, _, name, model, acc_tr, acc_te, intervals = min(pool, key=lambda r: (-round(r[0], 3), r[1]))
    check = np.concatenate([x, np.linspace(x.min() - 50, x.max() + 50, 5001)])
    agree = float(np.mean(interval_predict(intervals, check) == _predict(model, check)))
    return name, model, intervals, acc_tr, acc_te, agree


def _train_gates(spec, gfs, gx, x, y, real, m_tr, m_te, intervals, real_weight: float, cost: float, seed: int,
                 table: list, models: dict) -> tuple[list, list]:
    """Each gate of a box, trained on the candidates of the primary cut ``intervals``: its configs and its
    report rows (models go to ``models``, accuracy rows to ``table``)."""
    gate_cfgs = []
    gate_info = []
    for gf in gfs:
        ok = np.isfinite(gx[gf])
        # candidates: the events the primary cut lets through, or nearly (GATE_MARGIN: an insole's timing
        # error moves ICF-2 by a few degrees, so the gate must also reject what lies just short of the cut)
        loose = tuple((lo - GATE_MARGIN, hi + GATE_MARGIN) for lo, hi in intervals)
        cand = interval_predict(loose, x).astype(bool) & ok
        use = cand if _enough(y, cand & m_tr) else ok
        # a gate rejects one side only: a single cut, so that it cannot end inside the other class
        gname, gmodel, givs, gacc_tr, gacc_te, gagree = _select(
            gx[gf][use], y[use], event_weights(y[use], real[use], real_weight, cost), m_tr[use], m_te[use], seed,
            f"{spec.name}.{gf}", table, single_only=True)
        models[f"{spec.name}.{gf}"] = gmodel
        gate_cfgs.append(ClassifierConfig(f"{spec.name}.{gf}", givs, algorithm=gname,
                                          model=f"models/{spec.name}.{gf}.joblib", feature=gf))
        inside = interval_predict(givs, gx[gf]).astype(bool)
        gate_info.append({"feature": gf, "algorithm": gname, "intervals": givs, "train_bal_acc": gacc_tr,
                          "test_bal_acc": gacc_te, "agreement_with_model": gagree,
                          "trained_on": "candidates of the primary cut" if use is cand else "all events",
                          "candidates_neg": int(np.sum(cand & (y == 0))),
                          "candidates_neg_rejected": int(np.sum(cand & (y == 0) & ~inside)),
                          "positives_rejected": int(np.sum((y == 1) & ~inside))})
    return gate_cfgs, gate_info


def _moved(intervals, synth_only, real_x) -> dict:
    """What the real recordings moved: the cut with them, the cut without (``synth_only``), their negatives."""
    mv = {"with_real": intervals, "real_negatives": int(len(real_x)),
          "real_negatives_inside_final": int(interval_predict(intervals, real_x).sum()) if len(real_x) else 0}
    if synth_only is not None:
        mv["synthetic_only"] = synth_only[2]
        mv["real_negatives_inside_synthetic_only"] = int(interval_predict(synth_only[2], real_x).sum())
        if len(real_x):
            mv["real_negative_max"] = float(np.max(real_x))
            mv["real_negative_p95"] = float(np.percentile(real_x, 95))
    return mv


def _train_transition(spec: TransitionSpec, items: list, tr_s, te_s, seed: int, real_weight: float,
                      gfs: tuple[str, ...], table: list) -> tuple:
    """Select, convert and gate one transition's classifier: ``(ClassifierConfig, models, chosen, counts,
    moved, data)`` (the pieces of :class:`TrainResult` for ``spec``; rows of the accuracy table go to ``table``)."""
    models: dict[str, object] = {}
    x = np.array([v for v, _, _ in items], dtype=float)
    y = np.array([c for _, c, _ in items], dtype=int)
    rec_of = np.array([e.recording for _, _, e in items])
    real = np.array([e.real for _, _, e in items], dtype=bool)
    m_tr = np.isin(rec_of, tr_s)
    m_te = np.isin(rec_of, te_s)
    counts = {
        "train_pos": int(y[m_tr].sum()), "train_neg": int((1 - y[m_tr]).sum()),
        "test_pos": int(y[m_te].sum()), "test_neg": int((1 - y[m_te]).sum()),
        "real_neg": int(((1 - y) * real).sum()),
    }
    if len(set(y[m_tr])) < 2:
        raise ValueError(f"{spec.name}: training data has one class only ({counts}); "
                         "use recordings that contain this transition")
    cost = NEGATIVE_COST.get(spec.name, 1.0)
    gx = {gf: np.array([e.features.get(gf, math.nan) for _, _, e in items], dtype=float) for gf in gfs}
    # a box is trained coordinate by coordinate: each gate first on every event, then the paper's
    # feature on the events the gates let through, then each gate again on the events that cut lets
    # through (the candidates the paper's feature alone cannot reject)
    passing = np.ones(len(y), dtype=bool)
    for gf in gfs:
        ok = np.isfinite(gx[gf])
        g0 = _select(gx[gf][ok], y[ok], event_weights(y[ok], real[ok], real_weight, cost), m_tr[ok], m_te[ok],
                     seed, f"{spec.name}.{gf}", [], single_only=True)
        p = np.zeros(len(y), dtype=bool)
        p[ok] = interval_predict(g0[2], gx[gf][ok]).astype(bool)
        passing &= p
    sub = passing if gfs and _enough(y, passing & m_tr) else np.ones(len(y), dtype=bool)
    name, model, intervals, acc_tr, acc_te, agree = _select(
        x[sub], y[sub], event_weights(y[sub], real[sub], real_weight, cost), m_tr[sub], m_te[sub], seed,
        spec.name, table)
    # what the real recordings moved: the same selection with their weight at zero
    synth_only = None
    if real.any():
        ns = sub & ~real
        synth_only = _select(x[ns], y[ns], event_weights(y[ns], real[ns], 0.0, cost), m_tr[ns], m_te[ns], seed,
                             spec.name, [])
    gate_cfgs, gate_info = _train_gates(spec, gfs, gx, x, y, real, m_tr, m_te, intervals, real_weight, cost,
                                        seed, table, models)
    classifier = ClassifierConfig(spec.name, intervals, algorithm=name, model=f"models/{spec.name}.joblib",
                                  feature=spec.feature, gates=tuple(gate_cfgs))
    models[spec.name] = model
    chosen = {"algorithm": name, "train_bal_acc": acc_tr, "test_bal_acc": acc_te,
              "intervals": intervals, "agreement_with_model": agree, "feature": spec.feature,
              "gates": gate_info}
    mv = _moved(intervals, synth_only, x[real & (y == 0)])
    return classifier, models, chosen, counts, mv, {"x": x, "y": y, "real": real, "gates": gx}


def train(
    recordings: Sequence,
    events: EventConfig,
    seed: int = 0,
    progress: Callable[[int, int, str], None] | None = None,
    real_weight: float = 1.0,
    gates: dict[str, tuple[str, ...]] | None = None,
) -> TrainResult:
    """Build the ICF data set, split by recording, fit, select and convert."""
    gates = DEFAULT_GATES if gates is None else gates
    per: dict[str, list[tuple[float, int, EventRow]]] = {t.name: [] for t in TRANSITIONS}
    for k, rec in enumerate(recordings):
        rows = collect_events(rec, events)
        for name, items in label_events(rec, rows, descent_confirm_s=events.descent_confirm_s).items():
            per[name] += items
        if progress:
            progress(k + 1, len(recordings), rec.name)
    tr_s, te_s, ho_s = split_recordings(recordings, seed)
    classifiers: dict[str, ClassifierConfig] = {}
    models: dict[str, object] = {}
    table: list[dict] = []
    chosen: dict[str, dict] = {}
    counts: dict[str, dict] = {}
    moved: dict[str, dict] = {}
    data: dict[str, dict] = {}
    for spec in TRANSITIONS:
        (classifiers[spec.name], m, chosen[spec.name], counts[spec.name], moved[spec.name],
         data[spec.name]) = _train_transition(spec, per[spec.name], tr_s, te_s, seed, real_weight,
                                              tuple(gates.get(spec.name, ())), table)
        models.update(m)
    return TrainResult(classifiers, models, table, chosen,
                       {"train": tr_s, "test": te_s, "held_back": ho_s}, counts, moved, data)
