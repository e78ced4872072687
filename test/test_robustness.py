"""The robustness harness: row structure, that it measures what it says, Camargo when present."""
import json
import math
from dataclasses import fields, replace

import numpy as np
import pytest

from conftest import camargo_trials
from transition_detector import Detector, Mode
from transition_detector import faults as F
from transition_detector import robustness as R
from transition_detector.config import load_config
from transition_detector.evaluation import replay, score
from transition_detector.synth import Subject, simulate

COURSE = "stand:1,walk:5,stairs_up:5,walk:4,stairs_down:5,walk:4,stand:1"
ROW_KEYS = {"dataset", "perturbation", "shift_s", "jitter_s", "recordings", "duration_s", "steady_s", "false",
            "false_per_hour", "labelled", "detected", "accuracy_pct", "steady_accuracy_pct", "per_transition",
            "false_by_transition", "edges", "edges_clipped"}
FAULT_KEYS = {"dataset", "kind", "recordings", "instances", "labelled", "detected_clean", "detected",
              "accuracy_clean_pct", "accuracy_pct", "false_clean", "false", "false_added", "added", "lost",
              "added_transitions", "lost_transitions", "reporting", "reported", "latencies_s",
              "latency_median_s", "latency_max_s", "clear_median_s", "already_active", "cleared", "fault_reports",
              "clean_fault_reports", "fault_counts", "rejected", "scenarios", "steady_accuracy_clean_pct",
              "steady_accuracy_pct", "false_by_transition", "step_latencies_s", "step_latency_median_s",
              "step_latency_max_s"}


@pytest.fixture(scope="module")
def recs():
    return [simulate(COURSE, Subject(name=f"t{i}"), seed=i) for i in range(2)]


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def fragile(cfg):
    """W->SD on an ICF-2 above 8 deg (shipped: ~11 deg): a heel strike seen late
    (thigh already extending) reads as a stair-descent drop."""
    c = cfg.classifiers["walk_to_stair_descent"]
    kw = {"intervals": ((8.0, math.inf),)}
    if "gates" in {f.name for f in fields(c)}:
        kw["gates"] = ()
    return replace(cfg, classifiers={**cfg.classifiers, "walk_to_stair_descent": replace(c, **kw)})


def test_curve_rows(recs, cfg):
    rows = R.timing_error_curve({"syn": recs}, lambda: Detector(cfg), shifts_s=(-0.1, 0.0, 0.15),
                                jitter_s=(0.0,), jitter_only_s=(0.05,))
    assert [(r["perturbation"], r["shift_s"], r["jitter_s"]) for r in rows] == [
        ("shift", -0.1, 0.0), ("none", 0.0, 0.0), ("shift", 0.15, 0.0), ("jitter", 0.0, 0.05)]
    for r in rows:
        assert set(r) == ROW_KEYS
        assert r["dataset"] == "syn" and r["recordings"] == 2
        assert r["labelled"] == sum(len(x.changes()) for x in recs) == 8
        assert set(r["per_transition"]) >= {"walk_to_stair_ascent", "walk_to_stair_descent"}
        assert r["edges"] > 40 and r["edges_clipped"] == 0
    # the unperturbed row is exactly the plain replay's score
    det = Detector(cfg)
    plain = [score(x, (rep := replay(x, det)).transitions, rep.mode) for x in recs]
    assert rows[1]["false"] == sum(s.total_false for s in plain)
    assert rows[1]["detected"] == sum(t.detected for s in plain for t in s.per.values())
    table = R.curve_table(rows)
    assert table.count("\n") == len(rows) + 1 and "| syn | shift | +150 | 0 |" in table


def test_curve_with_jitter_grid_and_a_plain_list(recs, cfg):
    rows = R.timing_error_curve(recs[:1], lambda: Detector(cfg), shifts_s=(0.0, 0.05), jitter_s=(0.0, 0.025),
                                jitter_only_s=(0.025, 0.1), seed=4)
    assert [(r["shift_s"], r["jitter_s"]) for r in rows] == [(0.0, 0.0), (0.05, 0.0), (0.0, 0.025),
                                                               (0.05, 0.025), (0.0, 0.1)]
    assert {r["dataset"] for r in rows} == {"recordings"}
    assert rows[3]["perturbation"] == "shift+jitter"


def test_fragile_detector_has_more_false_transitions_under_a_large_shift(recs, cfg):
    frag = fragile(cfg)
    seen = []
    rows = R.timing_error_curve({"syn": recs}, lambda: Detector(frag), shifts_s=(0.0, 0.15), jitter_s=(0.0,),
                                jitter_only_s=(), progress=lambda n, total, item: seen.append((n, total)))
    none, late = rows
    assert late["false"] > none["false"] + 3, (none["false"], late["false"])
    assert late["false_by_transition"].get("walk_to_stair_descent", 0) > 0
    assert seen[-1] == (4, 4)


def test_plot_curve_writes_a_png(recs, cfg, tmp_path):
    rows = R.timing_error_curve({"a": recs[:1], "b": recs[1:]}, lambda: Detector(cfg), shifts_s=(-0.05, 0.0, 0.05),
                                jitter_s=(0.0, 0.025), jitter_only_s=(0.05,))
    p = R.plot_curve(rows, tmp_path / "sub" / "curve.png")
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(x.name for x in p.parent.iterdir()) == ["curve.png"]


def test_fault_table_rows(recs, cfg):
    rows = R.fault_table({"syn": recs}, lambda: Detector(cfg), kinds=F.FAULT_KINDS, seed=2)
    assert [r["kind"] for r in rows] == list(F.FAULT_KINDS)
    reporting = getattr(Detector(cfg), "active_faults", None) is not None
    for r in rows:
        assert set(r) == FAULT_KEYS
        assert r["recordings"] == 2 and r["labelled"] == 8 and r["instances"] >= 2
        assert r["false_added"] == r["false"] - r["false_clean"]
        assert r["added"] == len(r["added_transitions"]) and r["lost"] == len(r["lost_transitions"])
        assert r["reporting"] is reporting
        if reporting:
            assert len(r["latencies_s"]) == r["instances"]
            assert r["reported"] == sum(x is not None for x in r["latencies_s"])
        else:
            assert r["reported"] is None and r["latency_median_s"] is None
    # the clean accuracy is the plain replay's
    det = Detector(cfg)
    plain = [score(x, (rep := replay(x, det)).transitions, rep.mode) for x in recs]
    assert rows[0]["detected_clean"] == sum(t.detected for s in plain for t in s.per.values())
    assert rows[0]["false_clean"] == sum(s.total_false for s in plain)
    text = R.fault_markdown(rows)
    assert all(f"| syn | {k} | 2 |" in text for k in F.FAULT_KINDS)


class ZeroWatcher:
    """A stand-in detector that reports ``insole_<leg>_zero`` once a foot has
    read exactly 0 N for 0.3 s (the synthetic noise never does that)."""

    def __init__(self, hold_s=0.3):
        self.hold_s = hold_s
        self.reset()

    def reset(self):
        self.since = {"left": None, "right": None}
        self.active_faults = ()
        self.fault_counts = {"insole_left_zero": 0, "insole_right_zero": 0}
        self.mode = Mode.WALK
        self.rejected = {}

    def update(self, t, thl, thr, ll, lr):
        active = []
        for leg, load in (("left", ll), ("right", lr)):
            if load != 0.0:
                self.since[leg] = None
                continue
            if self.since[leg] is None:
                self.since[leg] = t
            if t - self.since[leg] >= self.hold_s:
                active.append(f"insole_{leg}_zero")
        new = tuple(active)
        for name in set(new) - set(self.active_faults):
            self.fault_counts[name] += 1
        self.active_faults = new
        return None


def test_fault_report_latency_is_measured_from_the_fault_start(recs):
    rows = R.fault_table({"syn": recs}, ZeroWatcher, kinds=("zero_insole", "stuck_insole_loaded"), seed=1)
    zero, stuck = rows
    assert zero["reporting"] and zero["reported"] == 2
    dt = 1.0 / recs[0].rate_hz
    for lat in zero["latencies_s"]:
        assert 0.3 - 1e-9 <= lat <= 0.3 + 2 * dt
    assert zero["already_active"] == 0 and zero["cleared"] == 2 and zero["clear_median_s"] <= 2 * dt
    assert sum(zero["fault_counts"].values()) == 2 and zero["clean_fault_reports"] == {}
    assert stuck["reported"] == 0 and stuck["latencies_s"] == [None, None] and stuck["latency_median_s"] is None
    # counted from the first toe-off at or after the start: never longer, never negative
    for lat, step in zip(zero["latencies_s"], zero["step_latencies_s"]):
        assert step is None or 0.0 <= step <= lat
    assert stuck["step_latencies_s"] == [None, None]  # never reported


def test_the_first_step_after_a_fault_start_is_the_first_toe_off_of_either_foot():
    rec = simulate("stand:2,walk:6,stand:2", Subject(name="s", rate_hz=100.0), seed=4)
    t = np.asarray(rec.t_s)
    offs = sorted(float(t[i]) for load in (rec.load_left_n, rec.load_right_n)
                  for i in F.contact_edges(t, np.asarray(load), F.contact_threshold(np.asarray(load)))[1])
    assert offs and offs[0] > 1.5  # the wearer stands first
    assert R._first_step(rec, 0.0, t[-1]) == offs[0]  # a fault from the start shows at the first step
    mid = 0.5 * (offs[2] + offs[3])
    assert R._first_step(rec, mid, t[-1]) == offs[3]
    assert R._first_step(rec, offs[-1] + 0.01, t[-1]) is None  # standing to the end: never observable
    assert R._first_step(rec, 0.0, offs[0] - 0.01) is None  # ended before the first step


def test_an_offset_insole_is_expected_as_preloaded_or_negative_and_a_small_one_has_no_name():
    entry = lambda off: {"kind": "offset_insole", "leg": "right", "parameters": {"offset_n": off}}  # noqa: E731
    assert R.expected_fault_name(entry(F.PRELOAD_N)) == "insole_right_preloaded"
    assert R.expected_fault_name(entry(-30.0)) == "insole_right_negative"
    with pytest.raises(ValueError, match="no fault name"):
        R.expected_fault_name(entry(3.0))


def test_a_preloaded_insole_is_reported_and_adds_no_false_transition(recs, cfg):
    (row,) = R.fault_table({"syn": recs}, lambda: Detector(cfg), kinds=("preloaded_insole",), seed=2)
    assert row["false"] == row["false_clean"] == 0 and row["detected"] == row["detected_clean"], row  # (some late)
    assert row["reported"] == row["instances"] == len(recs), row
    assert max(row["step_latencies_s"]) <= 2.0, row["step_latencies_s"]


def test_harness_works_without_fault_reporting(recs, cfg):
    class Plain:
        def __init__(self):
            self._d = Detector(cfg)
            self.update = self._d.update

        def reset(self):
            self._d.reset()

        @property
        def mode(self):
            return self._d.mode

    (row,) = R.fault_table({"syn": recs[:1]}, Plain, kinds=("zero_insole",))
    assert row["reporting"] is False and row["reported"] is None and row["fault_counts"] is None
    assert "n/a" in R.fault_markdown([row])


def test_bad_arguments(recs, cfg):
    with pytest.raises(ValueError, match="recordings: no recordings given"):
        R.timing_error_curve({}, lambda: Detector(cfg))
    with pytest.raises(ValueError, match="kinds: 'melted'"):
        R.fault_table(recs, lambda: Detector(cfg), kinds=("melted",))


def test_run_robustness_writes_every_file(tmp_path, cfg):
    res = R.run_robustness(camargo_paths=[], synthetic_n=1, seed=5, out_dir=tmp_path,
                           make_detector=lambda: Detector(cfg),
                           shifts_s=(0.0, 0.1), jitter_s=(0.0,), jitter_only_s=(), kinds=("dropout",))
    for name in ("timing_curve.md", "timing_curve.png", "faults.md", "robustness.json"):
        assert (tmp_path / name).stat().st_size > 0, name
    data = json.loads((tmp_path / "robustness.json").read_text())
    assert [r["shift_s"] for r in data["timing_curve"]] == [0.0, 0.1]
    assert data["faults"][0]["kind"] == "dropout" and set(data["datasets"]) == {"synthetic"}
    assert res["seconds"]["total"] > 0 and "| synthetic | dropout |" in res["fault_table"]


def test_labelled_recordings_are_a_data_set_after_the_others_whose_perturbations_stay_as_they_were(tmp_path, cfg):
    """``recording_paths`` (CSV files, bags) come in as the ``recordings`` data set, after ``synthetic``: adding them
    leaves the synthetic subjects' seeded perturbations, and so their rows, unchanged."""
    from transition_detector.recording import write_csv
    from transition_detector.synth import Subject, simulate

    p = tmp_path / "w.csv"
    write_csv(simulate("stand:1,walk:6,stairs_up:6,walk:4,stand:1", Subject(name="w", rate_hz=100.0), seed=3), p)
    kw = dict(camargo_paths=[], synthetic_n=1, seed=5, make_detector=lambda: Detector(cfg), shifts_s=(0.05,),
              jitter_s=(0.025,), jitter_only_s=(), kinds=("zero_insole",))
    alone = R.run_robustness(out_dir=tmp_path / "a", **kw)
    both = R.run_robustness(out_dir=tmp_path / "b", recording_paths=[p], **kw)
    assert list(both["datasets"]) == ["synthetic", "recordings"]
    assert both["datasets"]["recordings"]["recordings"] == ["w"]
    assert both["datasets"]["recordings"]["labelled_transitions"] == 2
    syn = [r for r in both["timing_curve"] if r["dataset"] == "synthetic"]
    assert [(r["false"], r["detected"], r["edges"]) for r in syn] == \
        [(r["false"], r["detected"], r["edges"]) for r in alone["timing_curve"]]
    assert "| recordings | zero_insole |" in both["fault_table"]
    with pytest.raises(Exception, match="missing.csv: cannot open"):
        R.run_robustness(out_dir=tmp_path / "c", recording_paths=[tmp_path / "missing.csv"], **kw)
    from transition_detector.recording import Recording, read_csv

    r = read_csv(p)
    write_csv(Recording(r.t_s, r.thigh_left_deg, r.thigh_right_deg, r.load_left_n, r.load_right_n, name="u"),
              tmp_path / "unlabelled.csv")
    with pytest.raises(ValueError, match="unlabelled.csv: no labels"):  # every detection would be "false"
        R.run_robustness(out_dir=tmp_path / "d", recording_paths=[tmp_path / "unlabelled.csv"], **kw)


TRIALS = camargo_trials()


@pytest.mark.skipif(not TRIALS, reason="../shared/data/camargo_gt21 not present")
def test_camargo_trial_shifted_keeps_its_stances_and_runs_through_the_harness(cfg):
    from transition_detector.camargo import read_camargo

    rec = read_camargo(TRIALS[0])
    out = F.shift_contacts(rec, 0.1)
    for leg in F.LEGS:
        hs0, to0 = F.contact_edges(rec.t_s, getattr(rec, f"load_{leg}_n"), 20.0)
        hs1, to1 = F.contact_edges(out.t_s, getattr(out, f"load_{leg}_n"), 20.0)
        assert len(hs0) >= 5 and len(hs1) == len(hs0) and len(to1) == len(to0)
        inner = slice(1, -1)  # the first and last may be clipped at the ends of the trial
        np.testing.assert_allclose((rec.t_s[hs1] - rec.t_s[hs0])[inner], 0.1, atol=0.0051)
    rows = R.timing_error_curve({"camargo": [rec]}, lambda: Detector(cfg), shifts_s=(0.0, 0.1), jitter_s=(0.0,),
                                jitter_only_s=())
    assert all(r["labelled"] == 0 and r["accuracy_pct"] is None for r in rows)
    assert "| camargo | none | +0 | 0 |" in R.curve_table(rows)
