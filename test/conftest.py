import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
CAMARGO = DATA / "camargo_gt21"

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "58")


@pytest.fixture(scope="session")
def demo_recording():
    from transition_detector.synth import Subject, simulate

    return simulate(subject=Subject(name="demo", rate_hz=200.0), seed=7)


def camargo_trials():
    if not (CAMARGO / "ik").is_dir():
        return []
    return sorted((CAMARGO / "ik").glob("*.mat"))


def larger_wearer(rec, scale, about_left, about_right):
    """``rec`` as a wearer whose thighs swing ``scale`` times as far about these angles (deg): each thigh's range of
    motion scaled about its standing angle; loads and labels as recorded."""
    import dataclasses

    return dataclasses.replace(rec, thigh_left_deg=about_left + scale * (rec.thigh_left_deg - about_left),
                               thigh_right_deg=about_right + scale * (rec.thigh_right_deg - about_right))


def homed_high_larger_wearer(rec, scale, offset_deg):
    """``rec`` with each thigh's range of motion ``scale`` times as large about its median over the first second, then
    ``offset_deg`` added to both (a larger wearer whose encoders were homed that far off); loads and labels as
    recorded."""
    import dataclasses

    import numpy as np

    about = [float(np.median(getattr(rec, f"thigh_{leg}_deg")[: int(rec.rate_hz)])) for leg in ("left", "right")]
    big = larger_wearer(rec, scale, *about)
    return dataclasses.replace(big, thigh_left_deg=big.thigh_left_deg + offset_deg,
                               thigh_right_deg=big.thigh_right_deg + offset_deg)


def longer_right_stride(rec, scale):
    """``rec`` with the right thigh's range of motion ``scale`` times as large about its median over the first second
    (a wearer with a longer right stride); the left thigh, loads and labels as recorded."""
    import dataclasses

    import numpy as np

    right = rec.thigh_right_deg
    about = float(np.median(right[: int(rec.rate_hz)]))
    return dataclasses.replace(rec, thigh_right_deg=about + scale * (right - about))


def keyed_rows(t0, rate, keys, sway=True):
    """Rows ``(t, thigh_l, thigh_r, load_l, load_r)`` from ``t0`` at ``rate``, interpolating ``keys``: a list of
    ``(t from t0, thigh_l, thigh_r, load_l, load_r)``; a loaded reading sways by 1 N (a live insole)."""
    import numpy as np

    kt = [k[0] for k in keys]
    rows = []
    for k in range(int(round(kt[-1] * rate))):
        u = k / rate
        thl, thr, ll, lr = (float(np.interp(u, kt, [key[j] for key in keys])) for j in range(1, 5))
        rows.append((t0 + u, thl, thr, ll + (k % 2 if sway and ll > 0 else 0), lr))
    return rows



def stand_up_beside_an_insole_zeroed_seated(rate=200.0):
    """Quiet standing at 5 deg (350 N a foot), a sit-down to 70 deg (the seat takes weight: 200 N a foot), the
    right insole reading zero from 8 s, seated; a lean forward that loads the left foot to 420 N (10-10.6 s), the
    rise to standing (10.6-11.8 s)."""
    keys = [(0.0, 5.0, 5.0, 350.0, 350.0), (3.0, 5.0, 5.0, 350.0, 350.0),  # quiet standing
            (5.5, 70.0, 70.0, 200.0, 200.0), (8.0, 70.0, 70.0, 200.0, 200.0),  # sits down, the seat takes weight
            (8.01, 70.0, 70.0, 200.0, 0.0), (10.0, 70.0, 70.0, 200.0, 0.0),  # the right insole reads zero
            (10.6, 72.0, 72.0, 420.0, 0.0),  # leans forward, the weight onto the feet
            (11.8, 5.0, 5.0, 400.0, 0.0), (14.0, 5.0, 5.0, 400.0, 0.0)]  # rises, stands
    return keyed_rows(0.0, rate, keys)



def seat_off_on_one_foot_then_thighs_on_the_seat(rate=200.0):
    """Quiet standing (350 N a foot), sitting at 70 deg (200 N a foot), the right insole reading zero from 8 s; a lean
    loads the left foot to 380 N (10-10.5 s), over half the 700 N standing load, and the thighs stay on the seat until
    11.4 s before they rise to standing (12.6 s)."""
    keys = [(0.0, 5.0, 5.0, 350.0, 350.0), (3.0, 5.0, 5.0, 350.0, 350.0), (5.5, 70.0, 70.0, 200.0, 200.0),
            (8.0, 70.0, 70.0, 200.0, 200.0), (8.01, 70.0, 70.0, 200.0, 0.0), (10.0, 70.0, 70.0, 200.0, 0.0),
            (10.5, 70.0, 70.0, 380.0, 0.0), (11.4, 70.5, 70.5, 380.0, 0.0), (12.6, 5.0, 5.0, 380.0, 0.0),
            (14.0, 5.0, 5.0, 380.0, 0.0)]
    return keyed_rows(0.0, rate, keys)


def one_foot_lifted_lean_back(rate=200.0):
    """Quiet standing (350 N a foot), sitting at 70 deg (100 N a foot), the right foot lifted off the floor and the
    left braced at 125 N (9.3 s), a lean back that a pelvis-frame encoder reads as both thighs rising 10 deg
    (11-11.8 s), back, the foot down again (15.2 s)."""
    keys = [(0.0, 5.0, 5.0, 350.0, 350.0), (3.0, 5.0, 5.0, 350.0, 350.0), (5.5, 70.0, 70.0, 100.0, 100.0),
            (9.0, 70.0, 70.0, 100.0, 100.0), (9.3, 70.0, 70.0, 125.0, 0.0), (11.0, 70.0, 70.0, 125.0, 0.0),
            (11.8, 60.0, 60.0, 125.0, 0.0), (14.0, 60.0, 60.0, 125.0, 0.0), (14.8, 70.0, 70.0, 125.0, 0.0),
            (15.2, 70.0, 70.0, 100.0, 100.0), (17.0, 70.0, 70.0, 100.0, 100.0)]
    return keyed_rows(0.0, rate, keys)


def step_to_descent_rows(rate=200.0):
    """Quiet standing at 0 / 0 deg (the standing angles), then two steps of a step-to descent: the right foot steps
    down (its thigh peaks at 24 deg and lands at 5, the left still flexed 15 deg on the upper step), the left
    follows to the same step and both stand upright for a pause (0.45 s, then 1.5 s) before the next step."""
    rows = keyed_rows(0.0, rate, [(0.0, 0.0, 0.0, 350.0, 350.0), (1.0, 0.0, 0.0, 350.0, 350.0)])
    t = 1.0
    for pause in (0.45, 1.5):
        step = [(0.0, 0.0, 0.0, 350.0, 350.0), (0.02, 0.0, 0.0, 700.0, 0.0),  # right toe-off
                (0.25, 6.0, 24.0, 700.0, 0.0), (0.42, 15.0, 5.0, 700.0, 0.0),  # right swings down, lands
                (0.45, 15.0, 5.0, 450.0, 250.0), (0.6, 17.0, 5.0, 20.0, 650.0),  # weight onto it, left toe-off
                (0.62, 17.0, 5.0, 0.0, 700.0), (0.8, 13.0, 4.0, 0.0, 700.0), (1.0, 3.0, 3.0, 0.0, 700.0),
                (1.02, 3.0, 3.0, 200.0, 500.0), (1.3, 0.0, 0.0, 350.0, 350.0),  # left lands beside, both settle
                (1.3 + pause, 0.0, 0.0, 350.0, 350.0)]
        rows += keyed_rows(t, rate, step)
        t += step[-1][0]
    return rows


def stuck_mid_stance():
    """A 200 Hz walk whose left insole sticks at the first left stance after 9 s, once it has taken the weight and
    before the right foot leaves: ``(recording, left loads with the fault, index of the first stuck sample)``."""
    import numpy as np

    from transition_detector.synth import Subject, simulate

    rec = simulate("stand:2,walk:16,stand:2", Subject(name="d", rate_hz=200.0), seed=6)
    t = rec.t_s
    left = rec.load_left_n.copy()
    hs = int(np.flatnonzero((t > 9.0) & (left >= 40.0))[0])  # a left heel strike
    i1 = int(np.flatnonzero((t > t[hs]) & (left > 300.0))[0])  # weight accepted: stuck loaded from here
    left[i1:] = left[i1]
    return rec, left, i1


def ascent_course(seed):
    """A 200 Hz walk up one flight and on: the recording the stair-ascent fault tests start from."""
    from transition_detector.synth import Subject, simulate

    return simulate("stand:2,walk:6,stairs_up:8,walk:6,stand:2", Subject(name="m", rate_hz=200.0), seed=seed)


def over_extended_ascent(seed, d_deg):
    """``ascent_course(seed)`` whose stair stances go ``d_deg`` further back: inside the stair-ascent label every
    thigh angle below its standing angle is pushed down, by up to ``d_deg`` once 5 deg below (a wearer whose
    trailing thigh extends further on the stairs: -15 deg and past at the end of some stair stances for 9)."""
    from dataclasses import replace

    import numpy as np

    from transition_detector.modes import Mode

    rec = ascent_course(seed)
    sa = rec.mode == int(Mode.STAIR_ASCENT)
    out = {}
    for leg in ("left", "right"):
        th = getattr(rec, f"thigh_{leg}_deg").copy()
        stand = float(np.median(th[:int(1.5 / (rec.t_s[1] - rec.t_s[0]))]))
        ramp = np.clip((stand - th) / 5.0, 0.0, 1.0)
        th[sa] -= d_deg * ramp[sa]
        out[f"thigh_{leg}_deg"] = th
    return replace(rec, **out)


def stuck_mid_swing_on_stairs(rec):
    """``rec`` with its right insole stuck at half its largest load from half-way up a right swing's flexion on
    the stairs to the end (a heel strike to the load while the thigh still flexes fast)."""
    import numpy as np

    from transition_detector import faults
    from transition_detector.modes import Mode

    load, th = rec.load_right_n, rec.thigh_right_deg
    stairs = np.flatnonzero(rec.mode == int(Mode.STAIR_ASCENT))
    i_to = next(i for i in range(stairs[0] + 50, stairs[-1]) if load[i - 1] >= 20.0 > load[i])  # a right toe-off
    i_pk = i_to + int(np.argmax(th[i_to:i_to + int(0.6 * 200)]))
    i0 = (i_to + i_pk) // 2
    assert th[i_pk] - th[i0] > 5.0  # the thigh still has far to flex
    return faults.stuck_insole(rec, "right", float(rec.t_s[i0]), value_n=float(np.max(load)) * 0.5)


def late_following_sit(seed, lag_s):
    """A 200 Hz walk, stop and sit whose right thigh follows the left one down onto the seat ``lag_s`` late:
    ``(recording, onset of the sit-down)``."""
    import numpy as np

    from transition_detector.modes import Mode
    from transition_detector.recording import Recording
    from transition_detector.synth import Subject, simulate

    rec = simulate("stand:2,walk:4,stand:1,sit:5,stand:2", Subject(name="s", rate_hz=200.0), seed=seed)
    t = rec.t_s
    t_sit = t[np.flatnonzero(rec.mode == int(Mode.SIT))[0]]
    th = rec.thigh_right_deg.copy()
    m = (t >= t_sit) & (t <= t_sit + 3.0)
    th[m] = np.interp(t[m] - lag_s, t, rec.thigh_right_deg)
    return Recording(t, rec.thigh_left_deg, th, rec.load_left_n, rec.load_right_n, mode=rec.mode, name="lag"), t_sit


def revive_at_landing(rec, leg):
    """``rec`` (a descent) with ``leg``'s insole reading zero from 4 s before the flight ends until that foot's
    first heel strike from 0.3 s before it, where it reads again."""
    import numpy as np

    from transition_detector import faults
    from transition_detector.modes import Mode

    t = rec.t_s
    t_walk = t[np.flatnonzero(rec.mode == int(Mode.STAIR_DESCENT))[-1] + 1]
    load = getattr(rec, f"load_{leg}_n")
    i = next(i for i in range(1, len(t)) if load[i - 1] < 40.0 <= load[i] and t[i] > t_walk - 0.3)
    return faults.zero_insole(rec, leg, t_walk - 4.0, float(t[i]))


def seated_activity(kind, seed):
    """A 200 Hz stand, 14 s sitting and stand-up (walking after it) with something a real wearer does while seated:
    ``"cross"`` (the left leg crossed over the right 3-10 s into the sitting: its thigh 20 deg higher, its foot
    off the floor), ``"lean_back"`` (both thighs 12 deg lower for 5 s, as a pelvis-frame hip encoder reads a
    wearer leaning back, the feet's loads unchanged) or ``"asym"`` (a hemiparetic wearer: 80 % of every foot load
    on the left, 20 % on the right).  The stand-up begins with 0.5 s of trunk flexion, the thighs on the seat.
    Returns ``(recording, the stand-up's label time)``."""
    import numpy as np

    from transition_detector.modes import Mode
    from transition_detector.recording import Recording
    from transition_detector.synth import Subject, simulate

    rec = simulate("stand:3,sit:14,stand:2,walk:4,stand:2", Subject(name=kind, rate_hz=200.0, rise_momentum_s=0.5),
                   seed=seed)
    t = rec.t_s
    sit = np.flatnonzero(rec.mode == int(Mode.SIT))
    t_sit, t_up = t[sit[0]] + 2.0, t[sit[-1] + 1]  # seated by then; the stand-up's label

    def bump(a, b, ramp=0.5):  # 0 -> 1 over ramp from a, 1 -> 0 over ramp to b, smooth
        x = np.clip(np.minimum(t - a, b - t) / ramp, 0.0, 1.0)
        return 0.5 - 0.5 * np.cos(np.pi * x)

    thl, thr = rec.thigh_left_deg.copy(), rec.thigh_right_deg.copy()
    ll, lr = rec.load_left_n.copy(), rec.load_right_n.copy()
    if kind == "cross":
        a, b = t_sit + 1.0, t_sit + 8.0
        thl += 20.0 * bump(a, b)
        ll[(t > a - 0.05) & (t < b - 0.2)] = 0.0  # the foot leaves the floor as the thigh begins to rise
    elif kind == "lean_back":
        m = bump(t_sit + 1.0, t_sit + 6.0)
        thl -= 12.0 * m
        thr -= 12.0 * m
    elif kind == "asym":
        total = ll + lr
        ll, lr = 0.8 * total, 0.2 * total
    else:
        raise ValueError(kind)
    return Recording(t, thl, thr, ll, lr, mode=rec.mode, name=kind), float(t_up)


def slow_sit_and_rise(fs: float = 200.0):
    """Stand 3 s (650 N), sit down slowly over 3 s (min-jerk, 5 -> 75 deg) with the seat taking the weight only in
    the last tenth and the 0.6 s after (600 -> 150 N), sit 4 s, lean 0.8 s with the thighs on the seat while the
    feet take 600 N (seat-off at its end), rise over 1.5 s and stand 2 s.  Returns the rows and the seat-off time."""
    import math

    import numpy as np

    mj = lambda x: (lambda y: 10 * y ** 3 - 15 * y ** 4 + 6 * y ** 5)(np.clip(x, 0.0, 1.0))  # noqa: E731
    dt, rows, t = 1.0 / fs, [], 0.0
    phases = [(3.0, lambda x: 5.0, lambda x: 650.0),
              (3.0, lambda x: 5.0 + 70.0 * mj(x), lambda x: 600.0 - 450.0 * mj((x - 0.9) / 0.3)),
              (0.6, lambda x: 75.0, lambda x: 150.0 + 450.0 * (1.0 - mj(0.1 / 0.3 + x * 0.6 / 0.9))),
              (4.0, lambda x: 75.0, lambda x: 150.0),
              (0.8, lambda x: 75.0 + mj(x), lambda x: 150.0 + 450.0 * mj(x) ** 1.5),
              (1.5, lambda x: 76.0 - 71.0 * mj(x), lambda x: 600.0 + 100.0 * np.sin(np.pi * x)),
              (2.0, lambda x: 5.0, lambda x: 650.0)]
    seat_off = sum(d for d, _, _ in phases[:5])
    for dur, th, load in phases:
        for k in range(int(round(dur * fs))):
            x = k / (dur * fs)
            w = 0.2 * math.sin(2 * math.pi * 0.7 * t)  # a live signal: readings never repeat exactly
            a, f = th(x), load(x)
            rows.append((t, a + w, a - w, 0.5 * f + 2.0 * w, 0.5 * f - 2.0 * w))
            t += dt
    return rows, seat_off


def slow_sit_led_by_left(lag_s: float = 0.25):
    """:func:`slow_sit_and_rise` with the right thigh following the left ``lag_s`` late through the sit-down
    (3.0-6.6 s): the rows."""
    import numpy as np

    rows, _ = slow_sit_and_rise()
    t = np.array([r[0] for r in rows])
    lagged = np.interp(t - lag_s, t, np.array([r[2] for r in rows]))
    return [(r[0], r[1], lagged[i] if 3.0 <= r[0] <= 6.6 else r[2], r[3], r[4]) for i, r in enumerate(rows)]


def shallow_trailing_knee_descent(seed=3, at_hs_deg=2.0, toe_off_deg=None):
    """A 200 Hz walk down one flight (and the times of its first descent heel strike and the trailing toe-off after
    it) whose trailing thigh, at that heel strike, stands only ``at_hs_deg`` in front of its standing angle, as on
    helper-30's stairs (a trailing knee that bends little before the foot leaves: 1.2-3.5 deg at 10 of 40 first
    descent steps), then flexes as recorded until it leaves the upper step; with ``toe_off_deg``, it leaves with
    that flexion instead (a foot leaving the floor reads a few degrees).  Returns ``(rec, t_hs, t_to)``."""
    from dataclasses import replace

    import numpy as np

    from transition_detector.modes import Mode
    from transition_detector.synth import Subject, simulate

    rec = simulate("stand:2,walk:6,stairs_down:8,walk:6,stand:2", Subject(name="d", rate_hz=200.0), seed=seed)
    t = rec.t_s
    t0 = t[np.argmax(rec.mode == int(Mode.STAIR_DESCENT))]

    def edge(load, after, rising):
        on = (load >= 40.0) if rising else (load < 20.0)
        i = np.flatnonzero(on[1:] & ~on[:-1] & (t[1:] > after))
        return int(i[0]) + 1

    hs = {leg: edge(getattr(rec, f"load_{leg}_n"), t0, True) for leg in ("left", "right")}
    lead = min(hs, key=hs.get)
    trail = "right" if lead == "left" else "left"
    i_hs = hs[lead]
    i_to = edge(getattr(rec, f"load_{trail}_n"), t[i_hs], False)
    th = getattr(rec, f"thigh_{trail}_deg").copy()
    stand = float(np.median(th[: int(1.5 * rec.rate_hz)]))
    d_hs = (th[i_hs] - stand) - at_hs_deg
    d_to = 0.0 if toe_off_deg is None else (th[i_to] - stand) - toe_off_deg
    keys_t = [t[i_hs] - 0.3, t[i_hs], t[i_to] - 0.02 if toe_off_deg is None else t[i_to], t[i_to] + 0.3]
    th -= np.interp(t, keys_t, [0.0, d_hs, 0.0 if toe_off_deg is None else d_to, 0.0], left=0.0, right=0.0)
    return replace(rec, **{f"thigh_{trail}_deg": th}), float(t[i_hs]), float(t[i_to])


def shallow_trailing_knee_beside_a_zero_insole(seed):
    """``shallow_trailing_knee_descent(seed)`` with the trailing leg's insole reading zero from 4 s on; returns
    ``(rec, t_hs, lead, trail)``: the faulted recording, its first descent heel strike, the leg whose heel strike
    fires the clean W->SD and the other one."""
    from transition_detector import Detector, Mode, faults
    from transition_detector.evaluation import replay

    rec, t_hs, _t_to = shallow_trailing_knee_descent(seed)
    lead = next(tr.leg for tr in replay(rec, Detector.from_yaml()).transitions if tr.target is Mode.STAIR_DESCENT)
    trail = "right" if lead == "left" else "left"
    return faults.zero_insole(rec, trail, float(rec.t_s[0]) + 4.0), t_hs, lead, trail


def late_contacts_beside_a_zero_insole():
    """S1000-04 (synthetic seed 1000) with its contacts read 100 ms late and the right insole reading zero from 3 s
    on (helper-34's late-contact probe, /work/scratch/review34)."""
    from itertools import islice

    from transition_detector import faults
    from transition_detector.sources import synthetic_population

    rec = next(islice(synthetic_population(12, seed=1000), 4, None))
    return faults.zero_insole(faults.shift_contacts(rec, 0.1), "right", 3.0, rec.t_s[-1])


def ascent_with_an_insole_zero(seed, leg, noise_deg):
    """A 200 Hz walk up one flight with ``noise_deg`` of encoder noise, ``leg``'s insole reading zero from 4 s on:
    the dead-insole swing-peak tests start from it."""
    from transition_detector import faults
    from transition_detector.synth import Subject, simulate

    rec = simulate("stand:2,walk:6,stairs_up:12,walk:6,stand:2", Subject(name="a", rate_hz=200.0, noise_deg=noise_deg),
                   seed=seed)
    return faults.zero_insole(rec, leg, float(rec.t_s[0]) + 4.0)


def slow_walker_descent_with_an_insole_zero(leg):
    """A slow walker (strides 1.8 times as long, 1 deg of encoder noise, 100 Hz) down one flight, ``leg``'s insole
    reading zero from 4 s on (its labels as recorded)."""
    from transition_detector import faults
    from transition_detector.synth import Subject, simulate

    rec = simulate("stand:2,walk:6,stairs_down:10,walk:6,stand:2",
                   Subject(name="a", rate_hz=100.0, noise_deg=1.0, cadence_scale=1.8), seed=4)
    return faults.zero_insole(rec, leg, float(rec.t_s[0]) + 4.0)


HELPER37_COURSE = ("stand:1.5,walk:6,stairs_up:5,walk:4,stand:1,walk:4,walk_fast:5,stairs_up:5,walk:3,stand:1,"
                   "walk:3,walk_fast:7,stairs_up:4,walk:3,stairs_down:4,walk:3,stand:1.5")


def large_brisk_climber():
    """helper-37's S3737-16 (/work/scratch/probe37, scenario "bigrom"): a wearer with the range of motion x 1.31 and a
    cadence scale of 0.73, whose fast level swings before two of the three flights peak over the W->SA cut while
    the stance thigh goes back fast (labels as simulated; W->SA labels at 3.88, 13.12 and 22.27 s)."""
    from dataclasses import replace

    from transition_detector import synth

    subj = replace(synth.population(30, 3737)[16], rom_scale=1.3100652864193467, stair_peak_deg=48.12881969192775,
                   cadence_scale=0.7349441687680734)
    return synth.simulate(HELPER37_COURSE, subj, seed=1331304204, name="S3737-16")


def fast_climber_with_a_low_first_stair_swing():
    """helper-37's S3737-13 (/work/scratch/probe37): a wearer with the range of motion x 1.23 and a cadence scale of
    0.84 (brisk), whose first stair swing of each flight peaks 3-8 deg lower than the rest, at or just under the
    W->SA cut: W->SA falls to the second stair swing, whose stance thigh lifts the body off the first stair going
    back at 141 deg/s (labels as simulated; the flights' W->SA labels at 4.255, 14.58 and 24.825 s)."""
    from dataclasses import replace

    import numpy as np

    from transition_detector import synth

    first = synth._stair_first

    def lower(p, level):
        q = first(p, level)
        d = float(np.random.default_rng(int(abs(p.peak) * 1e6) % 2**31).uniform(3.0, 8.0))
        return replace(q, peak=q.peak - d, hs=q.hs - d)

    subj = replace(synth.population(30, 3737)[13], rom_scale=1.2254900869332341, stair_peak_deg=48.10709336564742,
                   cadence_scale=0.8368792617481294)
    synth._stair_first = lower
    try:
        return synth.simulate(HELPER37_COURSE, subj, seed=802461349, name="S3737-13")
    finally:
        synth._stair_first = first
