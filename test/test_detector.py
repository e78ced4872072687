import math
from dataclasses import replace

import numpy as np

import pytest

from transition_detector import ConfigError, Detector, Mode, faults, load_config
from transition_detector.evaluation import replay, score
from transition_detector.synth import DEMO_COURSE, Subject, simulate

EXPECTED = [
    "walk_to_sit", "sit_to_walk", "walk_to_stair_ascent", "stair_ascent_to_walk",
    "walk_to_stair_descent", "stair_descent_to_walk", "walk_to_sit", "sit_to_walk",
]


def test_demo_course_every_transition_in_order(demo_recording):
    rep = replay(demo_recording, Detector.from_yaml())
    assert [t.name for t in rep.transitions] == EXPECTED
    sc = score(demo_recording, rep.transitions, rep.mode)
    assert sc.total_false == 0
    for name, s in sc.per.items():
        assert s.labelled == s.detected, name
    tr = rep.transitions[2]
    assert tr.feature == "icf1" and tr.value > tr.threshold
    assert tr.leg in ("left", "right")


@pytest.mark.parametrize("rate", [50.0, 200.0, 1000.0])
def test_same_config_works_at_any_rate(rate):
    rec = simulate(DEMO_COURSE, Subject(name="r", rate_hz=rate), seed=3)
    rep = replay(rec, Detector.from_yaml())
    assert [t.name for t in rep.transitions] == EXPECTED
    sc = score(rec, rep.transitions, rep.mode)
    assert all(abs(d) < 1.5 for s in sc.per.values() for d in s.delays_s)


def test_threshold_and_model_backends_identical_on_long_recordings():
    from transition_detector.sources import synthetic_population

    thr = Detector.from_yaml(backend="threshold")
    mod = Detector.from_yaml(backend="model")
    n_events = 0
    for rec in synthetic_population(3, seed=4242):
        a = replay(rec, thr, keep_events=True)
        b = replay(rec, mod, keep_events=True)
        assert a.transitions == b.transitions
        def same(ev):
            return [(t, leg, k, None if x != x else x) for t, leg, k, x in ev]

        assert same(a.events) == same(b.events)
        assert (a.mode == b.mode).all()
        n_events += len(a.events)
    assert n_events > 300


def _stand(det, n, dt, t=0.0):
    """Feed ``n`` quiet-standing samples ``dt`` apart after ``t``; returns the last stamp.  The loads sway by
    1 N, as a standing wearer's do (four channels repeating exactly are held readings, not a standing)."""
    for k in range(n):
        t += dt
        det.update(t, 5.0, 5.0, 350.0 + k % 2, 350.0)
    return t


def test_bad_samples_are_counted_not_raised():
    det = Detector.from_yaml()
    t = _stand(det, 200, 0.005)
    assert not det.stale
    before = det.samples
    assert det.update(t + 0.005, math.nan, 5.0, 350.0, 350.0) is None
    assert det.update(t + 0.005, 5.0, math.inf, 350.0, 350.0) is None
    assert det.update(t + 0.005, 200.0, 5.0, 350.0, 350.0) is None
    assert det.update(t + 0.005, 5.0, -181.0, 350.0, 350.0) is None
    assert det.update(t + 0.005, 5.0, 5.0, 350.0, math.inf) is None
    assert det.update(t, 5.0, 5.0, 350.0, 350.0) is None  # repeated stamp
    assert det.update(t - 1.0, 5.0, 5.0, 350.0, 350.0) is None  # backwards past max_gap_s: a clock fault
    assert det.update(math.nan, 5.0, 5.0, 350.0, 350.0) is None
    assert det.update(None, 5.0, 5.0, 350.0, 350.0) is None
    assert det.update(t + 0.005, "5", 5.0, 350.0, 350.0) is None
    assert det.rejected == {"not_finite": 4, "not_numeric": 2, "angle_range": 2, "time_not_increasing": 1,
                            "time_jump": 1, "spike": 0, "zero_filled": 0}
    assert det.samples == before
    det.update(t + 0.005, 5.0, 5.0, -3.0, 350.0)  # small offset: accepted as 0 N
    assert det.samples == before + 1 and det.fault_counts["insole_left_negative"] == 0
    det.update(t + 0.010, 5.0, 5.0, 350.0, -50.0)  # far below zero: still a sample, and the insole is named
    assert det.samples == before + 2 and sum(det.rejected.values()) == 10
    assert det.fault_counts["insole_right_negative"] == 1 and "insole_right_negative" in det.active_faults


def test_single_noisy_insole_samples_over_contact_are_no_heel_strike():
    """A heel strike needs two samples in a row at or over ``contact_on_n``, or one at twice it (a contact switch's
    edge is taken at once).  With 15-20 N of white noise on the insoles a swing's lone sample over 40 N set
    contact: before ``min_swing_s`` silently (the real heel strike then went unseen), after it as a heel strike
    mid-swing (synthetic seed 1000, 20 subjects: 15 and 28 false, 15 and 54 missed; now 0 and 1, 0 and 1)."""
    rec = simulate("stand:2,walk:6,stairs_up:10,walk:4,stairs_down:10,walk:4,stand:2", Subject(name="n"), seed=3)
    clean = replay(rec, Detector.from_yaml()).transitions
    rng = np.random.default_rng(1)
    noisy = replace(rec, load_left_n=rec.load_left_n + rng.normal(0.0, 18.0, len(rec)),
                    load_right_n=rec.load_right_n + rng.normal(0.0, 18.0, len(rec)))
    got = replay(noisy, Detector.from_yaml()).transitions
    assert [t.name for t in got] == [t.name for t in clean] and len(clean) == 4
    assert max(abs(a.t_s - b.t_s) for a, b in zip(got, clean)) < 0.05
    # one lone sample over contact (and under twice it), mid-swing, on a clean recording: no event there
    det, hs = Detector.from_yaml(), []
    det.set_event_sink(lambda t, leg, kind, value, feats: hs.append((t, leg)) if kind.name == "HS" else None)
    for row in rec.rows():
        det.update(*row)
    n_clean = len(hs)
    i = np.flatnonzero((rec.load_left_n < 1.0) & (rec.t_s > 4.0))[20]  # in a left swing
    spiked = replace(rec, load_left_n=np.where(np.arange(len(rec)) == i, 70.0, rec.load_left_n))
    det.reset()
    hs.clear()
    for row in spiked.rows():
        det.update(*row)
    assert len(hs) == n_clean


@pytest.mark.parametrize("sd", [30.0, 40.0])
def test_an_insoles_own_swing_noise_raises_its_heel_strike_bar(sd):
    """With 30-40 N of white noise (sd) two swing samples in a row still reach 40 N often enough to set contact
    mid-swing (synthetic seed 1000, 20 subjects: 26-36 false and 30-36 missed at 30 N).  The insole's swing readings
    (mean and mean absolute deviation, low-passed) set its bar: the mean plus six deviations, never under
    ``contact_on_n``; a quiet insole keeps ``contact_on_n``, so a clean recording's heel strikes do not move."""
    rec = simulate("stand:2,walk:6,stairs_up:10,walk:4,stairs_down:10,walk:4,stand:2", Subject(name="n"), seed=3)
    clean_det = Detector.from_yaml()
    clean = replay(rec, clean_det).transitions
    assert max(clean_det._left.nm + 6.0 * clean_det._left.nd, clean_det._right.nm + 6.0 * clean_det._right.nd) < 40.0
    rng = np.random.default_rng(2)
    noisy = replace(rec, load_left_n=rec.load_left_n + rng.normal(0.0, sd, len(rec)),
                    load_right_n=rec.load_right_n + rng.normal(0.0, sd, len(rec)))
    det, got = Detector.from_yaml(), []
    for row in noisy.rows():
        tr = det.update(*row)
        if tr is not None:
            got.append(tr)
        assert not (det._left.preload or det._right.preload)  # a noisy insole is not a preloaded one
    assert [t.name for t in got] == [t.name for t in clean] and len(clean) == 4
    assert max(abs(a.t_s - b.t_s) for a, b in zip(got, clean)) < 0.05
    assert det._left.nm + 6.0 * det._left.nd > 2.0 * det.config.events.contact_on_n  # the bar rose


def test_an_insole_reading_30_n_below_zero_loses_no_sample_and_no_transition():
    """A cell whose zero sits 30 N high reads about -30 N in every swing.  Those samples were dropped as
    "load_negative" (30 % of a walk), every swing became a gap, and synthetic subjects lost their stair
    transitions (helper-31's probe: 20 false and 22 missed in 20 subjects); read as 0 N they are a swing."""
    rec = simulate("stand:2,walk:6,stairs_up:10,walk:4,stairs_down:10,walk:4,stand:2", Subject(name="neg"),
                   seed=3)
    bad = replace(rec, load_left_n=rec.load_left_n - 30.0)
    clean, det = replay(rec, Detector.from_yaml()), Detector.from_yaml()
    off = replay(bad, det)
    assert sum(det.rejected.values()) == 0 and det.fault_counts["insole_left_negative"] > 0
    assert [t.name for t in off.transitions] == [t.name for t in clean.transitions]
    assert len(clean.transitions) == 4
    assert max(abs(a.t_s - b.t_s) for a, b in zip(off.transitions, clean.transitions)) < 0.05


@pytest.mark.parametrize("leg", ["left", "right"])
def test_an_insole_preloaded_by_30_n_is_named_and_read_from_its_thigh(leg):
    """An insole pressed in the shoe reads 30 N in every swing, over contact_off_n: its foot never leaves the
    ground, the stair swings' events were lost (helper-31's probe: 17 false, 27-31 missed in 20 synthetic subjects).
    It is named ``preloaded`` at the other foot's first toe-off after a stance in which it swung loaded, read from
    its thigh as a dead insole is, and alive again once it reads below contact_off_n."""
    rec = simulate("stand:2,walk:6,stairs_up:10,walk:4,stairs_down:10,walk:4,stand:2", Subject(name="pre"),
                   seed=3)
    col = f"load_{leg}_n"
    half = len(rec.t_s) // 2
    load = getattr(rec, col).copy()
    load[:half] += 30.0  # preloaded for the first half, then taken off
    bad = replace(rec, **{col: load})
    clean, det = replay(rec, Detector.from_yaml()), Detector.from_yaml()
    name, named, cleared = f"insole_{leg}_preloaded", None, None
    trs = []
    for i, row in enumerate(bad.rows()):
        tr = det.update(*row)
        if tr is not None:
            trs.append(tr)
        if named is None and name in det.active_faults:
            named = rec.t_s[i]
        elif named is not None and cleared is None and name not in det.active_faults:
            cleared = rec.t_s[i]
    off = det.config.events.contact_off_n
    first_step = rec.t_s[np.flatnonzero((rec.load_left_n < off) | (rec.load_right_n < off))[0]]  # a foot leaves
    assert named is not None and named - first_step <= 2.0, (named, first_step)
    assert cleared is not None and rec.t_s[half] <= cleared <= rec.t_s[half] + 2.0, (cleared, rec.t_s[half])
    assert [t.name for t in trs] == [t.name for t in clean.transitions]
    assert max(abs(a.t_s - b.t_s) for a, b in zip(trs, clean.transitions)) < 1.0
    # never on a healthy insole, nor on one read again after a fault (its stance then began unseen)
    for other in (rec, *(faults.inject(rec, kind, seed=s) for kind in ("zero_insole", "stuck_insole") for s in (1, 2))):
        healthy = Detector.from_yaml()
        for row in other.rows():
            healthy.update(*row)
            assert not healthy._left.preload and not healthy._right.preload, other.meta.get("faults")


def test_a_foot_shifted_while_sitting_down_after_a_stop_names_no_insole_preloaded():
    """Sitting down 0.5 s after the last step, the left foot slides back (its load under 5 N for 0.27 s): that
    "toe-off" ended a stance in which the right foot stayed loaded and the right thigh flexed 60 deg, onto the seat.
    The right insole was named preloaded, read as dead until walking resumed, and the whole sitting was lost
    (helper-33).  A walking stance extends its thigh; this one flexed."""
    rec = simulate("walk:6,stand:0.5,sit:6,walk:4", Subject(name="s", stopping=True, initiation=True), seed=4)
    ll = rec.load_left_n.copy()
    shifted = (rec.t_s >= 5.18) & (rec.t_s < 5.45)
    ll[shifted] = np.minimum(ll[shifted], 5.0)
    det, trs = Detector.from_yaml(), []
    for row in replace(rec, load_left_n=ll).rows():
        tr = det.update(*row)
        if tr is not None:
            trs.append(tr.name)
        assert not (det._left.preload or det._right.preload), row
    assert trs == ["walk_to_sit", "sit_to_walk"], trs


def test_gap_makes_mode_stale_until_resynced():
    det = Detector.from_yaml()
    t = _stand(det, 100, 0.01)
    assert not det.stale
    t += 0.5  # longer than max_gap_s
    det.update(t, 5.0, 5.0, 350.0, 350.0)
    assert det.stale and det.gaps == 1
    t_gap = t
    resync = det.config.events.resync_s
    while det.stale:
        t += 0.01
        det.update(t, 5.0, 5.0, 350.0, 350.0)
    assert resync <= t - t_gap < resync + 0.011


def test_no_decision_while_stale_after_gap(demo_recording):
    """A gap in the middle of a stair flight: no transition is made from half a swing."""
    rec = demo_recording
    det = Detector.from_yaml()
    out = []
    for i, row in enumerate(rec.rows()):
        if 3000 <= i < 3060:  # 0.3 s dropout at 200 Hz
            continue
        tr = det.update(*row)
        if tr:
            out.append(tr)
    assert det.gaps == 1
    assert [t.name for t in out] == EXPECTED


def test_reset_starts_over(demo_recording):
    det = Detector.from_yaml()
    a = replay(demo_recording, det).transitions
    det.set_mode(Mode.SIT)
    det.reset()
    assert det.mode is Mode.WALK and det.stale
    assert replay(demo_recording, det).transitions == a


def test_ramps_and_speed_changes_raise_no_transition():
    rec = simulate("stand:2,walk:6,ramp_up:12,ramp_down:12,walk_fast:12,walk_slow:12,stand:1",
                   Subject(name="ramps", rom_scale=1.05, offset_deg=3.0, rate_hz=200.0), seed=11)
    assert rec.changes() == []
    assert replay(rec, Detector.from_yaml()).transitions == []


def test_doctest_of_detector():
    import doctest

    import transition_detector.detector as mod

    res = doctest.testmod(mod)
    assert res.attempted > 0 and res.failed == 0


@pytest.mark.parametrize("mode", [Mode.STAIR_ASCENT, Mode.STAIR_DESCENT])
def test_quiet_standing_ends_a_stair_mode_unless_disabled(mode):
    det = Detector.from_yaml()
    t = _stand(det, 40, 0.005)  # fresh after resync, not yet quiet for standing_hold_s
    det.set_mode(mode)
    got = []
    for k in range(200):
        t += 0.005
        tr = det.update(t, 5.0, 5.0, 350.0 + k % 3, 350.0)  # a standing wearer's sway moves the insoles
        if tr is not None:
            got.append(tr)
    assert len(got) == 1 and got[0].source == mode and got[0].target == Mode.WALK
    # both thighs at their standing angles: standing on the level after 0.2 s
    assert got[0].feature == "standing_s" and got[0].value >= 0.2 and got[0].leg == "both"
    assert det.mode == Mode.WALK
    # still, but one thigh flexed (the feet on different steps, a pause on the flight): quiet standing_hold_s
    det = Detector.from_yaml()
    t = _stand(det, 200, 0.005)
    det.set_mode(mode)
    got = []
    for k in range(200):
        t += 0.005
        tr = det.update(t, 22.0, 5.0, 350.0 + k % 3, 350.0)
        if tr is not None:
            got.append((k, tr))
    assert len(got) == 1 and got[0][1].target == Mode.WALK and got[0][1].value >= 0.5
    assert det._stop_t == -math.inf  # feet on two steps: no stop a step-to wearer makes (helper-21)
    off = Detector.from_yaml(standing_ends_stairs=0.0)
    t = _stand(off, 40, 0.005)
    off.set_mode(mode)
    assert all(off.update(t + 0.005 * (i + 1), 5.0, 5.0, 350.0 + i % 3, 350.0) is None for i in range(200))
    assert off.mode == mode


@pytest.mark.parametrize("rate", [100.0, 1000.0])
def test_a_stop_at_the_bottom_of_the_stairs_ends_the_descent_once_both_thighs_stand(rate):
    """A bottom stop: the last descent step lands with the trailing thigh still flexed on the stair, that leg
    steps down beside it and both settle to standing.  No heel strike shows a level step (the trailing thigh never
    trails behind), so quiet standing (0.5 s) used to end the descent 1.5-2.1 s after the label; on a flight
    both thighs never stand near their standing angles together.  Now: 0.2 s after they do."""
    from conftest import keyed_rows

    dt = 1.0 / rate
    det = Detector.from_yaml()
    t = 0.0
    for k in range(int(1.0 * rate)):  # quiet standing at 0 / 0 deg: the standing angles
        t += dt
        det.update(t, 0.0, 0.0, 350.0 + k % 2, 350.0)
    det.set_mode(Mode.STAIR_DESCENT)
    # (t from the start of the closing stance, s) -> (left thigh, right thigh, left load, right load): the right
    # foot landed on the floor; the left stands on the last stair, flexed, then swings down beside it
    keys = [(0.0, 15.0, 7.0, 450.0, 250.0), (0.15, 17.0, 6.0, 20.0, 650.0), (0.3, 13.0, 4.0, 0.0, 700.0),
            (0.5, 3.0, 3.0, 0.0, 700.0), (0.52, 3.0, 3.0, 200.0, 500.0), (0.95, 0.0, 0.0, 350.0, 350.0),
            (2.5, 0.0, 0.0, 350.0, 350.0)]
    got = []
    for row in keyed_rows(t, rate, keys):
        tr = det.update(*row)
        if tr is not None:
            got.append((row[0] - t, tr))
    assert [(tr.source, tr.target) for _, tr in got] == [(Mode.STAIR_DESCENT, Mode.WALK)]
    u, tr = got[0]
    assert tr.feature == "standing_s" and "upright" in det.mode_reason
    # the thighs are within 8 deg of standing from ~0.45 s (still from ~0.55 s): well before 0.5 s of quiet standing
    assert 0.6 < u < 1.0, u


@pytest.mark.parametrize("rate", [200.0, 1000.0])
def test_a_stand_up_beside_an_insole_that_fails_while_seated_is_read_from_the_other_foot(rate):
    """The right insole reads zero from the middle of a sitting, so it is not named (that needs a step).  The stand-up
    moves the weight onto the feet, but only the left one shows it: 420 N, short of 1.2 x the 400 N both feet
    carried seated, so the thighs' rise off the seat was refused and S->W came at the sit boundary, half-way up
    (helper-32's sit/stand with an insole zero: 1.5-2.5 s after the lean began).  Nobody stands up with a foot off
    the floor and both thighs rising together: that foot's insole is unread, and the left foot's own load (2.1 x
    its seated 200 N, 60 % of the standing load) decided, at the rise (10.6-10.85 s).  Now half the standing load
    on the left foot alone, during the lean, is seat-off: S->W before the thighs leave the seat."""
    from conftest import stand_up_beside_an_insole_zeroed_seated

    det = Detector.from_yaml()
    got = [(row[0], tr) for row in stand_up_beside_an_insole_zeroed_seated(rate)
           if (tr := det.update(*row)) is not None]
    assert [(tr.source, tr.target) for _, tr in got] == [(Mode.WALK, Mode.SIT), (Mode.SIT, Mode.WALK)], got
    t_up, tr = got[1]
    assert tr.feature == "foot_load" and tr.leg == "left" and 10.3 < t_up < 10.5, got  # (350 N of 700 at 10.41 s)
    assert "insole_right_zero" not in det.active_faults  # (not named: no step yet)
    # the other way round (helper-35): seated, the right foot lifted off the floor, the left braced at 1.25 x its
    # seated load, then a lean back that a pelvis-frame encoder reads as both thighs rising 10 deg: no stand-up (the
    # left foot carries 18 % of the standing load, not the 35 % of a foot rising)
    from conftest import one_foot_lifted_lean_back

    det = Detector.from_yaml()
    got = [tr.name for tr in (det.update(*row) for row in one_foot_lifted_lean_back(rate)) if tr is not None]
    assert got == ["walk_to_sit"], got


def test_walking_off_the_stairs_when_the_stance_foot_leaves_as_this_one_lands_is_a_level_step():
    """S1000-04 walks off the stairs briskly: at the first level heel strike the other foot (on the floor, its
    thigh 11 deg behind standing) left 30 ms before, so there was no supporting thigh to read and the descent
    ran on to the next heel strike, 1.55 s after the label (a false and a missed transition).  The other thigh
    at its toe-off, that recent, judges the step."""
    from transition_detector.sources import synthetic_population

    rec = list(synthetic_population(5, seed=1000))[4]
    res = replay(rec, Detector.from_yaml())
    ends = [tr for tr in res.transitions if tr.source is Mode.STAIR_DESCENT and 16.0 < tr.t_s < 18.5]
    assert len(ends) == 1 and ends[0].feature == "contra_hs" and ends[0].value < -5.0
    assert ends[0].t_s - 16.5 < 1.2, ends[0].t_s  # label at 16.50 s; the next heel strike was at 18.06 s
    s = score(rec, res.transitions, res.mode)
    assert s.total_false == 0 and not s.missed


def test_an_insole_that_sticks_while_a_descent_waits_for_its_toe_off_still_confirms_it():
    """A W->SD met at a heel strike waits for the other foot's toe-off.  If that insole sticks just after the heel
    strike (not yet named: it needs a swing), no toe-off comes and the descent lapsed, to fire a step later, 1.5 s
    after the label (S5000-00 of the robustness run).  An insole whose load has not moved for 0.1 s is read by its
    thigh leaving the stance, as a dead one is."""
    from transition_detector import faults
    from transition_detector.sources import synthetic_population

    checked = 0
    for rec in list(synthetic_population(3, seed=5000)):
        det = Detector.from_yaml()
        waits = []  # (heel strike stamp, the other leg) of each W->SD held for the toe-off
        for row in rec.rows():
            before = det._pend
            det.update(*row)
            if det._pend is not None and det._pend is not before:
                waits.append((row[0], det._pend[1].name))
        for t_hs, other in waits:
            clean = [tr for tr in replay(rec, Detector.from_yaml()).transitions
                     if tr.target is Mode.STAIR_DESCENT and t_hs <= tr.t_s <= t_hs + 0.6]
            if not clean:
                continue  # a stopping step's W->SD that lapsed
            bad = faults.stuck_insole(rec, other, t_hs + 0.05, t_hs + 3.0)
            got = [tr for tr in replay(bad, Detector.from_yaml()).transitions
                   if tr.target is Mode.STAIR_DESCENT and t_hs <= tr.t_s <= t_hs + 0.6]
            assert got, (rec.name, t_hs, other)
            checked += 1
    assert checked >= 4


def test_a_wearer_who_goes_on_down_after_standing_upright_on_a_step_is_left_to_quiet_standing():
    """Step-to stairs (both feet on each step, a pause between): the stair stop ended the descent at every pause
    and the next step began it again (helper probe: 118 -> 349 false transitions).  A descent that resumes within
    2 s of a stop by standing shows a step-to wearer: from then on only 1.5 s of quiet standing ends a stair mode
    (0.5 s ended it at every pause of 0.6 s or more)."""
    from conftest import step_to_descent_rows

    det = Detector.from_yaml()
    got = []
    for row in step_to_descent_rows():
        tr = det.update(*row)
        if tr is not None:
            got.append((tr, det.mode_reason))
    kinds = [(tr.source, tr.target, tr.feature) for tr, _ in got]
    sd, w = Mode.STAIR_DESCENT, Mode.WALK
    assert kinds == [(w, sd, "icf2"), (sd, w, "standing_s"), (w, sd, "icf2"), (sd, w, "standing_s")], got
    assert "upright" in got[1][1] and got[1][0].threshold == 0.2  # the first pause: the stop (0.2 s)
    assert "step-to" in got[3][1] and got[3][0].value >= 1.5  # after going on down: quiet standing, 1.5 s
    assert det._step_to
    det.reset()  # a new wearer: the stop again
    assert not det._step_to
    # a stair mode given (set_mode) while the wearer stands is no stop of theirs: it is not undone at once,
    # and its end marks nothing (helper-21: it made the climb after it a step-to wearer's)
    rows = step_to_descent_rows()
    for i, row in enumerate(rows[:200]):
        if i == 100:
            det.set_mode(Mode.STAIR_DESCENT)
            t_set = row[0]
        tr = det.update(*row)
        if tr is not None:
            assert tr.t_s - t_set >= 0.2 and det._stop_t == -math.inf
    # a clock stepping back leaves no stamp of the old clock ahead of the new one
    det.reset()
    for row in rows[:600]:
        det.update(*row)
    assert det._stop_t > 0.0 and det._t_last > 0.0
    for k, row in enumerate(rows[600:700]):
        det.update(row[0] - 3.0, *row[1:])
    assert det._stop_t == -math.inf and det._t_last == -math.inf


def test_readings_held_by_a_bridge_are_no_standing_and_no_gait_event():
    """A bridge that repeats the last reading while the sensors are lost: all four channels frozen mid-flight
    read as standing still (SD->W, then W->SD at the next step), and the swing frozen mid-flexion made a
    "flexion peak" where its velocity decayed.  Readings that repeat exactly from a sample taken while a thigh
    moved are held: no gait event, no standing.  (A still thigh may repeat: noise-free data stands still.)"""
    held = 0
    for course, mode in (("stand:2,walk:4,stairs_down:10,walk:4,stand:2", Mode.STAIR_DESCENT),
                         ("stand:2,walk:4,stairs_up:10,walk:4,stand:2", Mode.STAIR_ASCENT)):
        rec = simulate(course, Subject(name="h", rate_hz=100.0), seed=8)
        base = [tr.name for tr in replay(rec, Detector.from_yaml()).transitions]
        t = rec.t_s
        (start,) = [c.t_s for c in rec.changes() if c.target is mode]
        v = np.abs(np.gradient(rec.thigh_left_deg, t))
        for i0 in np.flatnonzero((t > start + 1.0) & (t < start + 7.0) & (v > 100.0))[::7]:  # a thigh swinging
            i1 = int(np.searchsorted(t, t[i0] + 1.0))
            cols = {}
            for k in ("thigh_left_deg", "thigh_right_deg", "load_left_n", "load_right_n"):
                x = getattr(rec, k).copy()
                x[i0:i1] = x[i0]
                cols[k] = x
            det = Detector.from_yaml()
            trs = replay(_rec_like(rec, **cols), det).transitions
            assert [tr.name for tr in trs] == base, (mode, t[i0])
            held += det.fault_counts["dropout"]  # the readings' return is a dropout's end
    assert held >= 8



# -- real wearers (issue 8) -------------------------------------------------------------

def _rec_like(rec, **arrays):
    from transition_detector.recording import Recording

    cols = {k: getattr(rec, k) for k in ("t_s", "thigh_left_deg", "thigh_right_deg", "load_left_n", "load_right_n")}
    cols.update(arrays)
    return Recording(mode=rec.mode, name=rec.name, meta=dict(rec.meta), **cols)


def test_a_recording_that_starts_seated_is_sit_from_its_first_decision():
    from transition_detector.recording import Recording

    rec = simulate("sit:4,stand:2,walk:6,stand:1", Subject(name="s", rate_hz=200.0), seed=2)
    i0 = int(np.searchsorted(rec.t_s, 2.5))  # seated by then
    sub = Recording(rec.t_s[i0:], rec.thigh_left_deg[i0:], rec.thigh_right_deg[i0:], rec.load_left_n[i0:],
                    rec.load_right_n[i0:], mode=rec.mode[i0:], name="seated-start")
    det = Detector.from_yaml()
    rep = replay(sub, det)
    fresh = np.flatnonzero(~rep.stale)
    assert Mode(rep.mode[fresh[0]]) is Mode.SIT
    assert [t.name for t in rep.transitions] == ["sit_to_walk"]
    det2 = Detector.from_yaml()
    for row in list(sub.rows())[:100]:
        det2.update(*row)
    assert det2.mode is Mode.SIT and det2.mode_reason.startswith("posture at start: seated")


def test_stand_up_fires_early_in_the_rise_and_sit_down_during_the_descent():
    from transition_detector.sources import synthetic_population

    stand, sit = [], []
    for rec in synthetic_population(8, seed=77):
        rep = replay(rec, Detector.from_yaml())
        sc = score(rec, rep.transitions, rep.mode)
        stand += sc.per["sit_to_walk"].delays_s
        sit += sc.per["walk_to_sit"].delays_s
    assert len(stand) >= 12 and len(sit) >= 12
    assert np.median(stand) <= 0.5 and max(stand) <= 0.8
    assert min(sit) > 0.0 and max(sit) <= 1.5  # after the movement starts, before it ends


def test_a_sit_down_is_read_at_its_onset_above_the_learnt_standing_angles():
    """``sit_onset_deg``: both thighs 15 deg above the standing angles learnt, together and flexing, both feet
    planted for ``sit_min_double_support_s``, is a sit-down under way; the sit boundary (35 deg) is only reached
    half-way down.  Without a standing seen (the 5 deg default reference) only the boundary decides."""
    rec = simulate("stand:3,sit:4,stand:2", Subject(name="o", rate_hz=200.0), seed=5)
    onset = replay(rec, Detector.from_yaml()).transitions
    boundary = replay(rec, Detector.from_yaml(sit_onset_deg=0.0)).transitions
    assert [t.name for t in onset] == [t.name for t in boundary] == ["walk_to_sit", "sit_to_walk"]
    i = int(np.searchsorted(rec.t_s, onset[0].t_s))
    j = int(np.searchsorted(rec.t_s, boundary[0].t_s))
    assert max(rec.thigh_left_deg[i], rec.thigh_right_deg[i]) < 30.0 <= min(rec.thigh_left_deg[j],
                                                                            rec.thigh_right_deg[j])
    begins = rec.t_s[int(np.argmax(rec.mode == int(Mode.SIT)))]
    assert 0.0 < onset[0].t_s - begins < boundary[0].t_s - begins - 0.1
    assert onset[1].t_s == boundary[1].t_s  # the stand-up is not changed
    # no quiet standing before the sit-down (the recording starts in its first second): the boundary decides
    late = rec.t_s >= rec.t_s[0] + 2.8
    cut = replace(rec, t_s=rec.t_s[late], thigh_left_deg=rec.thigh_left_deg[late],
                  thigh_right_deg=rec.thigh_right_deg[late], load_left_n=rec.load_left_n[late],
                  load_right_n=rec.load_right_n[late], mode=rec.mode[late])
    cut_boundary = replay(cut, Detector.from_yaml(sit_onset_deg=0.0)).transitions[0].t_s
    assert replay(cut, Detector.from_yaml()).transitions[0].t_s == cut_boundary > onset[0].t_s + 0.1
    # (the boundary there is 35 deg; with the standing angles learnt it stands 30 deg above them: 5 ms apart here)
    assert abs(cut_boundary - boundary[0].t_s) < 0.01


def test_a_fast_swing_with_both_insoles_loaded_is_not_a_sit_down():
    """An insole stuck loaded: a swing crossing the sit boundary must not read as sitting down."""
    rec = simulate("stand:2,walk:8,stairs_up:6,walk:6,walk_fast:10,stand:2", Subject(name="f", rate_hz=200.0), seed=4)
    stuck = _rec_like(rec, load_left_n=np.full(len(rec), 380.0))
    assert "walk_to_sit" not in [t.name for t in replay(stuck, Detector.from_yaml()).transitions]


@pytest.mark.parametrize("other_deg, rate_dps, sits", [
    (lambda t, th: 5.0, 330.0, False),          # one thigh swings at 330 deg/s, the other stands
    (lambda t, th: 70.0 - th, 100.0, False),     # a stair step: the thighs pass each other
    (lambda t, th: th, 330.0, False),            # both, but faster than any sit-down
    (lambda t, th: th - 2.0, 100.0, True),       # both thighs flex together at a sit-down's pace
])
def test_sit_crossing_gates(other_deg, rate_dps, sits):
    det = Detector.from_yaml()
    t = _stand(det, 200, 0.005)
    th = 5.0
    got = []
    while th < 60.0:
        t += 0.005
        th += rate_dps * 0.005
        tr = det.update(t, th, other_deg(t, th), 350.0, 350.0)  # both insoles read loaded
        if tr:
            got.append(tr.name)
    assert got == (["walk_to_sit"] if sits else [])


def test_one_step_in_the_new_mode_before_the_next_transition():
    det = Detector.from_yaml()
    assert det.config.events.one_step_rule == 1.0
    rec = simulate("stand:2,walk:4,stairs_up:6,walk:4,stand:1", Subject(name="o", rate_hz=200.0), seed=9)
    rep = replay(rec, det)
    trs = rep.transitions
    for a, b in zip(trs, trs[1:]):
        assert b.t_s - a.t_s > 0.3, (a, b)


def test_encoder_spikes_are_dropped_named_and_add_no_transition(demo_recording):
    rec = demo_recording
    base = [t.name for t in replay(rec, Detector.from_yaml()).transitions]
    th = rec.thigh_left_deg.copy()
    idx = np.arange(150, len(th), 397)  # a +40 deg single-sample spike about every 2 s
    th[idx] += 40.0
    det = Detector.from_yaml()
    seen = set()
    out = []
    for row in _rec_like(rec, thigh_left_deg=th).rows():
        tr = det.update(*row)
        if tr:
            out.append(tr.name)
        seen.update(det.active_faults)
    assert out == base
    assert det.rejected["spike"] == len(idx)
    assert "encoder_left_spike" in seen and det.fault_counts["encoder_left_spike"] == len(idx)


@pytest.mark.parametrize("noise", [0.5, 1.0])
def test_a_noisy_encoder_at_1_khz_is_no_spike_and_a_spike_on_it_still_is(noise):
    """At 1 kHz the rate limit is 1.5 deg per sample (1500 deg/s), and white encoder noise of 0.5-1 deg moves a sample
    more than that from the last one 6-30 % of the time: dropped as spikes, and encoder_<leg>_spike named about 30
    times a second on a healthy encoder (the demo course, 0.5 deg: 2 868 samples in 50 s).  The limit now adds six
    times the encoder's own noise, learnt from its prediction error; +40 deg spikes stand far outside it."""
    rec = simulate(DEMO_COURSE, Subject(name="n", rate_hz=1000.0, noise_deg=noise), seed=7)
    det = Detector.from_yaml()
    base = [t.name for t in replay(rec, det).transitions]
    assert det.rejected["spike"] == 0 and det.fault_counts["encoder_left_spike"] == 0, det.rejected
    assert len(base) == 8
    th = rec.thigh_left_deg.copy()
    idx = np.arange(1500, len(th), 1997)  # a +40 deg single-sample spike about every 2 s
    th[idx] += 40.0
    det = Detector.from_yaml()
    out = [t.name for t in replay(_rec_like(rec, thigh_left_deg=th), det).transitions]
    assert out == base
    assert det.rejected["spike"] == len(idx) and det.fault_counts["encoder_left_spike"] == len(idx)


@pytest.mark.parametrize("n", [2, 3, 4, 5, 8])
def test_a_spike_lasting_several_samples_is_dropped_whole_at_100_hz(n):
    """The rate limit grew with the time since the last accepted sample, so at 100 Hz the third sample of a +40 deg
    spike passed it (1500 deg/s x 30 ms = 45 deg) and read as a swing: W->SA on level ground.  Within a spike a
    sample is now judged against where the thigh was heading."""
    rec = simulate("stand:2,walk:20,stand:2", Subject(name="p", rate_hz=100.0), seed=11)
    base = [t.name for t in replay(rec, Detector.from_yaml()).transitions]
    th = rec.thigh_left_deg.copy()
    starts = np.arange(250, len(th) - 10, 137)  # every 1.37 s, so every phase of the gait is hit
    for k in range(n):
        th[starts + k] += 40.0
    det = Detector.from_yaml()
    out = [tr.name for row in _rec_like(rec, thigh_left_deg=th).rows() if (tr := det.update(*row))]
    assert out == base
    if n > 5:  # longer than 50 ms: a step of the angle (a restart that keeps the mode), never motion
        assert det.gaps > 0
        return
    assert det.rejected["spike"] == n * len(starts)
    assert det.fault_counts["encoder_left_spike"] == n * len(starts)
    assert det.fault_counts["dropout"] == 0 and det.gaps == 0  # a spike is not a gap


def test_a_zero_insole_reading_noise_stays_named_and_adds_no_transition():
    """A dead line is not silent.  A zero insole reading 0-9 N of noise moved the 2 N liveness anchor, so it was
    named at a heel strike of the other foot and revived at the next noise sample, over and over: each revival took
    the noise for a foot in swing.  An unloaded insole now lives only by a contact (contact_on_n)."""
    rec = simulate("stand:2,walk:12,stairs_up:6,walk:6,stand:2", Subject(name="d", rate_hz=200.0), seed=6)
    base = [t.name for t in replay(rec, Detector.from_yaml()).transitions]
    t = rec.t_s
    right = rec.load_right_n.copy()
    i0 = int(np.searchsorted(t, 4.0))
    right[i0:] = np.abs(np.random.default_rng(0).normal(0.0, 3.0, len(t) - i0))
    det = Detector.from_yaml()
    named = None
    out = []
    for i, row in enumerate(_rec_like(rec, load_right_n=right).rows()):
        tr = det.update(*row)
        if tr:
            out.append(tr.name)
        if named is None:
            if "insole_right_zero" in det.active_faults:
                named = t[i]
        else:
            assert "insole_right_zero" in det.active_faults, (named, t[i])
    assert named is not None and named - t[i0] <= 2.0
    assert out == base


def test_a_second_insole_failing_is_named_too():
    """Liveness asked the other insole's load to have moved since this one's stopped, which a dead insole never
    does: with the right insole reading zero, the left one then sticking was never named."""
    rec = simulate("stand:2,walk:16,stand:2", Subject(name="d", rate_hz=200.0), seed=6)
    t = rec.t_s
    right = rec.load_right_n.copy()
    left = rec.load_left_n.copy()
    i0 = int(np.searchsorted(t, 4.0))
    i1 = int(np.flatnonzero((t > 9.0) & (left > 300.0))[0]) + 20  # mid-stance: stuck loaded
    right[i0:] = 0.0
    left[i1:] = left[i1]
    det = Detector.from_yaml()
    named = {}
    for i, row in enumerate(_rec_like(rec, load_left_n=left, load_right_n=right).rows()):
        det.update(*row)
        for f in det.active_faults:
            named.setdefault(f, t[i])
    assert set(named) == {"insole_right_zero", "insole_left_stuck"}, named
    assert named["insole_right_zero"] - t[i0] <= 2.0
    assert named["insole_left_stuck"] - t[i1] <= 2.0


def test_an_insole_stuck_mid_stance_is_named_at_the_other_foots_heel_strike_and_a_constant_stance_is_not():
    """A loaded insole that sticks mid-stance was named only when its own thigh had swung 20 deg (0.9-4.5 s after
    the wearer's first step in the robustness run, when that step was a short stopping one).  Single support
    moves a live foot's load by a tenth of the body weight or more: one that moved in this stance and then not
    at all through the other foot's swing is stuck.  A stance read at one constant value (a contact switch, or a
    load filled in from a kinematic contact, as the Camargo reader does between force plates) is not."""
    from conftest import stuck_mid_stance

    rec, left, i1 = stuck_mid_stance()
    t = rec.t_s
    assert rec.load_right_n[i1] >= 40.0  # before the right foot leaves
    right_to = t[int(np.flatnonzero((t > t[i1]) & (rec.load_right_n < 20.0))[0])]  # the right foot swings next
    right_hs = t[int(np.flatnonzero((t > right_to + 0.1) & (rec.load_right_n >= 40.0))[0])]
    named = {}
    det = Detector.from_yaml()
    for i, row in enumerate(_rec_like(rec, load_left_n=left).rows()):
        det.update(*row)
        for f in det.active_faults:
            named.setdefault(f, t[i])
    assert set(named) == {"insole_left_stuck"}, named
    assert named["insole_left_stuck"] <= right_hs + 0.01, (named, right_hs)  # at the right heel strike
    # contact switches: one constant value through every stance; an insole that saturates: its ceiling through
    # mid-stance (helper-21: 894 false reports in 6 subjects before the ceiling check).  Neither is named
    on = lambda x: np.where(x >= 40.0, 500.0, 0.0)  # noqa: E731
    cap = 0.7 * np.percentile(np.concatenate([rec.load_left_n, rec.load_right_n]), 99)
    for ll, lr in ((on(rec.load_left_n), on(rec.load_right_n)),
                   (np.minimum(rec.load_left_n, cap), np.minimum(rec.load_right_n, cap))):
        det = Detector.from_yaml()
        for row in _rec_like(rec, load_left_n=ll, load_right_n=lr).rows():
            det.update(*row)
            assert det.active_faults == (), row


@pytest.mark.parametrize("course, how", [
    ("stand:3,sit:5,stand:2,walk:4,stand:2", "the feet carry the standing load"),
    ("sit:5,stand:2,walk:4,stand:2", "no standing seen yet"),
])
def test_a_stand_up_fires_at_seat_off_before_the_thighs_move(course, how):
    """A sit-to-stand begins with 0.35-0.6 s of trunk flexion, the thighs still on the seat and the feet taking
    the weight (Schenkman et al. 1990).  The thigh's rise (8 deg below the seated angle) came 0.3 s after
    seat-off; the feet carrying the body again is seat-off itself."""
    p = 0.5
    rec = simulate(course, Subject(name="m", rate_hz=200.0, rise_momentum_s=p), seed=3)
    (label,) = [c.t_s for c in rec.changes() if c.source is Mode.SIT]
    det = Detector.from_yaml()
    trs = [tr for tr in replay(rec, det).transitions if tr.name == "sit_to_walk"]
    assert len(trs) == 1 and trs[0].feature == "foot_load"
    assert 0.0 < trs[0].t_s - label <= p  # during the momentum phase: the thighs have not left the seat yet
    i = int(np.searchsorted(rec.t_s, trs[0].t_s))
    seat = rec.thigh_left_deg[int(np.searchsorted(rec.t_s, label - 0.5))]
    assert abs(rec.thigh_left_deg[i] - seat) < 3.0
    det = Detector.from_yaml()
    for row in rec.rows():
        if det.update(*row) is not None and det.mode is Mode.WALK and row[0] > label - 1.0:
            break
    assert det.mode_reason.startswith("seat-off") and how in det.mode_reason


@pytest.mark.parametrize("rate", [200.0, 1000.0])
def test_a_seated_reach_with_a_preloaded_insole_is_no_seat_off(rate):
    """The feet reach the body weight at seat-off; a seated forward reach loads them to 75 % of the standing load
    (helper-32's sit_029).  Seat-off at 0.8 x the standing load would read S->W 40 ms sooner (helper-32's 64
    sit/stand: 0.476 / 0.720 s median / worst after the lean began, against 0.515 / 0.820), but read that reach with
    one insole preloaded by 30 N as a stand-up, then the posture as a sit-down.  Here: a reach to 77 % (540 of
    700 N) with the left insole preloaded by 30 N is none; the stand-up's lean to 88 % is seat-off."""
    from conftest import keyed_rows

    keys = [(0.0, 5.0, 5.0, 350.0, 350.0), (3.0, 5.0, 5.0, 350.0, 350.0),  # quiet standing: 700 N
            (5.5, 75.0, 75.0, 130.0, 100.0), (9.0, 75.0, 75.0, 130.0, 100.0),  # sits; left insole reads 30 N more
            (9.8, 76.0, 76.0, 300.0, 270.0), (10.8, 76.0, 76.0, 300.0, 270.0),  # a reach: 540 N and the 30
            (11.6, 75.0, 75.0, 130.0, 100.0), (14.0, 75.0, 75.0, 130.0, 100.0),
            (14.8, 77.0, 77.0, 338.0, 308.0), (15.3, 77.0, 77.0, 338.0, 308.0),  # the lean: 88 %, thighs on the seat
            (16.5, 5.0, 5.0, 380.0, 350.0), (18.0, 5.0, 5.0, 380.0, 350.0)]  # the rise
    det = Detector.from_yaml()
    got = [(row[0], tr) for row in keyed_rows(0.0, rate, keys) if (tr := det.update(*row)) is not None]
    assert [(tr.source, tr.target) for _, tr in got] == [(Mode.WALK, Mode.SIT), (Mode.SIT, Mode.WALK)], got
    t_up, tr = got[1]
    assert tr.feature == "foot_load" and 14.6 < t_up < 14.85, got  # 595 N at 14.72 s, before the thighs move

def test_a_seated_load_first_learnt_in_a_slow_sit_down_is_learnt_again_once_the_seat_takes_the_weight():
    """A slow sit-down (2-3 s) is still before the seat carries the body: the seated load was first learnt at 600 N
    (92 % of standing), never again (only loads within 25 % of it count), and the seat-off rule, which needs a seat
    that took weight, stayed off: the stand-up came from the thigh's rise, 0.5-0.9 s after seat-off (helper-32's
    sit/stand generator: 47 of 64 stand-ups, median 0.45 s after seat-off).  Seated still with both feet down and the
    load below that band for standing_hold_s, the seat took more of the weight: the load is learnt anew there."""
    from conftest import slow_sit_and_rise

    rows, seat_off = slow_sit_and_rise()
    det, trs = Detector.from_yaml(), []
    for row in rows:
        tr = det.update(*row)
        if tr is not None:
            trs.append(tr)
        if row[0] < seat_off - 1.0 and det.mode is Mode.SIT:
            seated = det._w_seat
    assert [t.name for t in trs] == ["walk_to_sit", "sit_to_walk"], trs
    assert abs(seated - 150.0) < 10.0, seated
    assert trs[1].feature == "foot_load" and seat_off - 0.3 <= trs[1].t_s <= seat_off + 0.05, (trs[1], seat_off)


def test_a_slow_sit_down_led_by_one_thigh_is_read_at_the_leading_thigh_s_onset():
    """helper-32's sit-downs lead with one thigh by 0.1-0.4 s; over 3 s the onset rule waited for the second thigh to
    reach sit_onset_deg as well, and 6 of 64 slow ones came past the 1.5 s window.  With the right thigh 0.25 s behind,
    W->S now comes as the left one passes 15 deg above standing (20 deg), the right on its way (half of it)."""
    from conftest import slow_sit_led_by_left

    rows = slow_sit_led_by_left(0.25)
    t = np.array([r[0] for r in rows])
    det = Detector.from_yaml()
    for row in rows:
        tr = det.update(*row)
        if tr is not None:
            break
    assert tr.name == "walk_to_sit" and tr.leg == "left", tr
    ref_l, ref_r = det.standing_angles()
    assert row[1] - ref_l >= 15.0 and 7.5 <= row[2] - ref_r < 15.0, row  # the left past the onset, the right half-way
    t_left = t[np.flatnonzero((t > 3.0) & (np.array([r[1] for r in rows]) - ref_l >= 15.0))[0]]
    assert tr.t_s - t_left < 0.05, (tr.t_s, t_left)


@pytest.mark.parametrize("seed, lag_s", [(0, 0.3), (0, 0.5), (1, 0.5), (3, 0.7)])
def test_a_seated_thigh_beside_a_dead_insole_is_no_stair_swing(seed, lag_s):
    """A sit-down whose right thigh follows 0.3-0.7 s late, its insole reading zero: the seated left thigh's peak was
    read as a swing's MHF (ICF-1 70 deg and more) and gave W->SA, the sitting then lost to 6 s of stair assistance
    (helper-32's sit_059 and sit_061 did the same).  A stair swing peaks with the other thigh on the step below,
    near vertical (12.8 deg at most at every stair entry of the synthetic and independent stairs); past the sit
    boundary it is seated."""
    from conftest import late_following_sit

    rec, _ = late_following_sit(seed, lag_s)
    bad = faults.zero_insole(rec, "right", 3.0, float(rec.t_s[-1]))
    names = [tr.name for tr in replay(bad, Detector.from_yaml()).transitions]
    assert "walk_to_stair_ascent" not in names and "stair_ascent_to_walk" not in names, names


def test_contact_switches_are_not_named_stuck_after_a_sitting_and_the_flight_after_it_starts_on_time():
    """Contact switches read a constant load from the sit-down to the first step after standing up.  The
    sitting's flexion counted as the swing that must move a live insole, so once the wearer stood still both
    were named stuck, and the next flight's W->SA came 1.2 s late.  A sitting is no swing."""
    from transition_detector.synth import DEMO_COURSE, population

    subj = replace(population(1, 1000)[0], noise_deg=0.0, load_noise_n=0.0, rate_hz=100.0)
    rec = simulate(DEMO_COURSE + ",stairs_up:6,stand:2,walk:3", subj, seed=5)
    switch = {k: np.where(getattr(rec, k) >= 40.0, 500.0, 0.0) for k in ("load_left_n", "load_right_n")}
    sits = [c.t_s for c in rec.changes() if c.target is Mode.SIT]
    ups = [c.t_s for c in rec.changes() if c.target is Mode.STAIR_ASCENT and c.t_s > sits[-1]]
    det = Detector.from_yaml()
    named, found = set(), None
    for row in _rec_like(rec, **switch).rows():
        tr = det.update(*row)
        if sits[-1] <= row[0] <= ups[0]:
            named.update(det.active_faults)
        if tr is not None and tr.name == "walk_to_stair_ascent" and found is None and row[0] > ups[0] - 1.0:
            found = row[0]
    assert not named
    assert found is not None and found - ups[0] < 1.0


@pytest.mark.parametrize("seed", (0, 1, 3))
@pytest.mark.parametrize("kind", ("cross", "lean_back", "asym"))
def test_what_a_seated_wearer_does_is_no_stand_up_and_the_stand_up_comes_at_seat_off(kind, seed):
    """Crossed legs: the crossed thigh's seated angle is not learnt while its foot is off the floor, so
    uncrossing is no rise (it was S->W 5.5-6.3 s before the stand-up), and that foot's insole is not named zero
    (seated, a foot off the floor is no fault and a thigh's rise no swing).  Leaning back 12 deg (a pelvis-frame hip
    encoder): the thighs leave their seated angles with the feet no more loaded than seated, no rise (S->W 12 s
    early).  A hemiparetic wearer with 80 % of the load on one foot: seat-off asks each foot for 1.5 x its own
    seated load, not 0.3 x the standing load (the thigh's rise decided, 0.8-0.9 s after the label)."""
    from conftest import seated_activity

    rec, up = seated_activity(kind, seed)
    det, ups, named = Detector.from_yaml(), [], set()
    for row in rec.rows():
        tr = det.update(*row)
        if tr is not None and tr.name == "sit_to_walk":
            ups.append(tr)
        named |= set(det.active_faults) if row[0] < up else set()
    assert len(ups) == 1 and 0.0 < ups[0].t_s - up <= 0.5 and ups[0].feature == "foot_load", (up, ups)
    assert not named, named


def test_a_posture_held_corrects_a_mode_given_wrong():
    """Sit with both thighs upright for standing_hold_s is walk; walk with both thighs seated and still, the feet
    carrying the seated load, is sit, and the stand-up after it is still seen at seat-off."""
    from conftest import seated_activity

    rec, up = seated_activity("asym", 0)

    def after_given(t_given, mode):  # (name, feature, seconds after t_given) of each transition after it
        at = rec.t_s[np.searchsorted(rec.t_s, t_given)]
        det, got = Detector.from_yaml(), []
        for row in rec.rows():
            if row[0] == at:
                det.set_mode(mode)
            tr = det.update(*row)
            if tr is not None and row[0] > t_given:
                got.append((tr.name, tr.feature, round(tr.t_s - t_given, 2)))
        return got

    got = after_given(up - 6.0, Mode.WALK)  # seated and still by then
    assert got[0][:2] == ("walk_to_sit", "posture") and 0.5 <= got[0][2] <= 0.6, got
    assert got[1][:2] == ("sit_to_walk", "foot_load"), got
    got = after_given(up + 3.0, Mode.SIT)  # walking by then
    assert got[:1] == [("sit_to_walk", "posture", got[0][2])] and 0.5 <= got[0][2] <= 0.6, got


def test_an_insole_that_reads_zero_from_the_start_still_lets_the_first_standing_teach_the_standing_angles():
    """The zero insole is named only at the first steps; standing on the other foot's reading, both thighs still
    and upright, the standing angles are learnt as with both insoles (before: the 5 deg default stayed, and ICF-1
    and the trailing thigh read the wearer's stairs 6-8 deg off)."""
    from transition_detector import faults

    rec = simulate("stand:3,walk:8,stand:2", Subject(name="z", rate_hz=200.0, stand_angle_deg=-2.0), seed=2)
    bad = faults.zero_insole(rec, "right", float(rec.t_s[0]), float(rec.t_s[-1]))
    learnt = []
    for r in (rec, bad):
        det = Detector.from_yaml()
        for row in r.rows():
            if row[0] > 2.9:
                break
            det.update(*row)
        learnt.append(det.standing_angles())
    assert learnt[0] != (5.0, 5.0) and np.allclose(learnt[1], learnt[0], atol=0.3), learnt


def test_one_missing_sample_is_a_dropout():
    """A sample lost doubles the interval: named (at 3 x the usual interval a 5-10 ms gap at 100-200 Hz went
    unnamed), and nothing else changes."""
    rec = simulate("stand:2,walk:4", Subject(name="g", rate_hz=200.0), seed=1)
    rows = list(rec.rows())
    for gap in (1, 2):
        det = Detector.from_yaml()
        for i, row in enumerate(rows):
            if 600 <= i < 600 + gap:
                continue
            det.update(*row)
        assert det.fault_counts["dropout"] == 1, gap
    det = Detector.from_yaml()
    for row in rows:
        det.update(*row)
    assert det.fault_counts["dropout"] == 0


def test_a_wearer_who_starts_seated_is_seen_standing_up_within_0_8_s():
    """With no standing seen, seat-off compares the feet with their seated load.  Feet carrying 28 % of the body
    or more seated cannot reach 3.5 x it; both thighs leaving the seat (2 deg, extending) with the feet at 2.5 x
    is the rise itself (before: the thigh's 8 deg rise decided, up to 0.91 s after the rise began)."""
    delays = []
    for seed in range(10):
        rec = simulate("sit:5,stand:2,walk:4,stand:2", Subject(name="s", rate_hz=200.0, rise_momentum_s=0.45),
                       seed=seed)
        (label,) = [c.t_s for c in rec.changes() if c.source is Mode.SIT]
        ups = [tr for tr in replay(rec, Detector.from_yaml()).transitions if tr.name == "sit_to_walk"]
        assert len(ups) == 1 and ups[0].feature == "foot_load", (seed, ups)
        delays.append(ups[0].t_s - label)
    assert max(delays) <= 0.8 and sorted(delays)[5] <= 0.5, delays


def test_an_insole_stuck_high_under_a_seated_wearer_is_no_stand_up():
    """Seat-off needs each foot to take its share: one insole stuck at the body weight (or 2000 N) while the
    wearer sits made both loads' sum pass the standing load at once, a false S->W 2 s before the stand-up."""
    rec = simulate("stand:3,sit:6,stand:2,walk:4,stand:2", Subject(name="m", rate_hz=200.0, rise_momentum_s=0.5),
                   seed=3)
    (sit,) = [c.t_s for c in rec.changes() if c.target is Mode.SIT]
    (label,) = [c.t_s for c in rec.changes() if c.source is Mode.SIT]
    for value in (Subject().body_weight_n, 2000.0):
        load = np.where(rec.t_s >= sit + 3.0, value, rec.load_right_n)
        trs = [tr for tr in replay(_rec_like(rec, load_right_n=load), Detector.from_yaml()).transitions
               if tr.name == "sit_to_walk"]
        assert len(trs) == 1 and 0.0 < trs[0].t_s - label < 1.5, (value, trs)


def test_feet_that_read_the_same_seated_as_standing_leave_the_stand_up_to_the_thigh():
    """A contact switch (or a kinematic contact) reads a seated foot as loaded as a standing one: the seat took
    no weight that the feet could take back, so the stand-up is the thigh's rise, as before."""
    rec = simulate("stand:3,sit:5,stand:2,walk:4,stand:2", Subject(name="m", rate_hz=200.0, rise_momentum_s=0.5),
                   seed=3)
    switch = {k: np.where(getattr(rec, k) >= 40.0, 350.0, 0.0) for k in ("load_left_n", "load_right_n")}
    (sit,) = [c.t_s for c in rec.changes() if c.target is Mode.SIT]
    (label,) = [c.t_s for c in rec.changes() if c.source is Mode.SIT]
    det = Detector.from_yaml()
    trs, named = [], set()
    for row in _rec_like(rec, **switch).rows():
        tr = det.update(*row)
        if tr is not None and tr.name == "sit_to_walk":
            trs.append(tr)
        if sit - 0.5 <= row[0] <= label + 2.5:  # through the sitting and the standing after it
            named.update(det.active_faults)
    assert len(trs) == 1 and trs[0].feature != "foot_load" and 0.5 < trs[0].t_s - label < 1.5
    assert not named  # a constant load through the sit-down, both thighs flexing together, is not a stuck insole


def test_one_noisy_sample_at_1_khz_is_one_rejected_sample_not_a_chain():
    """The first plateau rule kept rejecting a thigh moving on its course after one sample was rejected (each
    real sample lies within one sample's step of the last rejected one): 50 ms of drops and a restart."""
    det = Detector.from_yaml()
    for k in range(400):
        t = k / 1000.0
        th = 10.0 + 300.0 * t + (1.7 if k == 200 else 0.0)  # 300 deg/s, one sample 1.7 deg high
        det.update(t, 10.0, th, 350.0 + k % 2, 350.0)
    assert det.rejected["spike"] <= 1 and det.gaps == 0 and not det.stale


def test_feet_placed_after_resting_lightly_are_no_stand_up_and_an_early_step_leaves_the_posture_to_decide():
    """Before any standing, seat-off is 3.5 x the seated load: feet resting at 8 N each, then placed at 45 N,
    fired it.  It also needs 5 x contact_on_n.  And an encoder step inside the first resync window kept the
    default mode (walk) under a seated wearer: the posture decides at start-up."""
    det = Detector.from_yaml()
    for k in range(600):
        t = k / 100.0
        w = 8.0 if t < 3.0 else 45.0
        assert det.update(t, 85.0 + 0.1 * (k % 2), 84.0, w, w) is None
    assert det.mode is Mode.SIT
    det = Detector.from_yaml()
    for k in range(300):
        t = k / 100.0
        det.update(t, 85.0 + (30.0 if t >= 0.1 else 0.0) + 0.1 * (k % 2), 84.0, 60.0 + k % 3, 60.0)
    assert det.mode is Mode.SIT and det.gaps == 1


def test_a_zero_filled_reading_while_seated_is_a_dropout_not_a_stand_up():
    """A bridge that fills lost readings with zeros: 0.5 s of all-zero samples under a seated wearer.  The
    jump to 0 deg persisted past the spike window, so it was taken for an angle step, and the posture after it
    (thighs at 0: upright) gave S->W, then W->S when the readings came back."""
    rec = simulate("stand:2,sit:6,stand:1,walk:3,stand:1", Subject(name="z", rate_hz=100.0), seed=4)
    base = [t.name for t in replay(rec, Detector.from_yaml()).transitions]
    (sit,) = [c.t_s for c in rec.changes() if c.target is Mode.SIT]
    t = rec.t_s
    zero = (t >= sit + 3.0) & (t < sit + 3.5)
    cols = {k: np.where(zero, 0.0, getattr(rec, k))
            for k in ("thigh_left_deg", "thigh_right_deg", "load_left_n", "load_right_n")}
    det = Detector.from_yaml()
    out = [tr.name for row in _rec_like(rec, **cols).rows() if (tr := det.update(*row))]
    assert out == base
    assert det.rejected["zero_filled"] == int(zero.sum()) and det.fault_counts["dropout"] >= 1


def test_with_both_insoles_dead_a_sit_down_is_still_a_sit_down():
    """Refusing the sit crossing when both insoles are dead read the sit-down's flexion as a swing's peak:
    W->SA at ICF-1 70 deg while the wearer sat.  The thighs alone (together, the same way, slowly) decide."""
    rec = simulate("stand:2,walk:8,stand:1,sit:5,stand:1,walk:3,stand:1", Subject(name="b", rate_hz=200.0), seed=5)
    t = rec.t_s
    dead = t >= 4.0
    cols = {k: np.where(dead, 0.0, getattr(rec, k)) for k in ("load_left_n", "load_right_n")}
    det = Detector.from_yaml()
    out = [tr.name for row in _rec_like(rec, **cols).rows() if (tr := det.update(*row))]
    assert {"insole_left_zero", "insole_right_zero"} <= set(det.active_faults)
    assert out == ["walk_to_sit", "sit_to_walk"]


@pytest.mark.parametrize("kind", ["stuck", "zero"])
def test_a_dead_insole_is_named_within_2_s_and_adds_no_transition(kind):
    rec = simulate("stand:2,walk:12,stairs_up:6,walk:6,stand:2", Subject(name="d", rate_hz=200.0), seed=6)
    base = replay(rec, Detector.from_yaml()).transitions
    t0 = 4.0
    load = rec.load_right_n.copy()
    i0 = int(np.searchsorted(rec.t_s, t0))
    load[i0:] = 0.0 if kind == "zero" else load[i0]
    det = Detector.from_yaml()
    first = None
    out = []
    for row in _rec_like(rec, load_right_n=load).rows():
        tr = det.update(*row)
        if tr:
            out.append(tr)
        if first is None and f"insole_right_{kind if kind == 'zero' or load[i0] >= 20 else 'zero'}" in det.active_faults:
            first = row[0]
    assert first is not None and first - t0 <= 2.0
    assert len(out) <= len(base) and all(any(b.name == t.name for b in base) for t in out)


def test_an_insole_stuck_loaded_is_named_within_the_swing_it_should_have_lifted_from():
    """A loaded foot cannot swing: a load frozen mid-stance is named while that leg's next swing is under way
    (a zero reading needs fault_window_s, longer than a swing, which reads a constant 0 on a live insole); and
    that swing, already flexing when it is named, still gives its MHF from the thigh (it waited for the extension
    after the peak, and the swing was lost)."""
    rec = simulate("stand:2,walk:12,stand:2", Subject(name="d", rate_hz=200.0), seed=6)
    t, load = rec.t_s, rec.load_right_n.copy()
    i0 = int(np.flatnonzero((t > 5.0) & (load > 300.0))[0]) + 20  # 0.1 s into a right stance
    i_to = i0 + int(np.flatnonzero(load[i0:] < 20.0)[0])
    i_hs = i_to + int(np.flatnonzero(load[i_to:] >= 40.0)[0])
    load[i0:] = load[i0]
    det = Detector.from_yaml()
    mhf = []
    det.set_event_sink(lambda ts, lg, k, x, ft: mhf.append(ts) if lg == "right" and int(k) == 1 else 0)
    named = None
    for i, row in enumerate(_rec_like(rec, load_right_n=load).rows()):
        det.update(*row)
        if i < i0:
            assert not det.active_faults
        elif named is None and "insole_right_stuck" in det.active_faults:
            named = i
    assert named is not None and i_to < named <= i_hs, (t[i0], t[i_to], t[i_hs], named and t[named])
    assert [ts for ts in mhf if t[named] <= ts <= t[i_hs]], (t[named], t[i_hs], mhf)


def test_the_first_quiet_standing_sets_the_standing_angles_and_a_stair_pause_does_not():
    """The default standing angle (5 deg) is nobody's: a wearer standing at -4/-2 deg had ICF-1 and contra_hs
    read 2-9 deg off until the tau=2 s learning caught up (low stairs then missed W->SA).  The first quiet
    standing sets the angles; a pause on a stair (thighs 30 deg apart) is not standing and only learns."""
    rate = 200.0
    t = np.arange(0.0, 1.5, 1.0 / rate)
    det = Detector.from_yaml()
    sway = 350.0 + np.arange(len(t)) % 2  # a standing wearer's loads move by a newton or so
    for ts, w in zip(t, sway):
        det.update(ts, -4.0, -2.0, w, 350.0)
    assert det.standing_angles() == pytest.approx((-4.0, -2.0), abs=0.05)
    det = Detector.from_yaml()
    for ts, w in zip(t, sway):
        det.update(ts, 28.0, -2.0, w, 350.0)
    left, right = det.standing_angles()
    assert 5.0 < left < 20.0 and 0.0 < right < 5.0  # moved towards the posture by learning, not set to it
    det = Detector.from_yaml()
    det.load_wearer({"standing_deg": [1.0, 2.0], "adaptation_scale": 1.0})
    for ts, w in zip(t, sway):
        det.update(ts, -4.0, -2.0, w, 350.0)
    left, right = det.standing_angles()
    assert -4.0 < left < 1.0 and -2.0 < right < 2.0 and left > -3.5  # a known wearer keeps learning from theirs


def test_one_future_stamp_is_rejected_and_a_real_clock_jump_recovers(demo_recording):
    rec = demo_recording
    base = [t.name for t in replay(rec, Detector.from_yaml()).transitions]
    rows = list(rec.rows())
    det = Detector.from_yaml()
    out = []
    for i, row in enumerate(rows):
        if i == 1000:
            det.update(1e9, *row[1:])  # one corrupt stamp
        tr = det.update(*row)
        if tr:
            out.append(tr.name)
    assert out == base and det.rejected["time_jump"] == 1 and "clock_jump" in det.fault_counts
    # the clock really steps forward by 1e6 s at sample 1000: detection resumes after resync
    det = Detector.from_yaml()
    out = []
    for i, row in enumerate(rows):
        t = row[0] + (1e6 if i >= 1000 else 0.0)
        tr = det.update(t, *row[1:])
        if tr:
            out.append(tr.name)
    assert det.fault_counts["clock_jump"] >= 1 and det.gaps == 0
    assert out[-4:] == base[-4:]


def test_subnormal_dt_is_rejected_and_velocity_stays_finite():
    det = Detector.from_yaml()
    det.update(0.0, 5.0, 5.0, 350.0, 350.0)
    det.update(5e-324, 6.0, 5.0, 350.0, 350.0)
    assert det.rejected["time_not_increasing"] == 1
    for i in range(1, 100):
        det.update(0.005 * i, 5.0, 5.0, 350.0, 350.0)
    assert all(math.isfinite(v) for v in (det._left.v, det._right.v))


def test_adaptation_recovers_misaligned_wearers_and_reset_forgets(tmp_path):
    course = "stand:2,walk:30,stairs_up:8,walk:6,stairs_down:8,walk:6,stand:2"
    rec = simulate(course, Subject(name="m", rom_scale=0.55, rate_hz=200.0), seed=5)
    off = replay(rec, Detector.from_yaml(adapt_min_strides=0.0))
    det = Detector.from_yaml()
    on = replay(rec, det)
    s_off = score(rec, off.transitions, off.mode)
    s_on = score(rec, on.transitions, on.mode)
    assert sum(s.detected for s in s_on.per.values()) == 4 and s_on.total_false == 0
    assert sum(s.detected for s in s_off.per.values()) < 4
    assert 0.5 <= det.adaptation_scale < 0.7 and det.icf_scale == det.adaptation_scale
    saved = det.wearer()
    det.reset()
    assert det.adaptation_scale == 1.0 and det.icf_scale == 1.0
    det2 = Detector.from_yaml()
    replay(rec, det2)
    det2.save_wearer(tmp_path / "wearer.yaml")
    fresh = Detector.from_yaml()
    fresh.load_wearer_yaml(tmp_path / "wearer.yaml")
    assert fresh.adaptation_scale == pytest.approx(saved["adaptation_scale"]) == fresh.icf_scale
    assert fresh.standing_angles() == pytest.approx(tuple(saved["standing_deg"]))
    with pytest.raises(ConfigError):
        fresh.load_wearer({"standing_deg": [1, 2], "adaptation_scale": 3.0})


def test_seeded_fuzz_of_update_never_raises_and_counts_every_sample():
    import random

    det = Detector.from_yaml()
    rng = random.Random(7)
    special = [math.nan, math.inf, -math.inf, None, "5", 1e308, -1e308, 5e-324, -0.0, 1e9, -200.0, 200.0,
               np.float32(3.0), np.int64(2)]
    t = 0.0
    n = 30000
    for _ in range(n):
        t += rng.choice([0.005, 0.005, 0.005, 0.0, -0.01, 1e-9, 0.2, 1e6, 5e-324])
        vals = [rng.uniform(-30, 70), rng.uniform(-30, 70), rng.uniform(-10, 900), rng.uniform(-10, 900)]
        if rng.random() < 0.05:
            vals[rng.randrange(4)] = rng.choice(special)
        tt = rng.choice(special) if rng.random() < 0.01 else t
        det.update(tt, *vals)
    assert det.samples + sum(det.rejected.values()) == n
    assert all(math.isfinite(x) for x in (det._left.v, det._right.v, det._left.tf, det._right.tf))


def test_an_insole_that_reads_again_mid_stance_gives_no_heel_strike():
    """A zero-insole fault that ends while that foot stands: the load's jump is not a heel strike
    (its ICF-2 would be the last swing's peak minus a mid-stance angle, ~40 deg: a false W->SD)."""
    from transition_detector import faults
    from transition_detector.modes import EventKind

    rec = simulate("stand:2,walk:40,stand:1", Subject(name="z", rate_hz=200.0), seed=6)
    load = rec.load_left_n
    t = rec.t_s
    # end the fault in the middle of a left stance, 20 s in
    stance = np.flatnonzero((t > 22.0) & (load > 300.0))
    mid = stance[len(stance[:40]) // 2] if len(stance) else None
    assert mid is not None
    end = float(t[mid])
    bad = faults.zero_insole(rec, "left", 8.0, end)
    det = Detector.from_yaml()
    hs = []
    det.set_event_sink(lambda ts, leg, kind, x, f: hs.append((ts, leg, x)) if kind == EventKind.HS else None)
    named = []

    def watch(*row):
        tr = update(*row)
        named.extend(det.active_faults)
        return tr

    update, det.update = det.update, watch
    rep = replay(bad, det)
    assert "insole_left_zero" in named
    assert rep.transitions == [], rep.transitions
    left = [(ts, x) for ts, leg, x in hs if leg == "left" and ts >= end - 1e-9]
    assert left and left[0][0] > end + 0.1, f"a heel strike at the revival sample: {left[:2]}"
    assert max(x for _, x in left) < 15.0


#: The demo wearer's transitions, at the exact sample that decides each (index into the recording), with the
#: leg and feature that decided it.  A change in any filter, event or rule moves one of them: update this
#: only with a reason (docs/RESULTS.md), as the golden bag (make bags).
DEMO_TRANSITIONS = [
    (501, "walk_to_sit", "left", "icf3"), (1580, "sit_to_walk", "left", "icf3"),
    (2555, "walk_to_stair_ascent", "left", "icf1"), (3479, "stair_ascent_to_walk", "right", "contra_hs"),
    (6116, "walk_to_stair_descent", "left", "icf2"), (6894, "stair_descent_to_walk", "right", "contra_hs"),
    (8380, "walk_to_sit", "left", "icf3"), (9290, "sit_to_walk", "left", "icf3"),
]


def test_demo_transitions_at_their_exact_samples(demo_recording):
    det = Detector.from_yaml()
    got = []
    for i, row in enumerate(demo_recording.rows()):
        tr = det.update(*row)
        if tr is not None:
            got.append((i, tr.name, tr.leg, tr.feature))
    assert got == DEMO_TRANSITIONS


def test_a_heel_strike_whose_other_foot_read_airborne_all_its_swing_names_that_insole_at_once():
    """Walking has no flight phase: a zero insole is named at the first heel strike of the other foot whose
    swing began after the fault, i.e. within one stride, before the 1.2 s liveness window could."""
    from transition_detector import faults
    from transition_detector.modes import EventKind

    rec = simulate("stand:2,walk:12", Subject(name="f", rate_hz=200.0), seed=6)
    t0 = 5.0
    bad = faults.zero_insole(rec, "right", t0, float(rec.t_s[-1]))
    det = Detector.from_yaml()
    hs = []
    det.set_event_sink(lambda ts, leg, kind, x, f: hs.append((ts, leg)) if kind == EventKind.HS else None)
    named = None
    for row in bad.rows():
        det.update(*row)
        if named is None and "insole_right_zero" in det.active_faults:
            named = row[0]
    left_hs = [ts for ts, leg in hs if leg == "left" and ts > t0]
    assert named is not None and named in left_hs[:2], (named, left_hs[:3])
    assert named - t0 <= 1.2, named - t0


@pytest.mark.parametrize("seed", range(3))
def test_an_insole_stuck_loaded_just_before_the_other_foot_lands_is_named_at_that_foot_s_toe_off(seed):
    """The other foot lands, takes the weight and gives it back; a live insole under the stance foot moves by far
    more than fault_load_tol_n meanwhile.  One that read one value from just before that landing to its toe-off is
    stuck: named at that toe-off, half a stride before the other foot's next heel strike could.  The liveness
    check (the stuck foot's own thigh swinging fault_thigh_range_deg) is put out of reach here, as a short
    stopping swing at the bottom of a flight is (S5000-26: 18 deg), so only the toe-off can name it."""
    from transition_detector import faults

    rec = simulate("stand:2,walk:12", Subject(name="t", rate_hz=200.0), seed=seed)
    t, ll = rec.t_s, rec.load_left_n
    on = np.flatnonzero((ll[1:] >= 40.0) & (ll[:-1] < 40.0)) + 1
    k = on[np.searchsorted(t[on], 6.0)]  # a left heel strike in steady walking
    off = k + np.flatnonzero(ll[k:] < 20.0)[0]  # its toe-off
    assert rec.load_right_n[k - 6] > 100.0  # the right foot stands when its insole sticks
    bad = faults.stuck_insole(rec, "right", float(t[k - 6]), float(t[-1]))
    det = Detector.from_yaml(fault_thigh_range_deg=90.0)
    named = None
    for row in bad.rows():
        det.update(*row)
        if named is None and "insole_right_stuck" in det.active_faults:
            named = row[0]
    assert named is not None and abs(named - t[off]) <= 0.011, (named, t[off])
    assert det.transitions == 0


def test_an_insole_stuck_in_the_last_stair_stance_lets_the_descent_end_at_the_other_foot_s_toe_off():
    """S5000-26: the left insole sticks loaded 30 ms before the right foot lands on the floor, and the left's
    stopping swing (18 deg) is too short for the liveness check.  Named at the right toe-off, that toe-off, its
    thigh 14 deg behind standing, ends the descent (34.5 s; clean: 34.43 s at the left heel strike the fault
    hides) instead of the stop at 35.27 s, 1.8 s after the label."""
    import itertools

    from transition_detector import faults
    from transition_detector.sources import synthetic_population

    rec = next(itertools.islice(synthetic_population(40, seed=5000), 26, None))
    bad = faults.stuck_insole(rec, "left", 33.84, 78.96)
    ends = [tr for tr in replay(bad, Detector.from_yaml()).transitions
            if tr.name == "stair_descent_to_walk" and 33.0 < tr.t_s < 36.0]
    assert len(ends) == 1 and ends[0].feature == "to_angle" and 34.4 < ends[0].t_s < 34.6, ends


def test_an_insole_dying_just_after_the_other_toe_off_is_named_as_that_foot_lands_and_the_descent_found():
    """S5000-05, its left insole reading zero from 34.8705 s, 5 ms after the right toe-off that starts the first
    descent step (label 34.83 s): both feet read airborne together, which the hop's exception lets pass at the right
    heel strike (35.25 s).  The left foot still reads airborne 0.1 s after that landing: no hop, that insole is dead.
    Before, it was named a stride later and W->SD came 1.66 s after the label (outside the scoring window: one false
    transition); now at the right toe-off (35.885 s) from the dead thigh's drop below its swing peak."""
    import itertools

    from transition_detector import faults
    from transition_detector.sources import synthetic_population

    rec = next(itertools.islice(synthetic_population(40, seed=5000), 5, None))
    bad = faults.zero_insole(rec, "left", 34.8705, float(rec.t_s[-1]))
    det = Detector.from_yaml()
    named = []
    for row in bad.rows():
        tr = det.update(*row)
        if row[0] < 37.0 and not named and det.active_faults:
            named.append((row[0], sorted(det.active_faults)))
        if tr is not None and tr.name == "walk_to_stair_descent" and 34.0 < tr.t_s < 38.0:
            break
    assert named and 35.3 < named[0][0] < 35.4 and named[0][1] == ["insole_left_zero"], named
    assert tr.leg == "left" and tr.feature == "icf2" and 35.8 < tr.t_s < 36.0, tr
    out = replay(bad, Detector.from_yaml())
    assert score(bad, out.transitions, out.mode).total_false == 0


def test_a_stand_up_beside_an_insole_reading_zero_is_read_at_seat_off_on_the_other_foot():
    """S1000-00, its left insole zero from 2 s into the sitting to 3 s after the stand-up label (42.94 s): the feet's
    seat-off cannot fire with one insole reading nothing, and the thigh's rise came 1.05 s after the label.  Half the
    standing load on the live foot alone, its load moving, is seat-off: S->W 0.57 s after the label; and walk is not
    taken back to sit by the posture while that foot carries it (the zero insole reads "little weight")."""
    from transition_detector import faults
    from transition_detector.sources import synthetic_population

    rec = list(synthetic_population(1, seed=1000))[0]
    lab = 42.94
    start = float(rec.t_s[np.flatnonzero(rec.mode == int(Mode.SIT))[0]]) + 2.0
    assert start < lab - 5.0
    bad = faults.zero_insole(rec, "left", start, lab + 3.0)
    trs = [tr for tr in replay(bad, Detector.from_yaml()).transitions if lab - 2.0 < tr.t_s < lab + 3.0]
    assert [(tr.name, tr.feature, tr.leg) for tr in trs] == [("sit_to_walk", "foot_load", "right")], trs
    assert lab + 0.4 < trs[0].t_s < lab + 0.7 and trs[0].value >= 0.5, trs
    # ... and a seated foot that slides off the floor beside an insole stuck at a loaded value is no seat-off
    stuck = rec.load_right_n.copy()
    seated = (rec.t_s > start) & (rec.t_s < lab - 1.0)
    stuck[seated] = 0.55 * float(np.median(rec.load_left_n[:200] + rec.load_right_n[:200]))
    left = rec.load_left_n.copy()
    left[seated & (rec.t_s > lab - 3.0)] = 0.0
    slid = replace(rec, load_left_n=left, load_right_n=stuck)
    early = [tr for tr in replay(slid, Detector.from_yaml()).transitions if start < tr.t_s < lab - 1.0]
    assert early == [], early
    # ... an insole named dead while walking (10 s before the sitting): the feet's seated load is not learnt beside
    # it, so the right foot's own seated load stands in (was the thigh's rise, 1.04 s after the label)
    det = Detector.from_yaml()
    trs = [tr for tr in replay(faults.zero_insole(rec, "left", start - 12.0, lab + 3.0), det).transitions
           if lab - 2.0 < tr.t_s < lab + 3.0]
    assert [(tr.name, tr.feature, tr.leg) for tr in trs] == [("sit_to_walk", "foot_load", "right")], trs
    assert lab + 0.4 < trs[0].t_s < lab + 0.7, trs
    # ... an insole stuck at its seated reading (its load unmoved for 1 s) reads nothing either
    bad = faults.stuck_insole(rec, "right", start, lab + 3.0)
    trs = [tr for tr in replay(bad, Detector.from_yaml()).transitions if lab - 2.0 < tr.t_s < lab + 3.0]
    assert [(tr.name, tr.feature, tr.leg) for tr in trs] == [("sit_to_walk", "foot_load", "left")], trs
    assert lab + 0.4 < trs[0].t_s < lab + 0.7, trs


def test_a_seat_off_on_one_foot_is_not_taken_back_by_the_seated_posture():
    """Seated (200 N a foot), the right insole zero; a lean loads the left foot to 380 N, over half the 700 N
    standing load (seat-off on one foot), and the thighs stay on the seat 0.9 s before they rise.  The feet then read
    380 N, under 60 % of the standing load, which the posture rule took for sitting: W->S, then S->W again."""
    from conftest import seat_off_on_one_foot_then_thighs_on_the_seat

    det = Detector.from_yaml()
    got = [(round(row[0], 2), tr.name, tr.feature) for row in seat_off_on_one_foot_then_thighs_on_the_seat()
           if (tr := det.update(*row)) is not None]
    assert [g[1:] for g in got] == [("walk_to_sit", "icf3"), ("sit_to_walk", "foot_load")], got
    assert 10.3 < got[1][0] < 10.5, got


def test_with_an_insole_dead_the_descent_ends_at_a_level_icf2_inside_the_hysteresis_band():
    """S1000-03, its right insole dead since 37.1 s: the first level heel strike after the descent (44.57 s, the
    label at 44.06) has ICF-2 8.2 deg, under the SD->W cut (10.8) but inside the band below the W->SD cut that
    the exit needs while both insoles live (7.6).  With one dead, the W->SD it would undo needed the other
    thigh's rise, so the exit takes the plain cut: walk there, not 1.4 s later at the stop."""
    from transition_detector import faults
    from transition_detector.sources import synthetic_population

    rec = list(synthetic_population(4, seed=1000))[3]
    bad = faults.zero_insole(rec, "right", 37.093, 86.549)
    ends = [tr for tr in replay(bad, Detector.from_yaml()).transitions
            if tr.name == "stair_descent_to_walk" and 40.0 < tr.t_s < 48.0]
    assert [(round(tr.t_s, 3), tr.feature) for tr in ends] == [(44.574, "icf2")], ends


@pytest.mark.parametrize("seed", range(4))
def test_a_descent_ends_at_the_floor_with_either_insole_dead(seed):
    """The leading foot's heel strike onto the floor reads the trailing thigh still flexed on the last stair;
    with the other insole dead, the level step is the live foot leaving the floor with its thigh behind
    (to_angle), not the paper's ICF-2 exit a step later."""
    from transition_detector import faults

    rec = simulate("stand:2,walk:6,stairs_down:8,walk:6,stand:2", Subject(name="d", rate_hz=200.0), seed=seed)
    t_walk = rec.t_s[np.flatnonzero(rec.mode == int(Mode.STAIR_DESCENT))[-1] + 1]
    features = set()
    for leg in ("left", "right"):
        bad = faults.zero_insole(rec, leg, t_walk - 4.0, float(rec.t_s[-1]))
        exits = [tr for tr in replay(bad, Detector.from_yaml()).transitions if tr.name == "stair_descent_to_walk"]
        assert len(exits) == 1 and -0.2 <= exits[0].t_s - t_walk <= 0.1, (leg, exits)
        features.add(exits[0].feature)
    assert "to_angle" in features, features


def test_an_insole_that_dies_during_a_stand_up_gives_no_stair_ascent():
    """A foot that reads airborne while the thigh still extends from the seat: the swing's MHF is the peak of
    the flexion that follows, not the seated angle the thigh started from (ICF-1 ~ 54 deg: a false W->SA)."""
    from transition_detector import faults

    rec = simulate("stand:2,sit:4,walk:8,stand:2", Subject(name="s", rate_hz=200.0), seed=11)
    t_up = rec.t_s[np.flatnonzero(rec.mode == int(Mode.SIT))[-1]]
    for leg in ("left", "right"):
        bad = faults.zero_insole(rec, leg, t_up + 0.3, float(rec.t_s[-1]))
        assert [tr.name for tr in replay(bad, Detector.from_yaml()).transitions] == ["walk_to_sit", "sit_to_walk"]


def test_in_a_descent_a_foot_leaves_a_stair_with_its_thigh_flexed_and_the_floor_with_it_behind():
    """The premise of the toe-off exit, measured on held-out synthetic subjects: every toe-off inside a
    descent flight (more than 1 s from a mode change) has its thigh well above level_contra_deg, and level
    walking's toe-offs sit below it."""
    from transition_detector.sources import synthetic_population

    cut = load_config(None).events.level_contra_deg
    inside, level = [], []
    for rec in synthetic_population(6, seed=1000):
        det = Detector.from_yaml()
        legs = (det._left, det._right)
        was = [False, False]
        k = int(round(1.0 * rec.rate_hz))
        for i, row in enumerate(rec.rows()):
            det.update(*row)
            for j, leg in enumerate(legs):
                if was[j] and not leg.contact and not leg.dead:
                    m = rec.mode[i]
                    if rec.mode[max(0, i - k)] == m == rec.mode[min(len(rec) - 1, i + k)]:
                        (inside if m == Mode.STAIR_DESCENT else level if m == Mode.WALK else []).append(
                            leg.theta_to - leg.ref)
                was[j] = leg.contact
    assert len(inside) > 50 and len(level) > 300
    assert min(inside) > cut + 10.0, min(inside)
    assert np.median(level) < cut - 5.0, np.median(level)


@pytest.mark.parametrize("back_s", [0.15, 0.2])
def test_a_clock_stepped_back_past_clock_back_s_is_a_clock_jump_whatever_max_gap_s(back_s):
    """A stamp 0.15-0.2 s before the previous one is a clock step (max_gap_s, now 0.25 s, is for gaps forward):
    a few samples held back and a clock_jump named, not 0.2 s of data dropped as late samples."""
    rec = simulate("stand:2,walk:8", Subject(name="c", rate_hz=200.0), seed=2)
    det = Detector.from_yaml()
    k = int(np.searchsorted(rec.t_s, 6.0))
    for i, row in enumerate(rec.rows()):
        det.update(row[0] - (back_s if i >= k else 0.0), *row[1:])
    assert det.fault_counts["clock_jump"] >= 1
    assert det.rejected["time_not_increasing"] <= 2, det.rejected
    assert det.fault_counts["encoder_left_spike"] == det.fault_counts["encoder_right_spike"] == 0


def test_a_seated_wearer_resting_one_foot_off_the_floor_names_no_insole():
    """The no-flight rule is for gait: seated, one foot up on a rung while the other is lifted and put back
    (a heel strike after a short 'swing') is no insole fault."""
    rec = simulate("stand:2,sit:16,stand:2", Subject(name="s", rate_hz=200.0), seed=4)
    t = rec.t_s
    lr, ll = rec.load_right_n.copy(), rec.load_left_n.copy()
    thl = rec.thigh_left_deg.copy()
    lr[(t >= 6.0) & (t < 14.0)] = 0.0
    ll[(t >= 9.0) & (t < 9.5)] = 0.0
    thl += 5.0 * np.sin(np.pi * np.clip((t - 9.0) / 0.5, 0.0, 1.0))
    det = Detector.from_yaml()
    named = set()
    for row in _rec_like(rec, load_left_n=ll, load_right_n=lr, thigh_left_deg=thl).rows():
        det.update(*row)
        named |= set(det.active_faults)
    assert det.mode is Mode.WALK and not named, named


def test_with_both_insoles_live_a_descent_is_not_ended_at_a_toe_off():
    """At a real trailing toe-off the thigh can come near vertical or just behind it (the pelvis is already
    over the lower step): with both insoles read, only the other foot's heel strike (contra_hs) ends a
    descent.  Each toe-off inside the flight here reads its thigh 35 deg further back (10-20 deg behind standing)."""
    rec = simulate("stand:2,walk:6,stairs_down:16,walk:6,stand:2", Subject(name="d", rate_hz=200.0), seed=5)
    t = rec.t_s
    sd = np.flatnonzero(rec.mode == int(Mode.STAIR_DESCENT))
    t0, t1 = t[sd[0]] + 1.5, t[sd[-1]] - 1.5
    th = {"left": rec.thigh_left_deg.copy(), "right": rec.thigh_right_deg.copy()}
    bumps = 0
    for leg, load in (("left", rec.load_left_n), ("right", rec.load_right_n)):
        off = np.flatnonzero((load[:-1] >= 20.0) & (load[1:] < 20.0)) + 1
        for i in off[(t[off] > t0) & (t[off] < t1)]:
            w = np.clip(1.0 - np.abs(t - t[i]) / 0.12, 0.0, 1.0)
            th[leg] -= 35.0 * w
            bumps += 1
    bent = _rec_like(rec, thigh_left_deg=th["left"], thigh_right_deg=th["right"])
    trs = replay(bent, Detector.from_yaml()).transitions
    assert bumps >= 6
    assert [tr.name for tr in trs if "descent" in tr.name] == ["walk_to_stair_descent", "stair_descent_to_walk"], trs
    assert all(tr.feature != "to_angle" for tr in trs)


def test_two_footed_hops_name_no_insole_and_keep_both_heel_strikes():
    """Hops and swing-through crutch steps do have a flight phase: both feet leave within a few ms, so the
    no-flight rule must not read the later landing foot as a dead insole (it would lose that heel strike)."""
    from transition_detector.modes import EventKind

    rate = 200.0
    t = np.arange(0.0, 8.0, 1.0 / rate)
    ll = np.full_like(t, 350.0)
    lr = np.full_like(t, 350.0)
    th = np.full_like(t, 5.0)
    for a in (3.0, 5.0):
        ll[(t >= a) & (t < a + 0.30)] = 0.0
        lr[(t >= a - 0.01) & (t < a + 0.32)] = 0.0
        th = th + 25.0 * np.sin(np.pi * np.clip((t - a + 0.05) / 0.45, 0.0, 1.0)) ** 2
    det = Detector.from_yaml()
    hs = []
    det.set_event_sink(lambda ts, leg, kind, x, f: hs.append(leg) if kind == EventKind.HS else None)
    named = set()
    for row in zip(t, th, th + 0.5, ll, lr):
        det.update(*row)
        named |= set(det.active_faults)
    assert not named, named
    assert hs.count("left") == hs.count("right") == 2, hs


def _subject(name: str):
    """One subject of a held-out synthetic population, by name (``S<seed>-<index>``), as the population was when
    these cases were found: without the stand-up's flexion-momentum phase, which moves every later event (the
    same course and draws as :func:`~transition_detector.sources.synthetic_population`)."""
    from transition_detector.synth import population, random_course

    seed, index = (int(x) for x in name[1:].split("-"))
    subj = population(index + 1, seed)[index]
    rng = np.random.default_rng([seed, index, 1])
    course = random_course(rng, repeats=2)
    return simulate(course, replace(subj, rise_momentum_s=0.0), seed=int(rng.integers(0, 2**31)), name=name)


def _descents(rec, **overrides):
    det = Detector.from_yaml(**overrides)
    return [tr for tr in replay(rec, det).transitions if tr.target is Mode.STAIR_DESCENT]


def test_a_stopping_step_inside_the_descent_box_gives_no_descent():
    """S2027-01 stops at 83.8 s: the closing swing retracts 15 deg before it lands beside the other foot,
    which stands with its thigh a little flexed (+7.6 deg), so ICF-2 and contra_hs are in the W->SD box.
    Both feet then stay down; a descent would have the trailing foot leave the upper step."""
    rec = _subject("S2027-01")
    at_hs = [tr for tr in _descents(rec, descent_confirm_s=0.0) if 83.0 < tr.t_s < 84.5]
    assert len(at_hs) == 1 and at_hs[0].feature == "icf2"  # the paper's rule fires on the stop
    assert not [tr for tr in _descents(rec) if 83.0 < tr.t_s < 85.0]
    labelled = [c.t_s for c in rec.changes() if c.target is Mode.STAIR_DESCENT]
    found = _descents(rec)
    assert len(found) == len(labelled) and all(0.0 < f.t_s - c < 1.0 for f, c in zip(found, labelled))


def test_a_descent_fires_at_the_trailing_toe_off_within_the_confirmation_window(demo_recording):
    rec = demo_recording
    cfg = load_config(None).events
    (early,) = _descents(rec, descent_confirm_s=0.0)
    (late,) = _descents(rec)
    assert early.leg == late.leg and early.value == late.value
    assert 0.0 < late.t_s - early.t_s <= cfg.descent_confirm_s
    other = rec.load_right_n if late.leg == "left" else rec.load_left_n
    i = int(np.searchsorted(rec.t_s, late.t_s))
    assert other[i - 1] >= cfg.contact_off_n > other[i]  # the trailing foot's load leaves on this sample
    det = Detector.from_yaml()
    for row in rec.rows():
        if det.update(*row) is not None and det.mode is Mode.STAIR_DESCENT:
            break
    assert det.mode_reason == f"icf2 at {late.leg} HS, confirmed at {'right' if late.leg == 'left' else 'left'} toe-off"


@pytest.mark.parametrize("seed", (3, 6))
def test_a_first_descent_step_whose_trailing_knee_bends_little_fires_at_the_trailing_toe_off(seed):
    """The trailing thigh only 2 deg in front of standing at the first descent heel strike (under the contra_hs gate,
    which the synthetic population's 7 deg and more taught) waits for the trailing toe-off: the foot leaves the upper
    step with its thigh flexed over it, and W->SD fires there, a step sooner.  The same heel strike followed by a
    toe-off at 6 deg (a foot leaving the floor) fires nothing: the descent is found a step later, as before."""
    from conftest import shallow_trailing_knee_descent

    rec, t_hs, t_to = shallow_trailing_knee_descent(seed)
    first = _descents(rec)[0]
    assert first.feature == "icf2" and abs(first.t_s - t_to) < 0.011
    det = Detector.from_yaml()
    for row in rec.rows():
        if det.update(*row) is not None and det.mode is Mode.STAIR_DESCENT:
            break
    trail = "right" if first.leg == "left" else "left"
    assert det.mode_reason.startswith(f"icf2 at {first.leg} HS, confirmed at {trail} toe-off (its thigh ")
    assert det.mode_reason.endswith("deg flexed: leaving a step)")
    rec, t_hs, t_to = shallow_trailing_knee_descent(seed, toe_off_deg=6.0)
    found = _descents(rec)
    assert len(found) == 1 and found[0].t_s > t_to + 0.3


@pytest.mark.parametrize("seed", (4, 10))
def test_a_first_descent_step_whose_trailing_knee_bends_little_beside_a_dead_insole_fires_as_that_thigh_rises(seed):
    """The trailing thigh 2 deg in front of standing at the first descent heel strike (under the contra_hs gate) with
    its insole reading zero: no toe-off to read, so the W->SD was dropped and came at the next step, 0.63-0.68 s
    later (helper-30's ind4_s2_29 with a stuck insole: 1.67 s after the label, a false and a miss).  A dead
    insole's toe-off is its thigh rising 2 deg over its angle at the heel strike, as for any other W->SD (a
    stopping step's stance thigh stands still)."""
    from conftest import shallow_trailing_knee_beside_a_zero_insole

    bad, t_hs, lead, trail = shallow_trailing_knee_beside_a_zero_insole(seed)
    det = Detector.from_yaml()
    for row in bad.rows():
        if det.update(*row) is not None and det.mode is Mode.STAIR_DESCENT:
            break
    assert 0.0 < det.last_time_s - t_hs < 0.1
    assert det.mode_reason == f"icf2 at {lead} HS, confirmed at {trail} thigh leaving its stance (insole dead)"


def test_a_level_heel_strike_read_late_beside_a_dead_swinging_thigh_is_not_held_as_a_shallow_descent(monkeypatch):
    """S1000-04 with its contacts read 100 ms late and the right insole zero: the left heel strike read at 6.0 s
    finds the right thigh 2.3 deg in front of standing (under the contra_hs gate) but already swinging at 134 deg/s.
    A trailing thigh on the upper step flexes at 19-41 deg/s as the knee bends (helper-30's stairs with an insole
    fault): the shallow-trailing hold beside a dead insole needs it under 80 deg/s (``_FLEXED_DEAD_DPS``); held, that
    thigh's rise confirmed a false W->SD, then SD->W 1 s later."""
    from conftest import late_contacts_beside_a_zero_insole

    import transition_detector.detector as detector_module

    bad = late_contacts_beside_a_zero_insole()
    assert [round(tr.t_s, 2) for tr in _descents(bad) if tr.t_s < 10.0] == [1.82, 8.84]
    monkeypatch.setattr(detector_module, "_FLEXED_DEAD_DPS", math.inf)
    assert [round(tr.t_s, 2) for tr in _descents(bad) if tr.t_s < 10.0] == [1.82, 6.01, 8.84]


@pytest.mark.parametrize("name, fault, t0, t1, start, stop, how", [
    # a zero left insole since 33.25 s: the first descent step's ICF-2 (13.3 deg) was short of the old 3 deg
    # margin over the cut, so W->SD came a step late (72.2 -> 73.35 s, 2.2 s after the label); the left foot leads
    # that descent, and the right foot's toe-off before that heel strike now finds it (71.71 s, 0.58 s after the
    # label: _dead_lead_descent) where the other thigh leaving its stance did (72.21 s)
    ("S5000-28", "zero_insole", 33.25, 77.59, 71.13, 74.06, "(left insole dead, its thigh 19.3 deg below its swing "
                                                            "peak; right thigh 14 deg at the toe-off)"),
    # a stuck left insole since 37.23 s: a stopping step at 63.3 s (ICF-2 13.64 deg) cleared that margin by 0.04
    # (the left foot leads there too: found at the right toe-off, 53.8 s, by _dead_lead_descent; a dead trailing
    # leg's thigh confirming the W->SD is test_with_the_leading_insole_dead_a_descent_fires_at_the_trailing_toe_off)
    ("S5000-20", "stuck_insole", 37.23, 86.87, 53.25, 56.82, "(left insole dead, its thigh 21.9 deg below its swing "
                                                            "peak; right thigh 11 deg at the toe-off)"),
])
def test_with_the_other_insole_dead_a_descent_waits_for_the_other_thigh_to_leave_its_stance(
        name, fault, t0, t1, start, stop, how):
    """A dead insole has no toe-off to wait for; its thigh has: the trailing leg leaving the upper step flexes
    (2.6-27 deg within the window, synthetic and Camargo), a stance leg after a stopping step stands still."""
    from transition_detector import faults as F
    rec = _subject(name)
    bad = getattr(F, fault)(rec, "left", t0, t1)
    trs = [tr for tr in replay(bad, Detector.from_yaml()).transitions if tr.t_s > t0 + 2.0]
    labelled = [(c.name, c.t_s) for c in bad.changes() if c.t_s > t0 + 2.0]
    assert [tr.name for tr in trs] == [n for n, _ in labelled]
    assert all(0.0 < tr.t_s - t < 1.5 for tr, (_, t) in zip(trs, labelled))
    det = Detector.from_yaml()
    for row in bad.rows():
        if det.update(*row) is not None and det.mode is Mode.STAIR_DESCENT and row[0] > start:
            break
    assert row[0] - start < 1.5
    assert det.mode_reason.endswith(how), det.mode_reason


@pytest.mark.parametrize("fault", ["zero_insole", "stuck_insole"])
def test_with_the_leading_insole_dead_a_descent_fires_at_the_trailing_toe_off(fault):
    """S1000-01's first descent step (21.73 s) leads with the left foot, its insole dead: that heel strike cannot
    show, so W->SD waited for the right foot's next heel strike, a step late (1.16 s after the label).  The right
    foot leaves the upper step 0.6 s after the label, its thigh flexed over it, the left thigh dropped from its
    swing's peak by more than the W->SD cut: W->SD there, as a live insole's heel strike would have confirmed."""
    import itertools

    from transition_detector.sources import synthetic_population

    rec = next(itertools.islice(synthetic_population(2, seed=1000), 1, None))
    (t_sd,) = [c.t_s for c in rec.changes() if c.target is Mode.STAIR_DESCENT and 21.0 < c.t_s < 22.5]
    bad = getattr(faults, fault)(rec, "left", t_sd - 6.0, t_sd + 6.0)
    det = Detector.from_yaml()
    fired = None
    for row in bad.rows():
        tr = det.update(*row)
        if tr is not None and tr.target is Mode.STAIR_DESCENT and row[0] > t_sd - 1.0:
            fired = tr
            break
    assert fired is not None and fired.leg == "left" and fired.feature == "icf2", fired
    assert 0.3 < fired.t_s - t_sd < 0.8, fired
    assert "left insole dead" in det.mode_reason and det.active_faults == (f"insole_left_{fault.split('_')[0]}",)
    right = bad.load_right_n
    i = int(np.searchsorted(bad.t_s, fired.t_s))
    assert right[i - 1] >= 20.0 > right[i]  # the right foot's toe-off
    trs = [tr.name for tr in replay(bad, Detector.from_yaml()).transitions if t_sd - 6.0 < tr.t_s < t_sd + 6.0]
    assert trs == [c.name for c in bad.changes() if t_sd - 6.0 < c.t_s < t_sd + 6.0]
    # the trailing (right) insole dead instead: the left heel strike shows, and the right thigh leaving its stance
    # confirms it, as before
    det = Detector.from_yaml()
    for row in getattr(faults, fault)(rec, "right", t_sd - 6.0, t_sd + 6.0).rows():
        tr = det.update(*row)
        if tr is not None and tr.target is Mode.STAIR_DESCENT and row[0] > t_sd - 1.0:
            break
    assert 0.3 < tr.t_s - t_sd < 0.8 and tr.leg == "left", tr
    assert det.mode_reason == "icf2 at left HS, confirmed at right thigh leaving its stance (insole dead)"


def test_a_level_toe_off_beside_a_dead_insole_is_no_descent():
    """The other way round: on level ground and ramps a live foot leaves the ground with its thigh near or behind
    standing (beside a dead insole at most +7 deg over 26 000 toe-offs, synthetic seeds 1000 and 5000; 7.9 on the
    Camargo trials' kinematic contacts), short of the 10 deg of a trailing foot leaving a stair: a dead insole
    over a whole level recording, fast and slow walking, ramps and stops, adds no W->SD."""
    from transition_detector.synth import parse_course

    course = parse_course("stand:2,walk:30,walk_fast:20,stand:1,walk_slow:10,ramp_down:8,ramp_up:8,walk:10,stand:2")
    rec = simulate(course, Subject(name="level", rate_hz=200.0), seed=3)
    for leg in ("left", "right"):
        for fault in ("zero_insole", "stuck_insole"):
            bad = getattr(faults, fault)(rec, leg, 3.0, rec.t_s[-1])
            assert not [tr for tr in replay(bad, Detector.from_yaml()).transitions], (leg, fault)
    # a toe-off read 100-150 ms late finds the thigh already swinging forward past 10 deg (helper-34's probe:
    # 8-14 false W->SD per such recording), but the stance before it went back 15-25 deg behind standing, as no
    # trailing stance on a stair does
    for shift in (0.10, 0.15):
        late = faults.shift_contacts(rec, shift)
        for leg in ("left", "right"):
            bad = faults.zero_insole(late, leg, 3.0, rec.t_s[-1])
            names = [tr.name for tr in replay(bad, Detector.from_yaml()).transitions]
            assert "walk_to_stair_descent" not in names, (shift, leg, names)


def test_a_wobble_just_after_toe_off_is_not_the_swings_flexion_peak():
    """S4242-08's first swing onto a flight (104.5 s) wobbles right after toe-off, below the standing angle,
    before it flexes to 48 deg: that wobble made an "MHF" at ICF-1 -6.9 deg, so SA->W mid-flight and W->SA
    again on the next swing.  A flexion peak stands well above the stance's lowest angle."""
    rec = _subject("S4242-08")
    mhf = []
    det = Detector.from_yaml()
    det.set_event_sink(lambda t, leg, kind, x, f: mhf.append((t, leg, x)) if kind == 1 else None)
    trs = [tr for tr in (det.update(*row) for row in rec.rows()) if tr is not None]
    assert not [m for m in mhf if 104.4 < m[0] < 104.7 and m[1] == "left"]
    left = [m for m in mhf if 104.7 < m[0] < 105.1 and m[1] == "left"]
    assert len(left) == 1 and left[0][2] > 40.0  # the swing's real peak, one per swing
    flight = [tr.name for tr in trs if 103.5 < tr.t_s < 106.5]
    assert flight == ["walk_to_stair_ascent"]


def test_an_insole_that_comes_back_loaded_during_a_sit_down_keeps_its_double_support():
    """A zero insole that reads again 0.3 s into a sit-down: while dead it counted as "may be loaded", and
    back loaded it is a stance of unknown start, so the sit crossing still has its double support."""
    from transition_detector import faults as F
    rec = _subject("S1000-04")
    sit = [c.t_s for c in rec.changes() if c.target is Mode.SIT and 70.0 < c.t_s < 80.0]
    assert sit
    bad = F.zero_insole(rec, "left", 32.8, sit[0] + 0.3)
    names = [tr.name for tr in replay(bad, Detector.from_yaml()).transitions if sit[0] < tr.t_s < sit[0] + 8.0]
    assert names == ["walk_to_sit", "sit_to_walk"]


def test_off_the_stairs_the_papers_exit_ends_a_descent_the_level_cut_just_misses():
    """S777-14's first level step after a flight reads the trailing thigh 4.6 deg behind standing, short of the
    level-step cut (-5 deg); its ICF-2 (2.4 deg) and hs_angle (16.3 deg) are the paper's SD->W.  A trailing thigh
    at or behind standing is off the stairs, so the paper's exit judges there and the descent ends at that step,
    not at the next quiet standing."""
    rec = _subject("S777-14")
    (end,) = [c.t_s for c in rec.changes() if c.source is Mode.STAIR_DESCENT and 34.0 < c.t_s < 35.0]
    exits = [tr for tr in replay(rec, Detector.from_yaml()).transitions
             if tr.name == "stair_descent_to_walk" and end < tr.t_s < end + 3.0]
    assert [(tr.feature, tr.leg) for tr in exits] == [("icf2", "right")]
    assert exits[0].t_s - end < 1.5 and exits[0].value < 10.0


@pytest.mark.parametrize("seed", range(3))
def test_an_insole_that_sticks_loaded_mid_swing_on_the_stairs_is_no_early_level_step(seed):
    """The load jumps to a stance value while the thigh still flexes fast (a stuck or shorted insole mid-swing): a
    heel strike to the load, but the thigh has not peaked.  The swing's MHF is its peak, read in the stance that
    follows, not the angle at that heel strike (38 deg: under the SA->W cut, a false SA->W and W->SA pair)."""
    from conftest import ascent_course, stuck_mid_swing_on_stairs

    rec = ascent_course(seed)
    base = [tr.name for tr in replay(rec, Detector.from_yaml()).transitions]
    out = [tr.name for tr in replay(stuck_mid_swing_on_stairs(rec), Detector.from_yaml()).transitions]
    assert out == base, (out, base)


@pytest.mark.parametrize("seed", range(3))
def test_a_dead_insoles_swing_peak_is_its_own_after_the_higher_stair_swings(seed):
    """With the insole dead, a swing's MHF comes from the thigh alone.  A new swing starts from the lowest angle
    of the extension before it, so the first level swing after the stairs reads its own peak (about 30 deg), not
    the stair swing's (about 50 deg) it followed: SA->W on time, not a step or two late."""
    from conftest import ascent_course

    from transition_detector import faults

    rec = ascent_course(seed)
    t_walk = rec.t_s[np.flatnonzero(rec.mode == int(Mode.STAIR_ASCENT))[-1] + 1]
    clean = [tr for tr in replay(rec, Detector.from_yaml()).transitions if tr.name == "stair_ascent_to_walk"]
    for leg in ("left", "right"):
        bad = faults.zero_insole(rec, leg, t_walk - 4.0)
        det = Detector.from_yaml()
        mhf = []
        det.set_event_sink(lambda ts, lg, k, x, ft: mhf.append((ts, ft["icf1"])) if lg == leg and int(k) == 1 else 0)
        exits = [tr for tr in replay(bad, det).transitions if tr.name == "stair_ascent_to_walk"]
        th = getattr(rec, f"thigh_{leg}_deg")
        ref = det.standing_angles()[0 if leg == "left" else 1]
        for ts, icf1 in mhf:
            if ts > t_walk + 1.0:  # level swings: ICF-1 is this swing's peak above standing
                i = int(np.searchsorted(rec.t_s, ts))
                peak = float(np.max(th[max(0, i - 80):i + 1]))  # the 0.4 s of swing before the MHF
                assert icf1 <= peak - ref + 1.0, (leg, ts, icf1, peak)
        assert len(exits) == 1 and exits[0].t_s - clean[0].t_s <= 0.8, (leg, exits, clean)


@pytest.mark.parametrize("seed", range(3))
def test_with_one_insole_dead_an_ascent_ends_when_the_live_stance_thigh_goes_back_past_the_level_cut(seed):
    """The foot that steps off the top stair onto the level has a dead insole: no heel strike, so the level step
    (the other thigh at that heel strike) cannot read.  The live foot's stance can: on a stair its thigh stays near
    vertical (its foot a step below the other), on the level it goes back past the cut less 4 deg.  Without this
    the ascent ran on to the live leg's next swing, 1.5-1.9 s after the label on the independent generator."""
    from conftest import ascent_course

    from transition_detector import faults

    rec = ascent_course(seed)
    t_walk = rec.t_s[np.flatnonzero(rec.mode == int(Mode.STAIR_ASCENT))[-1] + 1]
    clean = [tr for tr in replay(rec, Detector.from_yaml()).transitions if tr.name == "stair_ascent_to_walk"]
    features = set()
    for leg in ("left", "right"):
        out = replay(faults.zero_insole(rec, leg, t_walk - 4.0), Detector.from_yaml()).transitions
        assert [tr.name for tr in out] == ["walk_to_stair_ascent", "stair_ascent_to_walk"], (leg, out)
        assert abs(out[1].t_s - clean[0].t_s) <= 0.2, (leg, out[1], clean)
        features.add(out[1].feature)
        if out[1].feature == "stance_min":
            assert out[1].leg != leg and out[1].value <= -15.0 and out[1].threshold == -15.0
    assert "stance_min" in features, features


@pytest.mark.parametrize("seed", range(6))
def test_an_ascent_ends_at_the_level_step_also_when_its_heel_strike_is_seen_early(seed):
    """A contact seen early (a worn or misplaced insole) reads the trailing thigh at the level step's heel strike
    before it has gone back as far: 150 ms early, -10.6 to -13.2 deg where it reads -18.8 to -21.1 on time, at or
    above the -11 deg cut for some wearers.  In the double support after that landing it still goes back past -15 deg,
    which a stair's trailing thigh never does (-12 deg at most): the ascent ends at that step, not a step later
    (seed 4: 0.42 s after the on-time exit without the double-support reading)."""
    from conftest import ascent_course

    from transition_detector import faults

    rec = ascent_course(seed)
    clean = [tr for tr in replay(rec, Detector.from_yaml()).transitions]
    assert [tr.feature for tr in clean] == ["icf1", "contra_hs"]  # on time, the level step judges at the heel strike
    out = replay(faults.shift_contacts(rec, -0.15), Detector.from_yaml()).transitions
    assert [tr.name for tr in out] == ["walk_to_stair_ascent", "stair_ascent_to_walk"], out
    assert abs(out[1].t_s - clean[1].t_s) <= 0.2, (out[1], clean[1])
    if out[1].feature == "stance_min":
        assert out[1].value <= -15.0 and out[1].threshold == -15.0, out[1]


def test_the_double_support_reading_leaves_a_stair_stance_that_turns_near_the_cut_alone():
    """A stair's trailing thigh reaches its furthest back slowly, near its turning point; a level one passes the
    cut mid-extension.  The double-support reading judges only while the thigh still goes back at 60 deg/s or
    faster: a wearer whose stair stances go 9 deg further back (-15.1 deg at one, seed 1) keeps the ascent; without
    the speed condition that stance gave an SA->W mid-flight and a W->SA back."""
    from conftest import over_extended_ascent

    out = replay(over_extended_ascent(1, 9.0), Detector.from_yaml()).transitions
    assert [tr.name for tr in out] == ["walk_to_stair_ascent", "stair_ascent_to_walk"], out


def test_a_fast_level_swing_near_the_w_sa_cut_whose_stance_thigh_goes_back_fast_is_no_stair_ascent(monkeypatch):
    """helper-37's large, brisk wearer: before two flights a fast level swing peaks just over the W->SA cut with the
    other foot down and its thigh extending, so ``ascent_other_max_dps`` let it through (W->SA, SA->W 0.35 s later).
    Its stance thigh went back faster than 120 deg/s, standing behind standing: the body moving forward fast, not
    slowed for a step (``_SA_STANCE_BACK_DPS``)."""
    from conftest import large_brisk_climber

    import transition_detector.detector as detector_module

    rec = large_brisk_climber()

    def ascents():
        return [round(tr.t_s, 2) for tr in replay(rec, Detector.from_yaml()).transitions
                if tr.target is Mode.STAIR_ASCENT]

    assert ascents() == [4.18, 13.38, 22.61]  # each 0.26-0.34 s after its label
    monkeypatch.setattr(detector_module, "_SA_STANCE_BACK_DPS", math.inf)
    assert ascents() == [4.18, 12.26, 13.38, 21.8, 22.61]


def test_a_second_stair_swing_whose_stance_lifts_the_body_fast_is_still_a_stair_ascent(monkeypatch):
    """Near the W->SA cut an MHF whose other thigh goes back faster than 120 deg/s is a fast level swing's
    (``_SA_STANCE_BACK_DPS``), but only on a level stance: when a flight's first stair swing peaks under the cut
    (helper-37's brisk, large-strided climber), the second swing's stance thigh lifts the body off the first stair,
    going back at 141 deg/s while still in front of standing.  Judged there too, W->SA came a swing later, 1.38 s
    after the label (the window ends at 1.5 s)."""
    from conftest import fast_climber_with_a_low_first_stair_swing

    import transition_detector.detector as detector_module

    rec = fast_climber_with_a_low_first_stair_swing()

    def ascents():
        return [round(tr.t_s, 3) for tr in replay(rec, Detector.from_yaml()).transitions
                if tr.target is Mode.STAIR_ASCENT]

    assert ascents() == [4.545, 15.485, 25.17]  # the second flight's label at 14.58 s: 0.905 s, at its second swing
    monkeypatch.setattr(detector_module, "_SA_LEVEL_STANCE_DEG", math.inf)
    assert ascents() == [4.545, 15.96, 25.17]


@pytest.mark.parametrize("seed", range(3))
def test_a_low_stair_swing_under_the_w_sa_cut_is_caught_at_its_landing(seed):
    """A wearer whose stair swings peak lower (stair_peak_deg 46: ICF-1 about 40 deg, a few degrees under the
    41.5 deg W->SA cut, like a low riser or the independent generator's indep_s11 and indep_s43, whose whole
    flight was missed): the heel strike lands like a stair step (the thigh still flexed 37-38 deg, the other thigh
    not behind), so the ascent is found at that landing, not a swing or a flight later (seed 0: 1.2 s later)."""
    rec = simulate("stand:2,walk:6,stairs_up:8,walk:6,stand:2",
                   Subject(name="m", rate_hz=200.0, stair_peak_deg=46.0), seed=seed)
    t_sa = rec.t_s[np.flatnonzero(rec.mode == int(Mode.STAIR_ASCENT))[0]]
    out = replay(rec, Detector.from_yaml()).transitions
    assert [tr.name for tr in out] == ["walk_to_stair_ascent", "stair_ascent_to_walk"], out
    assert out[0].feature == "hs_angle" and out[0].value >= 32.0, out[0]
    assert out[0].t_s - t_sa <= 0.6, (out[0], t_sa)
    base = replay(rec, Detector(load_config(None, {"ascent_hs_angle_deg": 90.0}))).transitions  # off
    assert all(tr.feature != "hs_angle" for tr in base)


def test_a_stop_on_the_level_ends_the_stairs_though_the_thighs_tremble_past_the_quiet_speed():
    """Standing upright at the bottom of the stairs ends the descent after 0.2 s.  A settling stance (or an encoder
    that reads 0.9 deg of 10 Hz noise) moves the thighs at up to ~35 deg/s, past `standing_quiet_dps` (30): that
    restarted the upright time at every crossing, and the descent ran on while the wearer stood (the independent
    generator's indep_s00: 1.6 s after the label).  Upright allows 1.5 times the quiet speed."""
    from conftest import keyed_rows

    det = Detector.from_yaml()
    for row in keyed_rows(0.0, 200.0, [(0.0, 0.0, 0.0, 350.0, 350.0), (1.5, 0.0, 0.0, 350.0, 350.0)]):
        det.update(*row)  # quiet standing: the standing angles
    det.set_mode(Mode.STAIR_DESCENT)
    out = []
    for t, thl, thr, ll, lr in keyed_rows(1.5, 200.0, [(0.0, 0.0, 0.0, 350.0, 350.0), (3.0, 0.0, 0.0, 350.0, 350.0)]):
        w = 0.9 * math.sin(2.0 * math.pi * 10.0 * (t - 1.5))  # the thigh rate swings +-35 deg/s
        tr = det.update(t, thl + w, thr - w, ll, lr)
        if tr:
            out.append(tr)
    assert [tr.name for tr in out] == ["stair_descent_to_walk"], out
    assert out[0].feature == "standing_s" and out[0].t_s - 1.5 <= 0.5, out[0]


def test_a_long_striding_walker_landing_with_the_thigh_high_is_no_stair_step():
    """A walker with 1.5 times the usual range of motion lands level steps at hs_angle 33-34 deg with swings
    inside the stair step's ICF-1 window: only the other thigh, 25-35 deg behind at the landing (on a stair it
    stands a step below, near vertical), tells the step from a stair.  20 s of walking: no transition (without the
    `contra_hs` gate, W->SA / SA->W pairs from the first strides)."""
    rec = simulate("stand:2,walk:20,stand:2", Subject(name="b", rate_hz=200.0, rom_scale=1.5), seed=1)
    assert replay(rec, Detector.from_yaml()).transitions == []


def test_the_stair_step_waits_for_a_clear_level_heel_strike_after_a_transition():
    """The stair step's ICF-1 window starts where the SA->W exit on ICF-1 ends (the W->SA cut less
    `stair_hysteresis_deg`).  A misaligned wearer without a warm-up (ROM x 0.68, S1000-15) reads stair swings on
    both sides of it: an SA->W mid-flight, and the next stair landing flipped the mode back, three times in 5 s.
    After a transition the stair step waits for a heel strike whose other thigh trails (a level step).
    (Adaptation off: from 10 strides its ICF-1 scale finds that flight at its first swing,
    `test_a_misaligned_wearers_first_flight_before_20_strides_is_found_at_its_first_swing`.)"""
    from transition_detector.sources import synthetic_population

    rec = list(synthetic_population(20, 1000, rom_range=(0.5, 0.8)))[15]
    out = [tr for tr in replay(rec, Detector.from_yaml(adapt_min_strides=0.0)).transitions if tr.t_s < 20.0]
    assert [(tr.name, tr.feature) for tr in out] == [("walk_to_stair_ascent", "hs_angle"),
                                                      ("stair_ascent_to_walk", "icf1")], out


@pytest.mark.parametrize("n, early", [(0, 0), (5, 5), (9, 9), (10, 10), (11, 10), (19, 10), (20, 10), (21, 11),
                                      (40, 20)])
def test_the_early_icf_scale_starts_at_half_of_adapt_min_strides_10_at_least(n, early):
    from transition_detector.detector import adapt_early_strides

    assert adapt_early_strides(n) == early


def test_the_early_icf_scale_waits_for_the_walking_side_guards_sample_and_scales_icf_only():
    """Strides counted, but a feature's history short (a NaN peak is not kept): no early scale yet; then ICF-1 and
    ICF-2 are read at it, contra_hs and hs_angle not."""
    det = Detector.from_yaml()
    det.set_mode(Mode.WALK)
    det._stale = False
    det._strides = [30.0] * 12  # a range of motion of 30 deg: 30 / 44 = 0.68
    det._walk_hi = {"icf1": [20.0] * 12, "icf2": [5.0] * 9}
    det._adapt(0, 0)
    assert det.icf_scale == 1.0
    det._walk_hi["icf2"].append(5.0)
    det._adapt(0, 0)
    assert det.icf_scale == pytest.approx(30.0 / 44.0) and det.adaptation_scale == 1.0
    leg = det._left
    leg.theta_mhf, leg.theta_hs, leg.ref, leg.contra_hs = 40.0, 30.0, 5.0, -10.0
    assert det._feature(leg, "icf1") == pytest.approx(35.0 * 44.0 / 30.0)
    assert det._feature(leg, "icf2") == pytest.approx(10.0 * 44.0 / 30.0)
    assert det._feature(leg, "hs_angle") == 25.0 and det._feature(leg, "contra_hs") == -10.0


def test_a_dead_lead_descent_in_the_early_window_reads_icf2_at_the_early_scale():
    """S1000-04 (misaligned) with its leading insole reading zero: W->SD at the live foot's toe-off, 12 strides in,
    from the dead leg's drop below its swing peak, read at the ICF scale (0.84) as the heel strike's ICF-2 would
    be: 22.2 deg (18.7 at the full scale of 1.0)."""
    from transition_detector.sources import synthetic_population

    rec = faults.zero_insole(list(synthetic_population(20, 1000, rom_range=(0.5, 0.8)))[4], "right", 10.0, 20.0)
    det = Detector.from_yaml()
    out = [tr for tr in replay(rec, det).transitions if tr.t_s < 14.0]
    sd = [tr for tr in out if tr.name == "walk_to_stair_descent"]
    assert len(sd) == 1 and 11.14 < sd[0].t_s < 11.14 + 1.0, out
    assert sd[0].value > 21.0, sd[0]


def test_a_wearer_saved_before_20_strides_keeps_its_early_icf_scale(tmp_path):
    """A wearer file written between 10 and 20 strides: the early ICF scale and the strides learnt so far come
    back (before, only the scale of 1.0 was saved, and 20 nominal strides were seeded in its place)."""
    from transition_detector.sources import synthetic_population

    rec = list(synthetic_population(20, 1000, rom_range=(0.5, 0.8)))[15]
    det = Detector.from_yaml()
    for row in rec.rows():
        if row[0] >= 8.0:
            break
        det.update(*row)
    assert det.adaptation_scale == 1.0 and 0.7 < det.icf_scale < 0.8 and det.wearer()["strides"] == 10
    det.save_wearer(tmp_path / "w.yaml")
    fresh = Detector.from_yaml()
    fresh.load_wearer_yaml(tmp_path / "w.yaml")
    assert fresh.adaptation_scale == 1.0 and fresh.icf_scale == pytest.approx(det.icf_scale, abs=1e-4)
    assert fresh.wearer()["strides"] == 10
    with pytest.raises(ConfigError):
        fresh.load_wearer({"standing_deg": [1, 2], "adaptation_scale": 1.0, "icf_scale": 0.2, "strides": 3})


def test_a_misaligned_wearers_first_flight_before_20_strides_is_found_at_its_first_swing():
    """ICF-1 and ICF-2 are read at the scale learnt so far from half of `adapt_min_strides` (10 strides), every
    other angle from `adapt_min_strides`.  S1000-15 (range of motion x 0.68, no warm-up) climbs its first flight
    (7.74-14.22 s) after 10 clear level steps: unscaled, its stair swings (ICF-1 37.8-41.9 deg) peak around the
    41.5 deg W->SA cut, so the flight was found at a landing (hs_angle, 8.81 s) and left mid-flight (9.79 s).
    (The 10th level step lands at 7.66 s, 80 ms before the flight's label: a regression test on that margin.)"""
    from transition_detector.sources import synthetic_population

    rec = list(synthetic_population(20, 1000, rom_range=(0.5, 0.8)))[15]
    det = Detector.from_yaml()
    seen = []

    def sink(t_s, leg, kind, value, feats):
        seen.append((t_s, det.adaptation_scale, getattr(det, "icf_scale", None)))

    det.set_event_sink(sink)
    out = [tr for tr in replay(rec, det).transitions if tr.t_s < 20.0]
    assert [(tr.name, tr.feature) for tr in out] == [("walk_to_stair_ascent", "icf1"),
                                                      ("stair_ascent_to_walk", "contra_hs")], out
    assert 7.74 < out[0].t_s < 7.74 + 0.5 and 14.22 < out[1].t_s < 14.22 + 0.6
    at = [x for x in seen if x[0] <= out[0].t_s][-1]
    assert at[1] == 1.0 and 0.5 <= at[2] < 0.8  # early: ICF-1 scaled, every other angle not yet
    assert det.adaptation_scale == pytest.approx(det.icf_scale)  # (the full scale from 20 strides on)


def test_a_swing_crossing_the_sit_boundary_beside_a_dead_insole_is_no_sit_down():
    """A dead insole reads "may be loaded", so a swing's thigh crossing the sit boundary found the double support
    the sit crossing needs: the first stair swing (ICF-3 206 deg/s, under `sit_max_rate_dps`) gave W->S, and the
    whole flight was missed.  With both feet planted the pelvis turns both thighs alike (at every sit-down and
    stand-up crossing of the synthetic and independent generators the faster thigh was within 4 times the slower
    one's speed plus 2 deg/s; the bound is 4 times plus 60); a swing moves one thigh alone (the stance thigh at
    12 deg/s)."""
    from conftest import ascent_course

    from transition_detector import faults

    rec = ascent_course(4)
    t_sa = rec.t_s[np.flatnonzero(rec.mode == int(Mode.STAIR_ASCENT))[0]]
    clean = [tr for tr in replay(rec, Detector.from_yaml()).transitions]
    for t0 in np.arange(t_sa - 2.0, t_sa - 0.9, 0.1):
        out = replay(faults.zero_insole(rec, "left", t0), Detector.from_yaml()).transitions
        assert [tr.name for tr in out] == [tr.name for tr in clean], (t0 - t_sa, out)
        assert abs(out[0].t_s - clean[0].t_s) <= 0.5, (t0 - t_sa, out[0], clean[0])


def test_a_slow_walkers_stance_thigh_beside_a_dead_insole_is_no_sit_down_on_a_noisy_encoder():
    """A slow walker (strides 1.8 times as long) with 1 deg of encoder noise, the right insole reading zero: stepping
    off onto the stairs, the left stance thigh lowers the body, flexing at 30-50 deg/s, while the right swing ends
    (its 50 ms velocity -3 deg/s).  On the 10 ms velocities, noise had both thighs flexing, alike: a sit-down's
    onset, W->S, and the whole flight read as sitting.  Beside a dead insole both must flex on the 50 ms
    velocities (every sit-down event beside a dead insole measured: both at 28 deg/s or more)."""
    from conftest import slow_walker_descent_with_an_insole_zero

    bad = slow_walker_descent_with_an_insole_zero("right")
    rep = replay(bad, Detector.from_yaml())
    assert [t.target for t in rep.transitions] == [Mode.STAIR_DESCENT, Mode.WALK]
    labelled = [c.t_s for c in bad.changes()]
    assert all(abs(t.t_s - c) < 0.5 for t, c in zip(rep.transitions, labelled))


def test_a_slow_swing_under_the_quiet_speed_is_no_quiet_standing():
    """The same slow walker, the left insole reading zero: mid-flight its left thigh swings at 20-30 deg/s, under
    `standing_quiet_dps` on the 50 ms velocity, with the right thigh near standing, and the dead foot reads "may be
    loaded": that was 0.5 s of quiet standing, SD->W mid-flight and W->SD 0.7 s later.  A thigh that has travelled
    _QUIET_DRIFT_DEG since the stillness began is moving, however slowly: it ends no stair mode."""
    from conftest import slow_walker_descent_with_an_insole_zero

    rep = replay(slow_walker_descent_with_an_insole_zero("left"), Detector.from_yaml())
    assert [t.target for t in rep.transitions] == [Mode.STAIR_DESCENT, Mode.WALK]
    assert rep.transitions[1].feature != "standing_s"


@pytest.mark.parametrize("seed", range(3))
def test_a_dead_insole_that_reads_again_as_its_foot_lands_on_the_floor_still_lets_the_descent_end(seed):
    """An insole that reads again mid-stance gives no heel strike (`revive`), so when the fault ends just as that
    foot lands off the last stair, the level step never sees that landing, and with both insoles live again the
    other foot's toe-off did not judge it either: the descent ran on to the paper's ICF-2 exit a step later
    (0.52-0.55 s).  The toe-off still judges a stance in which the other foot's heel strikes went unseen."""
    from conftest import revive_at_landing

    rec = simulate("stand:2,walk:6,stairs_down:8,walk:6,stand:2", Subject(name="d", rate_hz=200.0), seed=seed)
    clean = [tr for tr in replay(rec, Detector.from_yaml()).transitions if tr.name == "stair_descent_to_walk"]
    for leg in ("left", "right"):
        bad = revive_at_landing(rec, leg)  # reads again at its heel strike off the last stair
        exits = [tr for tr in replay(bad, Detector.from_yaml()).transitions if tr.name == "stair_descent_to_walk"]
        assert len(exits) == 1 and abs(exits[0].t_s - clean[0].t_s) <= 0.2, (leg, exits, clean)


def test_a_stride_whose_mhf_comes_after_its_heel_strike_still_teaches_the_adaptation():
    """With contacts seen 100 ms early most heel strikes come while the thigh still flexes, and the MHF is read
    after them.  The adaptation learns at the heel strike: such a stride gives its peak so far (what the MHF at
    the heel strike used to be), or 28 of 39 level strides would be missing from the wearer's walking-side
    history and the scale would fall to the early contacts' shortened stride range (0.99 -> 0.79 on a helper's
    subject: a level step then read above the W->SA cut)."""
    from transition_detector import faults

    rec = simulate("stand:2,walk:40,stand:2", Subject(name="a", rate_hz=200.0), seed=4)
    seen = []
    for r in (rec, faults.shift_contacts(rec, -0.1)):
        det = Detector.from_yaml()
        for row in r.rows():
            det.update(*row)
        seen.append((len(det._strides), {k: len(v) for k, v in det._walk_hi.items()}))
    assert seen[0][0] >= 30 and seen[1] == seen[0], seen


@pytest.mark.parametrize("lag_s", [0.3, 0.5])
def test_a_sit_down_whose_second_thigh_follows_late_is_still_a_sit_down(lag_s):
    """One thigh goes down onto the seat first, the other follows 0.3-0.5 s later (a common asymmetric sit): at
    the first thigh's crossing the other is still 20-30 deg behind, at the second's the first is already seated,
    and the split gate refused both, so the wearer sat in walk mode and the stand-up was lost too (3 of 6 and
    6 of 6 missed).  With both insoles live, a thigh crossing down onto the seat beside one already on it is a
    sit-down: both feet carry the body for `sit_min_double_support_s`, which no swing does."""
    from conftest import late_following_sit

    for seed in range(6):
        r, t_sit = late_following_sit(seed, lag_s)
        out = replay(r, Detector.from_yaml()).transitions
        assert [tr.name for tr in out] == ["walk_to_sit", "sit_to_walk"], (seed, out)
        assert 0.0 < out[0].t_s - t_sit <= 1.5, (seed, out[0].t_s - t_sit)


@pytest.mark.parametrize("seed", range(3))
def test_a_noisy_encoder_still_learns_the_standing_angle(seed):
    """White encoder noise of 1 deg at 200 Hz gives the control-rate velocity a 26 deg/s standard deviation: the
    quiet-standing test (30 deg/s for 0.5 s) was never met, so a wearer standing at -3 deg kept the 5 deg default
    and read every ICF-1 and trailing thigh 8 deg off.  Stillness is judged on the velocity low-passed once more
    (``_STILL_TAU_S``): the standing angle is learnt."""
    rec = simulate("stand:3,walk:6,stand:3,sit:4,stand:3,walk:4",
                   Subject(name="n", rate_hz=200.0, stand_angle_deg=-3.0, noise_deg=1.0), seed=seed)
    det = Detector.from_yaml()
    rep = replay(rec, det)
    assert all(abs(a + 3.0) < 0.5 for a in det.standing_angles()), det.standing_angles()
    assert [t.target for t in rep.transitions] == [Mode.SIT, Mode.WALK]


@pytest.mark.parametrize("seed", (0, 1, 3))
def test_a_dead_insoles_swing_starts_no_peak_on_encoder_noise(seed):
    """With an insole dead, the swing's MHF comes from the thigh alone.  Encoder noise of 0.5 deg at the turn
    from stance to swing made a "peak" of the swing's first samples (ICF-1 -1.6 to -2.9 deg in an ascent: SA->W
    mid-flight, then W->SA at the next swing).  As with a live insole, the peak must stand _MHF_MIN_RISE_DEG
    above the lowest angle before it."""
    from conftest import ascent_with_an_insole_zero

    rep = replay(ascent_with_an_insole_zero(seed, "left", 0.5), Detector.from_yaml())
    assert [t.target for t in rep.transitions] == [Mode.STAIR_ASCENT, Mode.WALK]
    assert rep.transitions[1].feature in ("stance_min", "contra_hs")


@pytest.mark.parametrize("seed, leg", [(1, "right"), (5, "right"), (9, "right"), (8, "left")])
def test_a_dead_insoles_swing_peak_is_judged_on_the_slow_velocity_too(seed, leg):
    """With 1.5 deg of encoder noise a dead leg's thigh, starting its stair swing, can rise 5 deg above its lowest
    angle and fall back for one sample (the 10 ms velocity turns negative): that was a "peak" 5 deg above the
    stance (ICF-1 0.7-2.6 deg on helper-30's stairs), so SA->W mid-flight and W->SA at the next swing.  The thigh-only
    peak also needs the velocity low-passed over 50 ms (``vs``) to have stopped rising."""
    from conftest import ascent_with_an_insole_zero

    rep = replay(ascent_with_an_insole_zero(seed, leg, 1.5), Detector.from_yaml())
    assert [t.target for t in rep.transitions] == [Mode.STAIR_ASCENT, Mode.WALK]


@pytest.mark.parametrize("seed", (3, 5, 6))
def test_an_ascent_does_not_end_at_a_peak_in_a_stair_swing_s_first_degrees(seed):
    """A stair foot leaves with its thigh already flexing, so the stance's lowest angle lies well below it: with
    1.5 deg of encoder noise the swing's first degrees turned into a "peak" 5 deg above that lowest angle (ICF-1
    0.4-4.7 deg: SA->W mid-flight, then W->SA at the next swing).  In an ascent, an MHF exit needs the peak
    ``_MHF_MIN_RISE_DEG`` above where the swing began as well."""
    rec = simulate("stand:2,walk:6,stairs_up:14,walk:6,stand:2", Subject(name="a", rate_hz=200.0, noise_deg=1.5),
                   seed=seed)
    rep = replay(rec, Detector.from_yaml())
    assert [t.target for t in rep.transitions] == [Mode.STAIR_ASCENT, Mode.WALK]
    assert rep.transitions[1].feature == "contra_hs"
