"""Real recordings (Camargo et al. 2021); skipped when ../shared/data is absent."""
import pytest

from conftest import camargo_trials, larger_wearer
from transition_detector import Detector
from transition_detector.camargo import plate_onsets, read_camargo
from transition_detector.evaluation import replay

TRIALS = camargo_trials()
pytestmark = pytest.mark.skipif(not TRIALS, reason="../shared/data/camargo_gt21 not present")


@pytest.fixture(scope="module")
def replays():
    det = Detector.from_yaml()
    out = {}
    for p in TRIALS:
        rec = read_camargo(p)
        out[p.stem] = (rec, replay(rec, det, keep_events=True))
    return out


def test_reader_gives_thigh_angles_in_the_documented_range(replays):
    for name, (rec, _) in replays.items():
        assert rec.rate_hz == pytest.approx(200.0, rel=0.01)
        assert -45 < rec.thigh_left_deg.min() < -10 and 25 < rec.thigh_left_deg.max() < 50, name
        assert 600 < rec.meta["body_weight_n"] < 900


def test_force_plate_heel_strikes_detected_within_50_ms(replays):
    n = 0
    for name, (rec, rep) in replays.items():
        hs = [(t, leg) for t, leg, kind, _ in rep.events if kind == 2]
        for t0, leg in plate_onsets(rec):
            errs = [t - t0 for t, l in hs if l == leg and abs(t - t0) < 0.3]
            assert errs, (name, t0, leg)
            assert min(abs(e) for e in errs) <= 0.050, (name, t0, leg, errs)
            n += 1
    assert n >= 30


def test_level_walking_raises_at_most_the_measured_false_transitions(replays):
    """Measured: one false W->SD, at the stopping step of ccw_fast, ended by the
    standing reset 0.6 s later (see docs/RESULTS.md); nothing else."""
    got = [(name, t.name, t.feature) for name, (_, rep) in replays.items() for t in rep.transitions]
    assert len(got) <= 2, got
    if got:
        assert got[0][1:] == ("walk_to_stair_descent", "icf2")
        assert got[1][1:] == ("stair_descent_to_walk", "standing_s")
        rep = replays[got[0][0]][1]
        assert rep.transitions[1].t_s - rep.transitions[0].t_s < 1.0  # never stuck in SD while standing


def test_the_real_stopping_step_is_no_descent_because_the_other_foot_stays_down():
    """ccw_fast ends with a stopping step whose ICF-2 (13.4 deg) and trailing thigh are inside the W->SD box:
    the paper's rule (fire at the heel strike) gives W->SD there; waiting for the other foot's toe-off does not,
    because that foot stays down.  (With the standing angles learnt the trailing thigh there reads 1.4 deg, under
    the box's 3.8 anyway: the trial stands still for a moment at 14 s.  ``standing_hold_s`` 5 s keeps the 5 deg
    default until the stop, as the reference was before stillness was judged on the slow velocity.)"""
    from transition_detector.modes import Mode

    (path,) = [p for p in TRIALS if "ccw_fast" in str(p)]
    rec = read_camargo(path)
    at_hs = [tr for tr in replay(rec, Detector.from_yaml(descent_confirm_s=0.0, standing_hold_s=5.0)).transitions]
    assert [(tr.target, tr.feature) for tr in at_hs][:1] == [(Mode.STAIR_DESCENT, "icf2")]
    assert 13.0 < at_hs[0].value < 14.0
    assert replay(rec, Detector.from_yaml(standing_hold_s=5.0)).transitions == []
    assert replay(rec, Detector.from_yaml()).transitions == []


def test_a_stopping_step_on_a_constant_kinematic_load_waits_for_its_toe_off():
    """Between the force plates the reader fills a constant half body weight: a load that never moved in its
    stance is a contact from kinematics, whose toe-off edge comes.  cw_slow with every thigh's range of motion
    x 1.3 about its standing angle (a larger wearer) and contacts 50 ms late: a stopping step meets the W->SD box
    (ICF-2 10.8, other thigh 7.4 deg), and the standing thigh wobbles 2 deg on that constant load.  The wobble
    is no toe-off: no transition (it was W->SD, then SD->W at the stop)."""
    from transition_detector import faults

    (path,) = [p for p in TRIALS if "cw_slow" in str(p) and "ccw" not in str(p)]
    rec = read_camargo(path)
    stand_l, stand_r = 4.25, 7.30  # its quiet-standing thigh angles (median over 0.5 s of double support)
    big = larger_wearer(rec, 1.3, stand_l, stand_r)
    late = faults.shift_contacts(big, 0.05)
    assert replay(late, Detector.from_yaml()).transitions == []


def test_a_level_swing_peak_read_with_the_other_foot_off_is_no_stair_ascent(monkeypatch):
    """cw_fast with the range of motion x 1.3 about 5 deg (a larger, faster wearer): its swings peak at ICF-1
    44-47 deg, above the W->SA cut, and the peak is read at the landing, when the other foot has already left
    the ground and its thigh swings forward (18.86 s: other foot airborne).  A stair swing peaks while the other
    leg lifts the body from the step below: W->SA at an MHF needs the other foot down and its thigh moving
    forward no faster than ``ascent_other_max_dps`` (0: extending).  Off, the trial gives two W->SA / SA->W pairs;
    on, only the one whose other foot is down and thigh extending (22.42 s), and only without the stance-speed
    rule (next test)."""
    import transition_detector.detector as detector_module
    from transition_detector.modes import Mode

    monkeypatch.setattr(detector_module, "_SA_STANCE_BACK_DPS", float("inf"))
    (path,) = [p for p in TRIALS if "cw_fast" in str(p) and "ccw" not in str(p)]
    rec = read_camargo(path)
    big = larger_wearer(rec, 1.3, 5.0, 5.0)
    off = [tr for tr in replay(big, Detector.from_yaml(ascent_other_max_dps=5000.0)).transitions
           if tr.target is Mode.STAIR_ASCENT]
    on = [tr for tr in replay(big, Detector.from_yaml()).transitions if tr.target is Mode.STAIR_ASCENT]
    assert [round(tr.t_s, 2) for tr in off] == [18.86, 22.16]
    assert [round(tr.t_s, 2) for tr in on] == [22.42]


@pytest.mark.parametrize("trial, scale", (("cw_fast", 1.3), ("cw_fast", 1.2), ("ccw_fast", 1.3)))
def test_a_fast_level_swing_over_the_w_sa_cut_with_the_stance_thigh_going_back_fast_is_no_stair_ascent(
        monkeypatch, trial, scale):
    """The fast trials with the range of motion x 1.2-1.3 (a larger, faster wearer) swing once 2-6 deg over the W->SA
    cut with the other foot down and its thigh extending (cw_fast 22.42 s, ccw_fast 13.30 s): W->SA, SA->W at the
    next swing.  A stance thigh turns with the body's forward speed: there it went back at 198-249 deg/s (50 ms
    velocity), at the first stair swing's peak at 19-90 deg/s (synthetic and helper-30's stairs).  Within 8 deg of
    the cut, W->SA needs it going back no faster than 120 deg/s; without that rule the pair comes back."""
    import transition_detector.detector as detector_module
    from transition_detector.modes import Mode

    (path,) = [p for p in TRIALS if p.stem.startswith("levelground_" + trial)]
    big = larger_wearer(read_camargo(path), scale, 5.0, 5.0)
    assert replay(big, Detector.from_yaml()).transitions == []
    monkeypatch.setattr(detector_module, "_SA_STANCE_BACK_DPS", float("inf"))
    without = replay(big, Detector.from_yaml()).transitions
    assert [tr.target for tr in without] == [Mode.STAIR_ASCENT, Mode.WALK]


def test_an_encoder_offset_moves_the_sit_boundary_with_the_standing_angle():
    """ccw_slow with each thigh's range of motion x 1.3 about its first second and 10 deg added (a larger wearer
    whose encoders read 10 deg high): its slow swings peak over the 35 deg sit boundary (+ 3 deg of hysteresis) in a
    long double support, and with the boundary fixed until the adaptation's 20 strides that read as a sit-down:
    W->S at 8.67 s, S->W at 9.21 s.  The boundary stands as far above the learnt standing angle as above the default
    (30 deg), as the adaptation already placed it: no transition."""
    from conftest import homed_high_larger_wearer

    (path,) = [p for p in TRIALS if "ccw_slow" in str(p)]
    assert replay(homed_high_larger_wearer(read_camargo(path), 1.3, 10.0), Detector.from_yaml()).transitions == []


@pytest.mark.parametrize("fault", ("zero_insole", "stuck_insole"))
def test_a_heel_strike_beside_a_dead_insole_whose_thigh_swings_through_is_no_descent(fault):
    """ccw_fast with its contacts 50 ms late and the left insole dead all trial: at the right heel strike of
    14.11 s (ICF-2 20.7 deg, over the W->SD cut) the left foot had left the ground 0.2 s before (the kinematic
    contacts read a flight) and its thigh swings through, 19 deg in front of standing at 228 deg/s (over 50 ms).  A
    dead insole reads "may be loaded", so that thigh read as a trailing foot on the upper step (contra_hs 19 deg, over
    the 3.8 deg gate): W->SD, then SD->W 0.7 s later.  A first descent step's trailing thigh flexes at 99 deg/s at
    most (synthetic and helper-30's stairs); one flexing at 200 deg/s or faster swings: no support to read there."""
    from transition_detector import faults

    (path,) = [p for p in TRIALS if "ccw_fast" in str(p)]
    late = faults.shift_contacts(read_camargo(path), 0.05)
    bad = getattr(faults, fault)(late, "left", late.t_s[0], late.t_s[-1])
    seen = []
    det = Detector.from_yaml()
    det.set_event_sink(lambda t, leg, kind, x, f: seen.append((t, leg, f)) if kind == 2 else None)
    assert [tr for tr in (det.update(*row) for row in bad.rows()) if tr is not None] == []
    (hs,) = [(t, f) for t, leg, f in seen if leg == "right" and 14.05 < t < 14.15]
    assert hs[1]["icf2"] > 15.0 and hs[1]["contra_hs"] != hs[1]["contra_hs"]  # over the cut, but no support
    assert "insole_left_" + fault.split("_")[0] in det.active_faults


def test_a_step_off_after_standing_beside_a_dead_insole_is_no_descent():
    """cw_normal with the right thigh's range of motion x 1.15 (a longer right stride), contacts 50 ms late and the
    left insole reading zero: the wearer stops (the left thigh's closing swing peaks at 15.9 s), stands 2.3 s and
    steps off again with the right foot.  Its toe-off, read late, finds the right thigh 11 deg in front of standing,
    after a standing stance that never went back, and the left thigh 13 deg below that old peak: the trailing foot
    of a first descent step, by each of those (W->SD at 18.5 s, SD->W 1.7 s later).  A first descent step's
    trailing toe-off follows the dead leg's lowering from its peak within 0.22-0.51 s, a hesitation on that step
    adding 0.7-1.3 s (helper-35); a peak 2.55 s old is none (``_DEAD_LEAD_RECENT_S``, 2 s)."""
    from conftest import longer_right_stride
    from transition_detector import faults

    (path,) = [p for p in TRIALS if "cw_normal" in str(p) and "ccw" not in str(p)]
    late = faults.shift_contacts(longer_right_stride(read_camargo(path), 1.15), 0.05)
    assert replay(faults.zero_insole(late, "left", late.t_s[0], late.t_s[-1]), Detector.from_yaml()).transitions == []
