import math
import subprocess
import sys

import numpy as np
import pytest
import yaml

from transition_detector import Detector, load_config
from transition_detector.training import (ALGORITHMS, _predict, fit_all, interval_predict, model_to_intervals,
                                          split_subjects)


def _data(seed=0, n=400):
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.normal(28, 3, n), rng.normal(58, 3, n // 8)])
    y = np.concatenate([np.zeros(n, int), np.ones(n // 8, int)])
    return x, y


def test_every_algorithm_converts_to_intervals_that_decide_the_same():
    x, y = _data()
    models = fit_all(x, y, seed=0)
    assert set(models) == set(ALGORITHMS)
    rng = np.random.default_rng(1)
    probe = np.concatenate([x, rng.uniform(-50, 150, 20000)])
    for name, m in models.items():
        iv = model_to_intervals(m, x)
        agree = np.mean(interval_predict(iv, probe) == _predict(m, probe))
        assert agree == 1.0, (name, iv, agree)


def test_linear_cut_is_minus_b_over_w():
    x, y = _data()
    m = fit_all(x, y, seed=0)["logistic_regression"]
    (lo, hi), = model_to_intervals(m, x)
    assert hi == math.inf
    assert lo == pytest.approx(-m.intercept_[0] / m.coef_[0][0])


def test_split_is_by_subject_72_18_10():
    subs = [f"S{i}" for i in range(50)]
    tr, te, ho = split_subjects(subs, seed=0)
    assert (len(tr), len(te), len(ho)) == (36, 9, 5)
    assert not (set(tr) & set(te) or set(tr) & set(ho) or set(te) & set(ho))


def test_train_command_writes_loadable_thresholds(tmp_path):
    out = tmp_path / "cfg"
    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "train", "--synthetic", "8", "--seed", "3",
                        "--repeats", "1", "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    doc = yaml.safe_load((out / "thresholds.yaml").read_text())
    assert set(doc["classifiers"]) == {"walk_to_sit", "sit_to_walk", "walk_to_stair_ascent", "stair_ascent_to_walk",
                                       "walk_to_stair_descent", "stair_descent_to_walk"}
    assert "| walk_to_stair_ascent |" in (out / "training_report.md").read_text()
    cfg = load_config(out / "thresholds.yaml")
    for backend in ("threshold", "model"):
        Detector(cfg, backend=backend)


def test_train_never_overwrites_the_packaged_config_unasked(tmp_path):
    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "train", "--synthetic", "3", "--quiet"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--out" in r.stderr


def test_real_recordings_train_with_the_synthetic_population_and_move_the_cuts(tmp_path):
    """Real level walking as negatives: the report says what moved, the split is by recording."""
    from transition_detector.recording import write_csv
    from transition_detector.synth import Subject, simulate

    walks = []
    for seed in range(3):
        p = tmp_path / f"real{seed}.csv"
        write_csv(simulate("stand:1,walk_fast:16,stand:1", Subject(name=f"r{seed}", rate_hz=100.0), seed=seed), p)
        walks.append(str(p))
    out = tmp_path / "cfg"
    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "train", *walks, "--synthetic", "6",
                        "--repeats", "1", "--seed", "1", "--out", str(out), "--quiet"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    report = (out / "training_report.md").read_text()
    assert "What the real recordings moved" in report and "3 real recordings" in report
    doc = yaml.safe_load((out / "thresholds.yaml").read_text())
    assert doc["training"]["split_by_recording"]["train"] >= 3
    assert doc["classifiers"]["walk_to_stair_descent"]["gates"][0]["feature"] == "contra_hs"
    assert len(doc["classifiers"]["walk_to_sit"]["sha256"]) == 64
    assert (out / "figures" / "walk_to_stair_descent.png").stat().st_size > 1000


def test_descent_negatives_leave_out_stopping_and_landing_steps():
    """A stopping step (both feet stay down after it) and the landing steps off a flight (walk by the
    label rule, while the machine is still in descent) cannot fire W->SD, so they are not its negatives."""
    from transition_detector.modes import EventKind, Mode
    from transition_detector.sources import synthetic_population
    from transition_detector.training import LANDING_STEPS, collect_events, label_events

    rec = next(iter(synthetic_population(1, 2027)))
    events = load_config(None).events
    rows = collect_events(rec, events)
    kinds = {}
    for s in rec.meta["steps"]:
        kinds[(s["leg"], round(s["t_hs_load_s"], 2))] = s["kind"]

    def kind(r):
        near = [k for (leg, t), k in kinds.items() if leg == r.leg and abs(t - r.t_s) < 0.12]
        return near[0] if near else "?"

    base = {id(r) for _, y, r in label_events(rec, rows)["walk_to_stair_descent"] if not y}
    ours = {id(r) for _, y, r in label_events(rec, rows, descent_confirm_s=events.descent_confirm_s)
            ["walk_to_stair_descent"] if not y}
    level = [r for r in rows if r.kind == EventKind.HS and r.truth is Mode.WALK and math.isfinite(r.value)]
    ends = [c.t_s for c in rec.changes() if c.source is Mode.STAIR_DESCENT and c.target is Mode.WALK]
    landings = [[r for r in level if r.t_s >= t][:LANDING_STEPS[Mode.STAIR_DESCENT][1]] for t in ends]
    assert ends and all(kind(steps[0]) == "stair_bottom" for steps in landings)  # the first floor step
    assert not {id(r) for steps in landings for r in steps} & base
    stops = [r for r in level if kind(r).startswith("stop")]
    assert stops and all(r.other_off_s > events.descent_confirm_s for r in stops)
    assert {id(r) for r in stops} <= base and not {id(r) for r in stops} & ours
    assert base - ours == {id(r) for r in stops}
    # every other level heel strike stays a negative, and the walking ones see the other foot leave
    walking = [r for r in level if kind(r) == "walk"]
    assert walking and {id(r) for r in walking} <= ours
    assert all(r.other_off_s <= events.descent_confirm_s for r in walking)
