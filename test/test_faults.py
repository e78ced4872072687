"""Fault injection: each fault does exactly what it says, and nothing else."""
import copy
import math

import numpy as np
import pytest

from transition_detector import faults as F
from transition_detector.synth import Subject, simulate

COLS = ("t_s", "thigh_left_deg", "thigh_right_deg", "load_left_n", "load_right_n", "mode")


@pytest.fixture(scope="module")
def rec():
    return simulate("stand:1,walk:6,stand:1", Subject(name="t"), seed=1)


def snapshot(r):
    return {c: np.array(getattr(r, c), copy=True) for c in COLS}, copy.deepcopy(r.meta)


def assert_unchanged(r, snap):
    arrays, meta = snap
    for c in COLS:
        np.testing.assert_array_equal(getattr(r, c), arrays[c], err_msg=c)
    assert r.meta.keys() == meta.keys() and "faults" not in r.meta


def assert_same(a, b, cols):
    for c in cols:
        np.testing.assert_array_equal(getattr(a, c), getattr(b, c), err_msg=c)


def edges(r, leg):
    hs, to = F.contact_edges(r.t_s, getattr(r, f"load_{leg}_n"), F.CONTACT_THRESHOLD_N)
    return r.t_s[hs], r.t_s[to]


def phases(r, leg):
    """Durations of the complete stances and swings between edges."""
    hs, to = edges(r, leg)
    e = np.sort(np.concatenate([hs, to]))
    return np.diff(e)


def test_recording_has_the_contacts_the_tests_rely_on(rec):
    for leg in F.LEGS:
        hs, to = edges(rec, leg)
        assert len(hs) >= 3 and len(to) >= 3, leg


@pytest.mark.parametrize("shift", [0.1, -0.1, 0.15, -0.15, 0.025, -0.025, 0.0123])
def test_shift_moves_every_edge_by_the_shift_within_one_sample(rec, shift):
    snap = snapshot(rec)
    out = F.shift_contacts(rec, shift)
    dt = 1.0 / rec.rate_hz
    for leg in F.LEGS:
        (hs0, to0), (hs1, to1) = edges(rec, leg), edges(out, leg)
        assert len(hs1) == len(hs0) and len(to1) == len(to0), leg  # stance count preserved
        np.testing.assert_allclose(hs1 - hs0, shift, atol=dt + 1e-9)
        np.testing.assert_allclose(to1 - to0, shift, atol=dt + 1e-9)
        assert getattr(out, f"load_{leg}_n").min() >= 0.0
    assert_same(out, rec, ("t_s", "thigh_left_deg", "thigh_right_deg", "mode"))
    assert_unchanged(rec, snap)
    (f,) = out.meta["faults"]
    assert f["kind"] == "shift_contacts" and f["leg"] == "both"
    assert f["parameters"]["shift_s"] == shift and f["parameters"]["jitter_s"] == 0.0
    assert f["parameters"]["left"]["edges_clipped"] == 0


def test_a_shifted_stance_keeps_its_load_profile(rec):
    out = F.shift_contacts(rec, 0.1)  # 20 samples at 200 Hz: a pure translation of each stance
    hs0, to0 = F.contact_edges(rec.t_s, rec.load_left_n, 20.0)
    a, b = hs0[1], to0[2]  # a whole stance of the left foot (toe-off 0 precedes heel strike 0 here)
    assert rec.t_s[a] < rec.t_s[b]
    np.testing.assert_allclose(out.load_left_n[a + 20:b + 20], rec.load_left_n[a:b], atol=1e-9)


def test_zero_shift_is_the_identity(rec):
    out = F.shift_contacts(rec, 0.0)
    assert_same(out, rec, COLS)
    assert out.load_left_n is not rec.load_left_n  # new arrays


def test_jitter_moves_edges_independently_and_keeps_phases(rec):
    out = F.shift_contacts(rec, 0.05, jitter_s=0.05, seed=3)
    moves = []
    for leg in F.LEGS:
        (hs0, to0), (hs1, to1) = edges(rec, leg), edges(out, leg)
        assert len(hs1) == len(hs0) and len(to1) == len(to0)
        moves += list(hs1 - hs0) + list(to1 - to0)
        assert phases(out, leg).min() >= F.MIN_PHASE_S - 1.5 / rec.rate_hz
    moves = np.asarray(moves)
    assert 0.01 < moves.std() < 0.1 and abs(moves.mean() - 0.05) < 0.04
    again = F.shift_contacts(rec, 0.05, jitter_s=0.05, seed=3)
    assert_same(out, again, COLS)  # seeded
    other = F.shift_contacts(rec, 0.05, jitter_s=0.05, seed=4)
    assert not np.array_equal(out.load_left_n, other.load_left_n)


@pytest.mark.parametrize("shift,jitter", [(0.0, 0.4), (2.5, 0.0), (-1.5, 0.0), (0.3, 0.3)])
def test_huge_perturbations_are_clipped_never_merge_or_drop_a_stance(rec, shift, jitter):
    out = F.shift_contacts(rec, shift, jitter_s=jitter, seed=2)
    clipped = 0
    for leg in F.LEGS:
        (hs0, to0), (hs1, to1) = edges(rec, leg), edges(out, leg)
        assert len(hs1) == len(hs0) and len(to1) == len(to0), leg
        assert phases(out, leg).min() >= F.MIN_PHASE_S - 1.5 / rec.rate_hz
        clipped += out.meta["faults"][-1]["parameters"][leg]["edges_clipped"]
    assert clipped > 0


def test_stuck_insole_holds_the_value_in_the_interval_only(rec):
    snap = snapshot(rec)
    out = F.stuck_insole(rec, "left", 2.0, 4.0)
    m = (rec.t_s >= 2.0) & (rec.t_s <= 4.0)
    first = np.flatnonzero(m)[0]
    assert (out.load_left_n[m] == rec.load_left_n[first]).all()
    np.testing.assert_array_equal(out.load_left_n[~m], rec.load_left_n[~m])
    assert_same(out, rec, ("t_s", "thigh_left_deg", "thigh_right_deg", "load_right_n", "mode"))
    assert_unchanged(rec, snap)
    (f,) = out.meta["faults"]
    assert (f["kind"], f["leg"], f["t_start_s"], f["t_end_s"]) == ("stuck_insole", "left", 2.0, 4.0)
    assert f["parameters"]["value_n"] == rec.load_left_n[first]


def test_stuck_insole_at_a_given_value_to_the_end(rec):
    out = F.stuck_insole(rec, "right", 3.0, value_n=900.0)
    m = rec.t_s >= 3.0
    assert (out.load_right_n[m] == 900.0).all()
    np.testing.assert_array_equal(out.load_right_n[~m], rec.load_right_n[~m])
    assert out.meta["faults"][0]["t_end_s"] == rec.t_s[-1]


def test_zero_insole(rec):
    snap = snapshot(rec)
    out = F.zero_insole(rec, "right", 1.5, 5.0)
    m = (rec.t_s >= 1.5) & (rec.t_s <= 5.0)
    assert (out.load_right_n[m] == 0.0).all() and rec.load_right_n[m].max() > 300
    np.testing.assert_array_equal(out.load_right_n[~m], rec.load_right_n[~m])
    assert_same(out, rec, ("t_s", "thigh_left_deg", "thigh_right_deg", "load_left_n", "mode"))
    assert_unchanged(rec, snap)
    assert out.meta["faults"][0]["kind"] == "zero_insole"


def test_encoder_spikes_at_given_times(rec):
    snap = snapshot(rec)
    out = F.encoder_spikes(rec, "left", times_s=[1.0, 2.502, 4.0], amplitude_deg=40.0)
    d = out.thigh_left_deg - rec.thigh_left_deg
    idx = np.flatnonzero(d)
    np.testing.assert_allclose(rec.t_s[idx], [1.0, 2.5, 4.0], atol=0.5 / rec.rate_hz + 1e-9)
    np.testing.assert_allclose(d[idx], 40.0)
    assert_same(out, rec, ("t_s", "thigh_right_deg", "load_left_n", "load_right_n", "mode"))
    assert_unchanged(rec, snap)
    f = out.meta["faults"][0]
    assert f["kind"] == "encoder_spikes" and len(f["parameters"]["times_s"]) == 3
    assert F.fault_instances(f) == [(t, t) for t in f["parameters"]["times_s"]]


def test_encoder_spikes_every_period_from_a_random_phase(rec):
    out = F.encoder_spikes(rec, "right", every_s=1.0, amplitude_deg=-30.0, seed=5)
    idx = np.flatnonzero(out.thigh_right_deg != rec.thigh_right_deg)
    assert len(idx) in (int(rec.duration_s), int(rec.duration_s) + 1)
    np.testing.assert_allclose(np.diff(rec.t_s[idx]), 1.0, atol=1.0 / rec.rate_hz + 1e-9)
    np.testing.assert_allclose((out.thigh_right_deg - rec.thigh_right_deg)[idx], -30.0)
    other = F.encoder_spikes(rec, "right", every_s=1.0, seed=6)
    assert other.meta["faults"][0]["parameters"]["times_s"] != out.meta["faults"][0]["parameters"]["times_s"]


def test_dropout_removes_the_interval_with_its_labels(rec):
    snap = snapshot(rec)
    out = F.dropout(rec, 2.0, 0.05)
    keep = ~((rec.t_s >= 2.0) & (rec.t_s < 2.05))
    assert (~keep).sum() == 10 and len(out) == len(rec) - 10
    for c in COLS:
        np.testing.assert_array_equal(getattr(out, c), getattr(rec, c)[keep])
    assert np.diff(out.t_s).max() == pytest.approx(0.055)
    assert_unchanged(rec, snap)
    (f,) = out.meta["faults"]
    assert (f["kind"], f["t_start_s"], f["t_end_s"]) == ("dropout", 2.0, 2.05)


def test_dropouts_every_period(rec):
    out = F.dropouts(rec, every_s=1.5, duration_s=(0.03, 0.08), seed=1)
    gaps = out.meta["faults"]
    assert len(gaps) >= 3 and all(g["kind"] == "dropout" for g in gaps)
    assert all(0.03 <= g["parameters"]["duration_s"] <= 0.08 for g in gaps)
    starts = np.array([g["t_start_s"] for g in gaps])
    np.testing.assert_allclose(np.diff(starts), 1.5)
    assert len(out) == len(rec) - sum(g["parameters"]["samples"] for g in gaps)
    assert (np.diff(out.t_s) > 0.025).sum() == len(gaps)


def test_offset_insole_adds_the_offset_in_the_interval_only_and_does_not_clip(rec):
    snap = snapshot(rec)
    out = F.offset_insole(rec, "left", 2.0, 4.0, -30.0)
    m = (rec.t_s >= 2.0) & (rec.t_s <= 4.0)
    np.testing.assert_array_equal(out.load_left_n[m], rec.load_left_n[m] - 30.0)
    assert out.load_left_n[m].min() < 0  # a swing reads below zero
    np.testing.assert_array_equal(out.load_left_n[~m], rec.load_left_n[~m])
    assert_same(out, rec, ("t_s", "thigh_left_deg", "thigh_right_deg", "load_right_n", "mode"))
    assert_unchanged(rec, snap)
    (f,) = out.meta["faults"]
    assert (f["kind"], f["leg"], f["parameters"]["offset_n"]) == ("offset_insole", "left", -30.0)
    with pytest.raises(ValueError, match="offset_n: must not be 0"):
        F.offset_insole(rec, "left", 2.0, 4.0, 0.0)
    with pytest.raises(ValueError, match="offset_n: must be finite"):
        F.offset_insole(rec, "left", 2.0, 4.0, math.nan)


def test_faults_accumulate_in_meta(rec):
    out = F.zero_insole(F.shift_contacts(rec, 0.05), "left", 1.0, 2.0)
    assert [f["kind"] for f in out.meta["faults"]] == ["shift_contacts", "zero_insole"]
    assert "faults" not in rec.meta


@pytest.mark.parametrize("kind", F.SCENARIOS)
def test_inject_standard_scenarios(rec, kind):
    snap = snapshot(rec)
    out = F.inject(rec, kind, seed=3)
    entry_kind = "offset_insole" if kind == "preloaded_insole" else kind.replace("_loaded", "").replace("long_", "")
    assert out.meta["faults"] and all(f["kind"] == entry_kind for f in out.meta["faults"])
    again = F.inject(rec, kind, seed=3)
    assert_same(out, again, COLS)
    assert_unchanged(rec, snap)
    f = out.meta["faults"][0]
    if kind in ("stuck_insole", "zero_insole", "stuck_insole_loaded", "preloaded_insole"):
        assert f["t_start_s"] == pytest.approx(0.3 * rec.duration_s)
        assert f["t_end_s"] == pytest.approx(0.7 * rec.duration_s)
    if kind == "stuck_insole_loaded":
        assert f["parameters"]["value_n"] > 200
    if kind == "preloaded_insole":
        assert f["parameters"]["offset_n"] == F.PRELOAD_N
    if kind == "encoder_spikes":
        assert f["parameters"]["amplitude_deg"] == 40.0 and f["parameters"]["every_s"] == 2.0
    if kind == "dropout":
        assert all(0.03 <= g["parameters"]["duration_s"] <= 0.08 for g in out.meta["faults"])
    if kind == "long_dropout":
        assert all(0.12 <= g["parameters"]["duration_s"] <= 0.24 for g in out.meta["faults"])


def test_inject_picks_both_legs_over_seeds(rec):
    legs = {F.inject(rec, "zero_insole", seed=s).meta["faults"][0]["leg"] for s in range(12)}
    assert legs == {"left", "right"}


@pytest.mark.parametrize("call,match", [
    (lambda r: F.stuck_insole(r, "middle", 1.0), r"leg: 'middle'; allowed: left, right"),
    (lambda r: F.zero_insole(r, "left", -1.0), r"t_start_s: -1 s outside the recording"),
    (lambda r: F.zero_insole(r, "left", 3.0, 2.0), r"t_end_s: 2 s must be after t_start_s 3 s"),
    (lambda r: F.zero_insole(r, "left", 3.0, 99.0), r"t_end_s: 99 s outside the recording"),
    (lambda r: F.stuck_insole(r, "left", 1.0, value_n=-5.0), r"value_n: must be >= 0"),
    (lambda r: F.stuck_insole(r, "left", math.nan), r"t_start_s: must be finite"),
    (lambda r: F.dropout(r, 1.0, -0.05), r"duration_s: must be > 0"),
    (lambda r: F.dropout(r, 1.0, 0.0), r"duration_s: must be > 0"),
    (lambda r: F.dropout(r, 6.4, 1.0), r"outside the recording"),
    (lambda r: F.dropouts(r, every_s=0.0, duration_s=0.05), r"every_s: must be > 0"),
    (lambda r: F.dropouts(r, every_s=1.0, duration_s=(0.08, 0.03)), r"duration_s: lo 0.08 > hi 0.03"),
    (lambda r: F.dropouts(r, every_s=1.0, duration_s=2.0), r"must be shorter than every_s"),
    (lambda r: F.shift_contacts(r, math.inf), r"shift_s: must be finite"),
    (lambda r: F.shift_contacts(r, 0.1, jitter_s=-0.01), r"jitter_s: must be >= 0"),
    (lambda r: F.shift_contacts(r, 0.1, seed=-1), r"seed: expected an integer >= 0"),
    (lambda r: F.shift_contacts(r, 0.1, threshold_n=0.0), r"threshold_n: must be > 0"),
    (lambda r: F.encoder_spikes(r, "left"), r"give exactly one of times_s and every_s"),
    (lambda r: F.encoder_spikes(r, "left", times_s=[1.0], every_s=1.0), r"give exactly one of"),
    (lambda r: F.encoder_spikes(r, "left", times_s=[100.0]), r"times_s\[0\]: 100 s outside the recording"),
    (lambda r: F.encoder_spikes(r, "left", times_s=[]), r"times_s: empty"),
    (lambda r: F.encoder_spikes(r, "left", every_s=-2.0), r"every_s: must be > 0"),
    (lambda r: F.encoder_spikes(r, "left", times_s=[1.0], amplitude_deg=0.0), r"amplitude_deg: must not be 0"),
    (lambda r: F.inject(r, "melted"), r"kind: 'melted'; allowed: stuck_insole"),
    (lambda r: F.inject("not a recording", "dropout"), r"rec: expected a Recording"),
])
def test_bad_arguments_raise_value_error_with_one_line(rec, call, match):
    with pytest.raises(ValueError, match=match) as err:
        call(rec)
    assert "\n" not in str(err.value)
