"""The synthetic eWalk's human behaviours, measured on the rendered signals.

Every feature here is computed from the rendered thigh angles and foot loads
the way the detector forms them (first-order low-pass of 10 ms, heel strike
= load rising through 40 N after >= 0.15 s below 20 N, ICF-2 = largest
filtered angle of the swing minus the angle at that heel strike), not from
the simulator's key points; the simulator's step log (``meta["steps"]``)
only names each step.  Angles "rel" are above the wearer's measured standing
angle (offset + asymmetry + rom_scale * standing angle).
"""
import time
from collections import defaultdict
from dataclasses import asdict, replace

import numpy as np
import pytest
from scipy.signal import lfilter

from transition_detector import ConfigError
from transition_detector.synth import (DEMO_COURSE, ROM_RANGE, Subject, parse_course, population, random_course,
                                       sample_subject, simulate)

EXPECTED = [
    "walk_to_sit", "sit_to_walk", "walk_to_stair_ascent", "stair_ascent_to_walk",
    "walk_to_stair_descent", "stair_descent_to_walk", "walk_to_sit", "sit_to_walk",
]
HUMAN_FIELDS = ("initiation", "stopping", "landings", "turn_prob", "fast_retraction_deg", "stop_retraction_deg",
                "contact_bias_s", "contact_jitter_s", "rise_momentum_s")


def _lowpass(x, dt, tau=0.01):
    a = dt / (tau + dt)
    return lfilter([a], [1, -(1 - a)], x, zi=[(1 - a) * x[0]])[0]


def _heel_strikes(rec, on=40.0, off=20.0, min_swing=0.15, min_stance=0.08):
    """Per detected heel strike: leg, toe-off and heel-strike times, ICF-2, angles at the heel strike."""
    t = rec.t_s
    dt = float(np.median(np.diff(t)))
    th = [_lowpass(np.asarray(a, float), dt) for a in (rec.thigh_left_deg, rec.thigh_right_deg)]
    out = []
    for leg, x in enumerate((rec.load_left_n, rec.load_right_n)):
        contact, t_chg, i_to = x[0] >= on, t[0], None
        for i in range(len(t)):
            if contact:
                if x[i] < off and t[i] - t_chg >= min_stance:
                    contact, t_chg, i_to = False, t[i], i
            elif x[i] >= on:
                if t[i] - t_chg >= min_swing and i_to is not None:
                    peak = th[leg][i_to:i + 1].max()
                    out.append({"leg": leg, "t_to": t[i_to], "t_hs": t[i], "icf2": peak - th[leg][i],
                                "peak": peak, "hs": th[leg][i], "contra": th[1 - leg][i]})
                contact, t_chg = True, t[i]
    return out


def _steps_by_kind(rec):
    """Detected heel strikes matched (same leg, within 30 ms of the rendered load edge) to the step log."""
    s = rec.meta["subject"]
    ref = [s.offset_deg + s.asym_deg / 2 * (1 if leg else -1) + s.rom_scale * s.stand_angle_deg for leg in (0, 1)]
    log = defaultdict(list)
    for e in rec.meta["steps"]:
        log[0 if e["leg"] == "left" else 1].append(e)
    by = defaultdict(list)
    for d in _heel_strikes(rec):
        e = min(log[d["leg"]], key=lambda e: abs(e["t_hs_load_s"] - d["t_hs"]))
        if abs(e["t_hs_load_s"] - d["t_hs"]) > 0.03:
            continue
        by[e["kind"]].append({**d, "rom": s.rom_scale, "peak_rel": d["peak"] - ref[d["leg"]],
                              "hs_rel": d["hs"] - ref[d["leg"]], "contra_rel": d["contra"] - ref[1 - d["leg"]]})
    return by


def _population_steps(exact_insoles: bool):
    by = defaultdict(list)
    for i, subj in enumerate(population(12, seed=2024)):
        if exact_insoles:
            subj = replace(subj, contact_bias_s=0.0, contact_jitter_s=0.0)
        rng = np.random.default_rng([2024, i])
        rec = simulate(random_course(rng, repeats=2), subj, seed=int(rng.integers(0, 2**31)))
        for k, v in _steps_by_kind(rec).items():
            by[k] += v
    return by


@pytest.fixture(scope="module")
def pop_steps():
    """12 subjects of the (human) population on random courses: per step kind, the measured steps."""
    return _population_steps(exact_insoles=False)


@pytest.fixture(scope="module")
def exact_steps():
    """The same subjects and courses with exact insoles (no contact timing error): the kinematics alone."""
    return _population_steps(exact_insoles=True)


def _col(steps, key):
    return np.array([s[key] for s in steps])


def test_default_subject_is_the_clean_demo_wearer():
    s = Subject(name="demo")
    assert not s.human and not any(getattr(s, f) for f in HUMAN_FIELDS if f != "stop_retraction_deg")
    rec = simulate(subject=s, seed=7)
    assert [c.name for c in rec.changes()] == EXPECTED
    kinds = {e["kind"] for e in rec.meta["steps"]}
    assert not kinds & {"init1", "init2", "decel", "stop_beside", "stop_ahead", "turn_in", "turn_out",
                        "stair_top", "stair_bottom", "stair_bottom2"}
    for e in rec.meta["steps"]:  # no insole timing error: load edges are the kinematic ones
        assert e["t_hs_load_s"] == e["t_hs_s"] and e["t_to_load_s"] == e["t_to_s"]


def test_population_has_the_human_behaviours_and_keeps_the_demo_sequence():
    subs = population(40, seed=11)
    for s in subs:
        assert s.initiation and s.stopping and s.landings and s.human
        assert ROM_RANGE[0] <= s.rom_scale <= ROM_RANGE[1]
        assert -0.08 <= s.contact_bias_s <= 0.08 and 0.01 <= s.contact_jitter_s <= 0.03
        assert 0.2 <= s.turn_prob <= 0.6
    biases = np.array([s.contact_bias_s for s in subs])
    assert 0.015 < biases.std() < 0.045 and (biases > 0).any() and (biases < 0).any()
    for s in subs[:3]:  # a valid demo for a human wearer as well
        assert [c.name for c in simulate(DEMO_COURSE, s, seed=1).changes()] == EXPECTED


def test_rom_range_is_honoured():
    subs = population(60, seed=3, rom_range=(0.5, 0.8))
    rom = np.array([s.rom_scale for s in subs])
    assert rom.min() >= 0.5 and rom.max() <= 0.8 and rom.max() - rom.min() > 0.15
    assert abs(np.median(rom) - 0.65) < 0.05
    fixed = population(5, seed=3, rom_range=(0.6, 0.6))
    assert all(s.rom_scale == 0.6 for s in fixed)
    default = population(60, seed=3)
    assert all(0.85 <= s.rom_scale <= 1.05 for s in default)
    for bad in ((0.8, 0.5), (0.0, 0.5), (0.5,), "x"):
        with pytest.raises(ConfigError, match="rom_range"):
            population(2, seed=0, rom_range=bad)


def test_human_false_gives_the_old_easy_subject():
    rng_a, rng_b = np.random.default_rng(5), np.random.default_rng(5)
    a = sample_subject(rng_a, "a", human=False)
    b = sample_subject(rng_b, "a")
    assert not a.human
    assert asdict(a) == asdict(replace(b, **{f: getattr(Subject(), f) for f in HUMAN_FIELDS}))


def test_deterministic_for_course_subject_seed():
    subj = population(1, seed=9)[0]
    course = random_course(np.random.default_rng(4), repeats=1)
    a, b = simulate(course, subj, seed=12), simulate(course, subj, seed=12)
    for col in ("t_s", "thigh_left_deg", "thigh_right_deg", "load_left_n", "load_right_n", "mode"):
        assert np.array_equal(getattr(a, col), getattr(b, col)), col
    assert a.meta["steps"] == b.meta["steps"]
    c = simulate(course, subj, seed=13)
    assert len(c) != len(a) or not np.array_equal(c.thigh_left_deg, a.thigh_left_deg)


def test_stopping_steps_retract_before_landing(exact_steps, pop_steps):
    stops = exact_steps["stop_beside"] + exact_steps["stop_ahead"]
    assert len(exact_steps["stop_beside"]) >= 15 and len(exact_steps["stop_ahead"]) >= 15
    icf2 = _col(stops, "icf2")
    lo, med, hi = np.percentile(icf2, [5, 50, 95])
    assert 5.0 <= lo and 7.0 <= med <= 11.0 and hi <= 14.5, (lo, med, hi)  # people: 6..13.4
    assert icf2.min() > 3.5
    hs = _col(stops, "hs_rel")
    assert np.percentile(hs, 5) >= 2.0 and np.percentile(hs, 95) <= 12.0  # people: +6..+11
    ahead, beside = (np.median(_col(exact_steps[k], "hs_rel")) for k in ("stop_ahead", "stop_beside"))
    assert ahead > beside + 2  # a short step ahead lands more flexed than a step beside the other foot
    contra = _col(stops, "contra_rel")
    assert np.percentile(contra, 5) >= -1.0 and np.percentile(contra, 95) <= 10.0  # people: +0..+9
    peak = _col(stops, "peak_rel") / _col(stops, "rom")
    assert np.percentile(peak, 5) >= 8.0 and np.percentile(peak, 95) <= 26.0  # ~15-28 deg absolute
    # the step before decelerates: lower contact than steady level walking
    assert np.median(_col(exact_steps["decel"], "hs_rel")) < np.median(_col(exact_steps["walk"], "hs_rel")) - 3
    # with the insoles' timing error the stops scatter more but stay in the confusable band
    icf2 = _col(pop_steps["stop_beside"] + pop_steps["stop_ahead"], "icf2")
    lo, med, hi = np.percentile(icf2, [5, 50, 95])
    assert 3.0 <= lo and 7.0 <= med <= 11.0 and hi <= 15.0, (lo, med, hi)


def test_gait_initiation_first_steps_are_short(pop_steps):
    first, second, steady = pop_steps["init1"], pop_steps["init2"], pop_steps["walk"]
    assert len(first) >= 30 and len(second) >= 30
    hs = _col(first, "hs_rel")
    assert np.percentile(hs, 5) >= 3.0 and np.percentile(hs, 95) <= 16.0  # people: +6..+13
    icf2 = _col(first, "icf2")
    assert np.percentile(icf2, 5) >= 0.0 and np.percentile(icf2, 95) <= 10.0  # people: 1..8
    contra = _col(first, "contra_rel")
    # people: +0..+8; an insole late by up to 0.16 s sees the stance thigh already pushing off
    assert np.percentile(contra, 5) >= -5.0 and np.percentile(contra, 95) <= 10.0
    assert 1.5 <= np.median(contra) <= 6.5
    # second step in between first and steady, swing peak too
    for key in ("hs_rel", "peak_rel"):
        a, b, c = (np.median(_col(x, key)) for x in (first, second, steady))
        assert a < b < c, (key, a, b, c)


def test_steady_level_walking_matches_people(pop_steps):
    walk = pop_steps["walk"]
    hs, contra, icf2 = _col(walk, "hs_rel"), _col(walk, "contra_rel"), _col(walk, "icf2")
    assert np.percentile(hs, 5) >= 13.0 and np.percentile(hs, 95) <= 33.0  # people: +15..+33
    assert np.percentile(contra, 5) >= -31.0 and np.percentile(contra, 95) <= -8.0  # people: -8..-31
    assert np.percentile(icf2, 95) <= 9.0  # people: 0..8


def test_fast_walking_retracts_in_late_swing(pop_steps):
    fast = pop_steps["walk_fast"]
    assert len(fast) >= 80
    icf2 = _col(fast, "icf2")
    assert 5.0 <= icf2.mean() <= 9.0, icf2.mean()  # people: mean ~7
    assert 10.5 <= np.percentile(icf2, 95) <= 17.0, np.percentile(icf2, 95)  # people: p95 ~14
    assert icf2.mean() > _col(pop_steps["walk"], "icf2").mean() + 2
    peak = _col(fast, "peak_rel") / _col(fast, "rom")
    assert np.percentile(peak, 95) <= 40.0  # peak flexion up to ~40 deg absolute


def test_turn_steps_are_shorter_and_asymmetric(pop_steps):
    inside, outside, walk = pop_steps["turn_in"], pop_steps["turn_out"], pop_steps["walk"]
    assert len(inside) >= 10 and len(outside) >= 10
    m_in, m_out, m_walk = (np.median(_col(x, "hs_rel")) for x in (inside, outside, walk))
    assert m_in < m_out - 2 and m_in < m_walk - 3
    assert np.median(_col(inside, "peak_rel")) < np.median(_col(walk, "peak_rel")) - 2


def test_stairs_descent_and_landing_steps(pop_steps):
    sd = pop_steps["stairs_down"]
    drop = _col(sd, "icf2") / _col(sd, "rom")
    assert np.percentile(drop, 5) >= 14.0 and np.percentile(drop, 95) <= 30.0  # 17-27 deg x rom_scale
    assert 19.0 <= np.median(drop) <= 25.0
    contra = _col(sd, "contra_rel")  # the trailing thigh on the upper step is flexed at each contact
    assert contra.min() > 3.0 and np.percentile(contra, 5) >= 7.0 and np.percentile(contra, 95) <= 21.0
    bottom = pop_steps["stair_bottom"]  # first step off the bottom stair onto level ground
    assert len(bottom) >= 10
    icf2 = _col(bottom, "icf2")
    assert np.percentile(icf2, 5) >= 4.0 and np.percentile(icf2, 95) <= 15.0  # drop ~8-12 deg
    assert np.percentile(_col(bottom, "peak_rel") / _col(bottom, "rom"), 95) <= 32.0  # peak ~30 deg absolute
    assert _col(bottom, "contra_rel").min() > 5.0  # trailing thigh still flexed on the stair
    top = pop_steps["stair_top"]  # from the last stair onto the top landing: peak between stair and level
    peak = np.median(_col(top, "peak_rel") / _col(top, "rom"))
    level = np.median(_col(pop_steps["walk"], "peak_rel") / _col(pop_steps["walk"], "rom"))
    stair = np.median(_col(pop_steps["stairs_up"], "peak_rel") / _col(pop_steps["stairs_up"], "rom"))
    assert level + 6 < peak < stair - 6, (level, peak, stair)


def test_labels_stay_at_the_first_toe_off_of_the_new_mode():
    subj = population(1, seed=21)[0]
    rec = simulate("stand:1,walk:4,stairs_up:5,walk:4,stairs_down:5,walk:3,stand:1", subj, seed=2)
    steps = rec.meta["steps"]
    changes = rec.changes()
    assert [c.name for c in changes] == ["walk_to_stair_ascent", "stair_ascent_to_walk", "walk_to_stair_descent",
                                         "stair_descent_to_walk"]
    for c in changes:  # the label falls on the first sample at or after the toe-off of the new mode's first step
        k = min(range(len(steps)), key=lambda j: abs(steps[j]["t_to_s"] - c.t_s))
        assert steps[k]["mode"] == c.target.label and steps[k - 1]["mode"] == c.source.label
        assert 0.0 <= c.t_s - steps[k]["t_to_s"] < 1.0 / subj.rate_hz + 1e-9
    kinds = [e["kind"] for e in steps]
    assert kinds[kinds.index("stairs_up") - 1] != "stair_top"
    assert "stair_top" in kinds and "stair_bottom" in kinds


@pytest.mark.parametrize("bias", [0.05, -0.04])
def test_contact_bias_moves_the_load_edges_by_the_bias(bias):
    course = "stand:1,walk:8,stand:1,walk:6,stand:1"
    base = Subject(name="b", rate_hz=500.0)
    a = simulate(course, base, seed=3)
    b = simulate(course, replace(base, contact_bias_s=bias), seed=3)
    assert np.array_equal(a.thigh_left_deg, b.thigh_left_deg) and np.array_equal(a.mode, b.mode)
    ea, eb = _heel_strikes(a), _heel_strikes(b)
    assert len(ea) == len(eb) >= 12
    d_hs = np.array([y["t_hs"] - x["t_hs"] for x, y in zip(ea, eb)])
    d_to = np.array([y["t_to"] - x["t_to"] for x, y in zip(ea, eb)])
    tol = 1.5 / base.rate_hz
    assert np.all(np.abs(d_hs - bias) <= tol) and np.all(np.abs(d_to - bias) <= tol), (d_hs, d_to)
    for e in b.meta["steps"]:
        assert e["t_hs_load_s"] - e["t_hs_s"] == pytest.approx(bias)


def test_contact_jitter_scatters_each_edge():
    course = "stand:1,walk:30,stand:1"
    base = Subject(name="j", rate_hz=500.0)
    a = simulate(course, base, seed=4)
    b = simulate(course, replace(base, contact_jitter_s=0.02), seed=4)
    d = np.array([y["t_hs"] - x["t_hs"] for x, y in zip(_heel_strikes(a), _heel_strikes(b))])
    assert len(d) >= 28
    assert abs(d.mean()) < 0.012 and 0.012 < d.std() < 0.028 and np.abs(d).max() <= 2.5 * 0.02 + 0.004


def test_subject_fields_are_checked():
    for bad in ({"turn_prob": 1.5}, {"contact_jitter_s": -0.01}, {"contact_bias_s": 0.5},
                {"fast_retraction_deg": -1.0}):
        with pytest.raises(ConfigError, match=next(iter(bad))):
            simulate("stand:1,walk:2", Subject(**bad))


def test_population_renders_fast():
    t0 = time.perf_counter()
    n = 0
    for i, subj in enumerate(population(50, seed=0)):
        rng = np.random.default_rng([0, i, 1])
        n += len(simulate(random_course(rng, repeats=2), subj, seed=int(rng.integers(0, 2**31))))
    dt = time.perf_counter() - t0
    assert n > 500_000 and dt < 20.0, dt
    assert parse_course(DEMO_COURSE)  # the public API still parses the demo course
