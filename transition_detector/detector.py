"""Online gait events and the four-state transition machine.

One :class:`Detector` per wearer.  Feed it one sample at a time with
:meth:`Detector.update`; it returns a :class:`~transition_detector.Transition`
on the sample that causes one, else ``None``.  It never reads a clock: time is
the sample stamp, so a replay reproduces a live run exactly.

Per leg (:class:`_Leg`), from the thigh angle and that foot's load:

* the angle is low-passed (first order, time constant ``velocity_tau_s``) and
  differentiated, and the derivative low-passed again with the same time
  constant: the velocity lags the true one by about ``2 * velocity_tau_s``;
* contact has hysteresis (``contact_on_n`` / ``contact_off_n``) and minimum
  stance and swing times, so sensor noise cannot make a second heel strike;
* **MHF** is the first flexion peak of a swing: the velocity must first exceed
  ``mhf_min_velocity_dps`` and then fall to zero or below; the feature is the
  largest filtered angle of that swing.  If the thigh is still flexing at heel
  strike (a contact seen early, or a load that jumps mid-swing on a faulty
  insole) the peak is still the MHF: it is read in the stance that follows;
  with the insole dead, a swing's flexion is counted from the lowest angle of
  the extension before it;
* **HS** is the foot load rising through ``contact_on_n`` after a swing, on two
  samples in a row or on one at twice it (a lone noisy sample is no contact);
* **CROSS** is the filtered angle crossing ``sit_boundary_deg`` (Schmitt
  trigger of ``sit_hysteresis_deg``), counted only while both feet are in
  contact, and both for at least ``sit_min_double_support_s``, so walking
  swings and double supports cannot trigger it; in walk, both thighs rising
  ``sit_onset_deg`` above their learnt standing angles under the same gates
  (and both flexing) is a sit-down's CROSS too, before the boundary;
* with ``standing_reference`` on, each thigh's quiet-standing angle is learnt
  online and ICF-1 is the peak flexion above it, which removes joint-zero
  (homing) offsets of the orthosis.

The machine runs in each state only that state's classifiers, each at its own
event, on either leg (left is checked first when both legs have an event on
the same sample).
"""

from __future__ import annotations

import math
from bisect import insort
from os import PathLike
from typing import Callable

from .classifiers import make_decider
from .config import DetectorConfig, EventConfig, load_config, nearest_end
from .errors import ConfigError
from .modes import FEATURES_AT, TRANSITIONS, EventKind, Mode, Transition

__all__ = ["Detector", "REJECT_REASONS", "FAULTS"]

_MHF = int(EventKind.MHF)
_HS = int(EventKind.HS)
_CROSS = int(EventKind.CROSS)
_INF = math.inf
_STAIRS = (Mode.STAIR_ASCENT, Mode.STAIR_DESCENT)

#: A heel strike is a load at or over contact_on_n on two samples in a row, or on one at this many times it: with
#: 15-20 N of noise a lone swing sample over 40 N set contact (synthetic seed 1000, 20 subjects: 15 / 28 false); a
#: contact switch or a steep load (0 -> 360 N) is taken on its first sample, as before
_CONTACT_CLEAR = 2.0
#: ... and the insole's own swing noise sets a higher bar: its swing readings' mean plus this many times their mean
#: absolute deviation (each deviation taken up to _CONTACT_CLEAR x contact_on_n), both low-passed over the swings
#: with _SWING_NOISE_TAU_S.  A quiet insole (a contact switch, the synthetic and Camargo loads) keeps contact_on_n;
#: with 30 N of white noise (sd; negative readings read as 0 N) two swing samples in a row reached 40 N often enough
#: to set contact mid-swing (20 synthetic subjects: 26 false, 30 missed); the bar is then 105 N (median; 95th
#: percentile 167 N)
_SWING_NOISE_K = 6.0
_SWING_NOISE_TAU_S = 0.1
_RISE = 8  # internal: the thigh left the learnt seated angle (becomes a CROSS after gating)
_SINK = 32  # internal: the thigh flexed sit_onset_deg above its standing angle (a sit-down's CROSS after gating)
# at a sit-down's onset (one thigh sit_onset_deg above standing) the other thigh has flexed this fraction of it
# (helper-32's sit-downs: one thigh 0.1-0.4 s ahead; waiting for both at 15 deg left 6 of 64 slow ones past 1.5 s)
_SINK_OTHER_FRAC = 0.5
_SINK_LOAD_FRAC = 0.2  # ... with both feet carrying this fraction of the standing load (sitting down: 0.4-0.6 each)
_TO = 16  # internal: toe-off (the foot's load fell below contact_off_n after a stance)
#: A stamp this far before the previous one is a clock step (``clock_jump``), not a late sample
#: (``time_not_increasing``); fixed, so that bridging longer gaps (``max_gap_s``) leaves it alone.
CLOCK_BACK_S = 0.1
_GAIT_STRIDE_DEG = 10.0  # a stride (stance extension to swing flexion) this large is gait, not a foot shuffle
_MHF_MIN_RISE_DEG = 5.0  # a swing's flexion peak stands this far above the stance's lowest angle (a swing: 15-60)
#: in an ascent while the other foot's heel strikes go unseen, a stance thigh this far behind the level step's cut
#: (at ``level_contra_ascent_deg - 4``, unscaled) walks on the level: a stair stance keeps the trailing thigh near
#: vertical
_STANCE_MIN_MARGIN_DEG = 4.0
#: ... and in the double support after the other foot's seen landing, while that thigh still goes back this fast: on
#: the level it passes the cut mid-extension (-24 to -124 deg/s where a contact seen early hid it from the level step,
#: independent generator), on a stair near its turning point (-13 to -51 deg/s where an over-extended stair stance
#: reached the cut; helper probe, /work/scratch/probe24)
_DS_BACK_DPS = 60.0
#: at a sit crossing neither thigh moves faster than this many times the other's speed plus the slack (every
#: sit-down and stand-up crossing of the synthetic and independent generators, faults or none: at most 2 deg/s
#: over 4 times; a swing beside a dead insole: 206 against 12 deg/s).  On the 50 ms velocities: 573 sit-down
#: events beside a dead insole (helper-32's sit/stand, synthetic seed 1000, helper-30's stairs; zero and stuck
#: insoles) at most 4 deg/s *under* 4 times, where the 10 ms velocity of a noisy encoder put 14 of them over the slack
#: (/work/scratch/s31/crossprobe.py)
_SIT_SPEED_RATIO = 4.0
#: quiet standing ends a stair mode only with neither thigh more than this far from where it stood when the
#: stillness (or the last such drift) began: a standing thigh sways a degree or two; a slow walker's swing under the
#: quiet speed travels 10-15 deg in standing_hold_s
_QUIET_DRIFT_DEG = 5.0
_SIT_SPEED_SLACK_DPS = 60.0
_FLIGHT_LEAD_S = 0.1  # the other foot left this much before this one: not both leaving together (a hop)
#: walking, each foot swings while the other stands: an insole that read loaded all through a stance of the other
#: foot (heel strike to toe-off, at most this long: a stance, not a standing) in which that thigh extended
#: ``_GAIT_STRIDE_DEG`` (a stance carries the body over the foot; a sit-down after a stop flexes both thighs, and a
#: foot shifted then had named the other insole: helper-33) while its own thigh flexed as a swing does
#: (``_GAIT_STRIDE_DEG`` above its lowest angle, and as far in front of its standing angle: a trailing thigh that
#: comes up to standing beside a stopping step, its foot loaded, rises 13 deg) never shows its foot leaving.  It is
#: preloaded (pressed in the shoe, or its zero taken too low, by more than contact_off_n): named ``preloaded`` and
#: read as dead (its swings from the thigh) until it reads below contact_off_n again, or a restart
_PRELOAD_STANCE_S = 2.5
#: W->SA at a swing's flexion peak less than this far above the cut needs the other thigh to go back no faster than
#: ``_SA_STANCE_BACK_DPS`` (the 50 ms velocity): a stance thigh turns at about the body's forward speed over the leg's
#: length.  At the first stair swing's peak the wearer has slowed for the step, and the stance thigh went back at
#: 19-90 deg/s (every W->SA candidate of synthetic seeds 1000 / 5000, misaligned seed 1000 and helper-30's out20 /
#: out40; at most 110 over helper-37's 1 410 synthetic stair entries made brisker, larger and at 1 kHz); a fast level
#: swing that peaks over the cut (Camargo fast trials with the range of motion x 1.15-1.3: ICF-1
#: 41.6-47.2) has it going back at 165-250 deg/s (/work/scratch/s32/mhfhs.py).  Stair swings that peak higher keep the
#: paper's rule alone (the band is where fast level swings reach: none of those peaked 8 deg over the cut).  Only a
#: stance on the level is judged so: that thigh at least ``_SA_LEVEL_STANCE_DEG`` behind standing (fast level
#: walking: 4.6-25 deg behind).  A stance on the first stair, lifting the body at a second stair swing when the
#: first was missed, goes back at up to 168 deg/s but stands 2-9 deg in front (helper-37's stairs, /work/scratch/
#: probe37; /work/scratch/s32/lvl.py)
_SA_FAST_BAND_DEG = 8.0
_SA_STANCE_BACK_DPS = 120.0
_SA_LEVEL_STANCE_DEG = -1.0
#: a held W->SD whose trailing thigh stood under the contra_hs gate, its insole dead: that thigh flexes no faster than
#: this (50 ms velocity) at the heel strike.  On the upper step it flexes as the knee bends, 19-41 deg/s at the 12
#: such first descent steps of helper-30's stairs with an insole fault; a level heel strike read 100-150 ms late
#: finds it already swinging, 130-200 deg/s at 11 of the 15 false ones of helper-34's probe (/work/scratch/s32/
#: flexdead.py); times the adaptation scale, as _DEAD_SWING_DPS
_FLEXED_DEAD_DPS = 80.0
_SD_EXIT_CONTRA_DEG = 0.0  # in descent, a trailing thigh at or behind standing is off the stairs: the paper's exit judges
# a dead insole's toe-off, from its thigh: flexed this far above its angle at the other foot's heel strike (the
# trailing leg leaving the upper step: 2.6-27 deg within 0.6 s; the stance leg after a stopping step: 0.0-0.1)
_DEAD_TO_RISE_DEG = 2.0
_DEAD_LEAD_TO_DEG = 10.0  # a trailing foot leaving a stair: its thigh this far flexed (level toe-offs: 7.9 at most)
# ... after a stance whose thigh went back no further than this behind standing (a trailing stance on the upper step:
# -9.8 deg at the lowest, synthetic and helper-30's stairs; a level stance goes back 15-25 deg)
_DEAD_LEAD_STANCE_MIN_DEG = -10.0
# ... within this long of the dead thigh's extension from that peak (the leading leg lowered onto the lower step; the
# trailing toe-off comes 0.22-0.51 s later, synthetic and helper-30's stairs, plus any hesitation on that first step:
# helper-35 paused 0.7-1.3 s; a wearer who stopped, stood 2.3 s and stepped off again read the closing step's peak
# 2.55 s old: Camargo cw_normal, contacts 50 ms late)
_DEAD_LEAD_RECENT_S = 2.0
# in walk, a dead insole's thigh flexing faster than this at the other foot's heel strike (its velocity low-passed over
# _STILL_TAU_S, a sustained swing) is swinging, not standing on the upper step: no support there (a first descent
# step's trailing thigh: 99 deg/s at most, synthetic seed 1000 and helper-30's stairs; a level swing read at a late or
# kinematic heel strike of fast Camargo walking: 228-293 with contacts within 50 ms; the synthetic step-off's
# trailing-thigh kink, 15 deg in 50 ms and back, 63-180, so read late, not a false transition: helper-35)
_DEAD_SWING_DPS = 200.0
# ... and so is that thigh's rise while its insole has not moved for this long (an insole that sticks while the W->SD
# waits is not named yet; a live foot's load moves all through a stance, and a contact switch's toe-off comes anyway)
_STILL_LOAD_S = 0.1
# a loaded insole that does not move while its thigh swings is stuck after this long (a loaded foot cannot swing; an
# unloaded insole reads a constant 0 through every swing, so a zero one needs fault_window_s, longer than a swing)
_LOADED_FAULT_S = 0.4
# seat-off: the feet carry the wearer's standing load again.  Only for a wearer whose insoles showed the seat taking
# weight (seated load below _SEATED_LOAD_FRAC of the standing load; feet that read the same seated as standing, a
# contact switch or a kinematic contact, leave the thigh's rise to decide).  The feet reach the body weight at seat-off;
# a seated forward reach loaded them to 75 % of the standing load (helper-32's sit_029), and 0.8 read that reach with
# one insole preloaded by 30 N as a stand-up
_SEAT_OFF_FRAC = 0.85
# before any standing is seen (a wearer who starts seated): the feet carry this multiple of their seated load (seated
# feet carry 15-30 % of the body weight, so 3.5x is 50-105 %: near seat-off, above a seated shift of the feet)
_SEAT_OFF_RATIO = 3.5
# ... or this multiple with both thighs this far below their seated angles and extending: feet that carry 30 % of the
# body seated cannot reach 3.5x (105 %), and the thigh's rise then decided, up to 0.9-1.0 s after the rise began
# (helper probe, seated starts); the thighs leaving the seat with the feet loaded is the rise itself
_SEAT_OFF_LEAVING_RATIO = 2.5
_SEAT_OFF_LEAVING_DEG = 2.0
_SEAT_OFF_MIN_ON = 5.0  # ... and never below this many contact_on_n (feet resting lightly, then placed, are no rise)
# ... each foot this many times its own seated load at least (an insole stuck high under a seated wearer is not it;
# "each foot 0.3 x the cut" refused a wearer rising with 75-80 % of the weight on one leg: helper probe, 0.9-1.0 s late)
_SEAT_OFF_OWN = 1.5
# ... or, with the other insole reading nothing (dead, under contact_off_n, or unmoved by fault_load_tol_n for
# _SEAT_OFF_STILL_S: stuck), one foot alone this fraction of the standing load (seated reaches: 43 % at most,
# helper-32's sit/stand; rising, each foot takes about half, and the foot carrying more reaches it)
_SEAT_OFF_ONE_FOOT_FRAC = 0.5
_SEAT_OFF_STILL_S = 1.0  # (a live seated foot's load moves by fault_load_tol_n within a second; a contact switch's
# does not, but then this foot's does not either: _SEAT_OFF_MOVING_S)
_SEAT_OFF_MOVING_S = 0.5  # ... that foot's load moved by fault_load_tol_n within this long (a rising foot loads on)
_SEAT_BAND_LO, _SEAT_BAND_HI = 0.75, 1.25  # the seated load is learnt from loads within this band of it
_SEATED_LOAD_FRAC = 0.6
# the thigh's rise off the seat is a stand-up only with the feet carrying this many times the seated load (where the
# seat took weight, both insoles live): a pelvis-frame encoder reads leaning back 12 deg as the thighs leaving the seat
# with the feet unloaded (105 against 100 N seated); a failed attempt's feet carry 2.4x (helper probe)
_RISE_LOAD_RATIO = 1.2
# ... or, with the other insole reading its foot off the floor, this foot alone this fraction of the standing load
# (seated feet carry 15-30 % of the body together; one foot of a wearer rising carries about half)
_RISE_ONE_FOOT_FRAC = 0.35
# in walk, both thighs seated and still, the feet under this many times the seated load: sitting (a squat, feet
# carrying the body, is not)
_SIT_LOAD_RATIO = 1.5
# on stairs, both feet loaded and both thighs still within _STAIR_STOP_BAND_DEG of their standing angles for
# _STAIR_STOP_S is standing on the level (a bottom or top stop): on a flight the feet stand on different steps, one
# thigh flexed, and double support lasts 0.1-0.2 s (measured: such a posture holds at most 52 ms inside a stair label,
# synthetic and independent generator; a stop reaches it 0.4-0.8 s before standing_hold_s of quiet standing would end)
_STAIR_STOP_S = 0.2
_STAIR_STOP_BAND_DEG = 8.0
# ... moving no faster than this many times standing_quiet_dps (a settling stance's velocity noise crosses the
# quiet speed for a sample or two: the stop at the bottom of indep_s00 restarted its 0.2 s four times and ended the
# descent 1.6 s after the label.  2x: four of helper-20's step-to sets 265 -> 281 false, 1.5x: 273; the first
# pause of a step-to wearer, before the guard below knows them, reads as a stop more often)
_STAIR_STOP_V_RATIO = 1.5
# stillness (quiet standing, seated) is judged on the thigh velocity low-passed once more with this time constant:
# white encoder noise of 1 deg at 100-200 Hz gives the control-rate velocity a 26 deg/s standard deviation, so the
# 30 deg/s test was never met for 0.5 s and a noisy wearer's standing and seated angles were never learnt (helper
# probe's independent recordings, 0.6-1 deg noise: 13 of 20 subjects kept the 5 deg default).  0.05 s leaves 6 deg/s
# (1 deg at 100 Hz) and lags a movement's onset by 0.05 s (0.1 s learnt a sit-down's first 8 deg as standing)
_STILL_TAU_S = 0.05
# ... but a wearer who climbs step-to (both feet on each step, a pause between) stands so on every step: a stair mode
# that resumes within _STEP_TO_S of a stop by standing shows it, and from then on (until reset) only quiet standing
# for _STEP_TO_HOLD_S ends a stair mode for this wearer (helper probe, step-to stairs with 0.1-0.8 s pauses: the stop
# alone made 118 -> 349 false transitions, one pair per step; quiet standing alone, 0.5 s, made a pair per pause of
# 0.6 s or more).  The cost: such a wearer's stop at the top or bottom is seen 1.5 s after they come to rest
_STEP_TO_S = 2.0
_STEP_TO_HOLD_S = 1.5
_STANDING_SPLIT_DEG = 10.0  # standing, the thighs are within this of each other (on a stair they are 25-35 apart)
_KIND_NAME = {_MHF: "MHF", _HS: "HS", _CROSS: "sit crossing"}
_SCALED = ("icf1", "icf2")  # features the per-wearer adaptation scales
_ADAPT_KEEP = 256
# the walking-side guard (the wearer's own level steps kept clear of each cut) reads a 95th percentile of at least
# this many steps
_ADAPT_Q95_MIN = 10
# from this fraction of adapt_min_strides (and that guard's sample) ICF-1 and ICF-2 alone are read at the scale
# learnt so far; every other angle waits for adapt_min_strides.  A misaligned wearer's first flight came before the
# 20 strides (seed 1000 / 5000, no warm-up: W->SA 87.5 / 77.5 %), and scaling everything at 10 made a slow walker's
# mid-flight trailing thigh (-9.5 deg, scale 0.80) a level step: SA->W on helper-30's ind4_s1_09
_ADAPT_EARLY_FRAC = 0.5
_SPIKE_PERSIST_S = 0.05
# a sample this many times the usual interval after the last is a dropout: one missing sample doubles it (at 3x, a
# 10 ms gap at 100-200 Hz went unnamed: helper probe; jittered clocks, +-30 %, stay under 1.3x)
_DROPOUT_RATIO = 1.5
_FROZEN_S = 0.1  # all four channels repeating exactly this long after they moved: readings held, not a standing
_HELD_LOAD_N = 5.0  # a load that changed by this much in one sample was not standing still (an insole's count: ~1 N)
# within a spike, a sample ends it when each thigh is back where it was heading (last accepted angle + velocity x
# elapsed) to within one sample at max_thigh_rate_dps + _SPIKE_NOISE_DEG + _SPIKE_ACC_DPS2 x (2 velocity_tau_s x e +
# e^2 / 2): the filtered velocity's lag and the thigh's acceleration over the elapsed e.  Measured prediction error on
# clean data (synthetic at 100 Hz and 1 kHz, Camargo at 200 Hz, up to 60 ms): at least 1.7 deg inside it; a +-40 deg
# spike stays outside it for 50 ms at 100 Hz and above, so a spike of several samples cannot be taken as motion
_SPIKE_ACC_DPS2 = 1.0e4
_SPIKE_NOISE_DEG = 2.0
#: a jump counts as a spike only past max_thigh_rate_dps x dt plus this many times the encoder's own noise: the mean
#: absolute error of predicting each sample from the last one and the velocity (each error taken up to
#: _SPIKE_NOISE_DEG), low-passed with _ENC_NOISE_TAU_S.  With white noise of 0.5 deg at 1 kHz a sample moved more
#: than 1.5 deg (1500 deg/s x 1 ms) from the last one 6 % of the time: dropped as spikes, and encoder_<leg>_spike
#: named about 30 times a second on a healthy encoder (the demo course: 2 868 samples in 50 s)
_SPIKE_NOISE_K = 6.0
_ENC_NOISE_TAU_S = 0.5
_LEVEL_CONTRA_DEG = -6.0  # adaptation learns from steps whose other thigh trails at least this far behind

#: Reasons a sample is rejected, the keys of :attr:`Detector.rejected`.
REJECT_REASONS = ("not_finite", "not_numeric", "angle_range", "time_not_increasing", "time_jump", "spike",
                  "zero_filled")

#: Sensor faults counted in :attr:`Detector.fault_counts` (the stuck and zero insole faults are
#: reported per leg in :attr:`Detector.active_faults`).  ``insole_<leg>_negative`` counts the samples whose load
#: read below ``-load_negative_tolerance_n``: an insole whose zero sits too high, read as 0 N, not dropped.
FAULTS = ("encoder_left_spike", "encoder_right_spike", "dropout", "clock_jump", "insole_left_negative",
          "insole_right_negative")

EventSink = Callable[[float, str, EventKind, float, dict], None]


class _Leg:
    """Event detection for one thigh and foot; all state is private."""

    __slots__ = (
        "name", "tf", "v", "vs", "contact", "t_change", "t_swing", "fast", "mhf_done", "smax",
        "theta_mhf", "theta_hs", "contra_hs", "up_armed", "down_armed", "ref", "seat", "rise_armed",
        "raw", "anchor", "t_anchor", "thmin", "thmax", "smin", "sstart", "rom", "dead", "theta_to", "t_hs", "t_flag", "t_revive",
        "_on", "_off", "_min_swing", "_min_stance", "_vmin", "_b", "_h", "_rise", "_tol", "stance_moved", "lmax",
        "seat_load", "seat_own", "load", "sink_armed", "_onset", "was_on", "sw_lo", "sw_hi", "sw_lift", "sw_t0", "preload", "nm", "nd", "en",
    )

    def __init__(self, name: str, cfg) -> None:
        self.name = name
        self._on = cfg.contact_on_n
        self._off = cfg.contact_off_n
        self._min_swing = cfg.min_swing_s
        self._min_stance = cfg.min_stance_s
        self._vmin = cfg.mhf_min_velocity_dps
        self._b = cfg.sit_boundary_deg
        self._h = cfg.sit_hysteresis_deg
        self._rise = cfg.stand_rise_deg
        self._onset = cfg.sit_onset_deg
        self._tol = cfg.fault_load_tol_n
        self.ref = cfg.standing_default_deg if cfg.standing_reference else 0.0
        self.seat = math.nan
        self.seat_load = math.nan  # this foot's load seated still (learnt each sitting), N
        self.seat_own = math.nan  # ... learnt with the other insole dead (seat_load is not, nor the feet's), N
        self.load = 0.0  # this foot's load at the last sample, N
        self.nm = self.nd = 0.0  # this insole's swing readings: their mean and mean absolute deviation, N
        self.en = 0.0  # this encoder's noise: the mean absolute error of predicting a sample from the last, deg
        self.restart(0.0, 0.0, 0.0)

    def restart(self, t: float, theta: float, load: float) -> None:
        """Forget the past: filters start at this sample, no event pending."""
        self.tf = theta
        self.v = 0.0
        self.vs = 0.0  # the velocity low-passed with _STILL_TAU_S: what stillness is judged on, deg/s
        self.raw = theta
        self.contact = load >= self._on
        self.was_on = self.contact  # the last sample's load read at or over contact_on_n
        self.t_change = t
        self.t_swing = -math.inf if self.contact else t
        self.fast = False
        self.mhf_done = True  # a swing already under way when we start has no usable MHF
        self.smax = theta
        self.smin = theta
        self.sstart = theta  # where this swing's flexion began: its toe-off angle, or lower if it extended on
        self.rom = math.nan
        self.theta_mhf = math.nan
        self.theta_hs = math.nan
        self.contra_hs = math.nan
        self.up_armed = theta < self._b - self._h
        self.down_armed = theta > self._b + self._h
        self.rise_armed = False
        self.sink_armed = False  # armed once the thigh stands below half sit_onset_deg above its standing angle
        self.anchor = load
        self.t_anchor = t
        self.stance_moved = False  # this stance's load moved between two loaded readings (no contact switch's)
        self.lmax = load  # the largest load read since the restart (an insole that saturates reads its ceiling)
        self.thmin = theta
        self.thmax = 0.0
        self.dead = False  # the insole is stuck or zero: events from the thigh alone
        self.theta_to = math.nan  # thigh angle at the last toe-off
        self.t_hs = t  # when the stance that the last toe-off ended began
        self.t_flag = -math.inf  # when the gait itself showed this insole dead (no flight phase in walking)
        self.t_revive = -math.inf  # when the insole last read again (a heel strike at that moment was not seen)
        self.preload = False  # named preloaded: its load never fell below contact_off_n while its thigh swung
        self.sw_lo = self.sw_hi = theta  # this thigh's lowest and highest angle since the other foot's heel strike
        self.sw_lift = 0.0  # ... and its largest flexion above that lowest angle
        self.sw_t0 = -math.inf  # ... that heel strike's time

    def die(self) -> None:
        """The insole is named stuck or zero: from now on the thigh alone gives this leg's swings, the next one
        looked for from this sample (named just after a stance, a swing that had already begun flexing would
        otherwise wait for the extension after its peak, and its MHF was lost)."""
        self.dead = True
        self.mhf_done = False
        self.fast = False
        self.smax = self.sstart = self.tf

    def unseen_since(self, t: float) -> bool:
        """Whether this foot's heel strikes may have gone unseen since ``t``: its insole is dead, or read again
        after ``t`` (``revive`` gives no heel strike)."""
        return self.dead or self.t_revive > t

    def revive(self, t: float, load: float) -> None:
        """The insole reads again: take its contact from the load now, without an event (a fault
        that ends mid-stance is not a heel strike; its swing's MHF is not this stance's).  A foot that
        comes back loaded keeps the "may be loaded" of its dead insole as a stance of unknown start (a
        sit-down under way keeps its double support)."""
        self.dead = False
        self.t_revive = t
        self.contact = load >= self._on
        self.t_change = -math.inf if self.contact else t
        self.stance_moved = False
        self.mhf_done = True
        self.fast = False
        self.theta_mhf = math.nan
        self.theta_to = math.nan  # its last toe-off was before the fault
        self.smax = self.smin = self.tf

    def learn_noise(self, theta: float, dt: float, ae: float) -> None:
        """The encoder's noise (``en``): this reading's error against the last one and the velocity, taken up to
        ``_SPIKE_NOISE_DEG``, low-passed with coefficient ``ae`` (before :meth:`step` takes the reading)."""
        e = theta - self.raw - self.v * dt
        e = e if e >= 0.0 else -e
        self.en += ae * ((e if e < _SPIKE_NOISE_DEG else _SPIKE_NOISE_DEG) - self.en)

    def step(self, t: float, theta: float, load: float, a: float, inv_dt: float, an: float) -> int:
        """Advance one sample; returns a bit mask of :class:`EventKind` (and ``_RISE``).  ``a``: the angle filter's
        coefficient, ``an`` the swing-noise estimate's."""
        tf_old = self.tf
        tf = tf_old + a * (theta - tf_old)
        v = self.v + a * ((tf - tf_old) * inv_dt - self.v)
        self.tf = tf
        self.v = v
        self.raw = theta
        self.load = load
        ev = 0
        over = load >= self._on
        if self.dead:
            ev = self._dead_step(t, tf, v)
        elif self.contact:
            if tf < self.smin:
                self.smin = tf
            if self.fast and not self.mhf_done:  # the foot landed with the thigh still flexing: its peak is the MHF
                if tf > self.smax:
                    self.smax = tf
                if v <= 0.0:
                    ev = _MHF
                    self.mhf_done = True
                    self.theta_mhf = self.smax
            if load < self._off and t - self.t_change >= self._min_stance:
                ev |= self._toe_off(t, tf)
        else:
            if tf > self.smax:
                self.smax = tf
            elif v < 0.0 and not self.fast:  # still extending: the swing's flexion (and its MHF) has not begun
                self.smax = self.sstart = tf
            if not self.mhf_done:
                if v > self._vmin:
                    self.fast = True
                elif v <= 0.0 and self.fast:
                    if self.smax - self.smin >= _MHF_MIN_RISE_DEG:
                        ev = _MHF
                        self.mhf_done = True
                        self.theta_mhf = self.smax
                    else:  # a wobble just after toe-off, not the swing's flexion peak: wait for that
                        self.fast = False
            on = self.nm + _SWING_NOISE_K * self.nd
            if on < self._on:
                on = self._on
            over = load >= on
            if over and (self.was_on or load >= _CONTACT_CLEAR * on):  # (one noisy sample is none)
                if t - self.t_change >= self._min_swing:
                    ev |= _HS
                    self.theta_hs = tf
                    self.rom = self.smax - self.smin  # this stride: stance extension to swing flexion
                    self.smin = tf
                # (too short for a swing: no heel strike; a flexion under way still gives its peak as the MHF)
                self.contact = True
                self.t_change = t
                self.stance_moved = False
            elif not over and (self.vs > self._vmin or self.vs < -self._vmin):
                # a swing sample under the bar, the thigh moving as a swing does: the insole's noise (a foot
                # resting on the floor unseen, seated or standing, is not, and could only raise the bar over its
                # own load; every reading counts at most _CONTACT_CLEAR x contact_on_n, so such a load makes the
                # bar fall to that)
                cap = _CONTACT_CLEAR * self._on
                d = (load if load < cap else cap) - self.nm
                self.nm += an * d
                self.nd += an * ((d if d >= 0.0 else -d) - self.nd)
        self.was_on = over
        if tf < self.sw_lo:
            self.sw_lo = tf
        elif tf - self.sw_lo > self.sw_lift:
            self.sw_lift = tf - self.sw_lo
        if tf > self.sw_hi:
            self.sw_hi = tf
        if load < self._off:
            self.preload = False  # it reads a foot off the ground again
        return ev | self._crossings(t, tf, theta, load)

    def _dead_step(self, t: float, tf: float, v: float) -> int:
        """No usable load: the MHF from the thigh alone (a new swing once it extends again), no HS.  As with a
        live insole, the peak must stand ``_MHF_MIN_RISE_DEG`` above the lowest angle before the flexion (``sstart``,
        where this swing began; with no stance seen, the swing's start is all there is to measure from): encoder
        noise of 0.3 deg at the turn from stance to swing gave a "peak" at the swing's first sample (ICF-1 -0.3 deg
        in an ascent: SA->W mid-flight, then W->SA at the next swing; helper probe's independent stairs, an insole
        dead: 21-23 false in 20 recordings)."""
        if not self.mhf_done:
            if tf > self.smax or (v < 0.0 and not self.fast):  # follow the extension down to the swing's start
                self.smax = tf
            if not self.fast and tf < self.sstart:
                self.sstart = tf
            if v > self._vmin:
                self.fast = True
            elif v <= 0.0 and self.fast and self.vs <= 0.0:  # (the slow velocity too: one noisy sample is no peak)
                if self.smax - self.sstart < _MHF_MIN_RISE_DEG:
                    self.fast = False  # a wobble as the swing begins, not its peak: wait for that
                    return 0
                self.mhf_done = True
                self.theta_mhf = self.smax
                return _MHF
        elif v < -self._vmin:
            self.mhf_done = False
            self.fast = False
            self.smax = self.sstart = tf
            self.t_swing = t
        return 0

    def _toe_off(self, t: float, tf: float) -> int:
        """The foot leaves the ground: a swing begins."""
        self.contact = False
        self.t_hs = self.t_change
        self.t_change = t
        self.t_swing = t
        self.fast = False
        self.mhf_done = False
        self.smax = self.sstart = tf
        self.theta_mhf = math.nan
        self.theta_to = tf
        return _TO

    def _crossings(self, t: float, tf: float, theta: float, load: float) -> int:
        """The sit-boundary and stand-up crossings (gated by the caller); the insole liveness check."""
        ev = 0
        # sit boundary, Schmitt trigger
        b = self._b
        if self.up_armed:
            if tf >= b:
                self.up_armed = False
                ev |= _CROSS
        elif tf < b - self._h:
            self.up_armed = True
            self.seat = math.nan  # upright again: the next seat is learnt anew
            self.rise_armed = False
        if self.down_armed:
            if tf <= b:
                self.down_armed = False
                ev |= _CROSS
        elif tf > b + self._h:
            self.down_armed = True
        # standing up: the thigh leaves the learnt seated angle
        if self.rise_armed:
            if tf <= self.seat - self._rise:
                self.rise_armed = False
                ev |= _RISE
        elif tf >= self.seat - 0.5 * self._rise:  # False while the seat is unknown (NaN)
            self.rise_armed = self._rise > 0.0
        # sitting down: the thigh flexes sit_onset_deg above its standing angle
        if self.sink_armed:
            if tf >= self.ref + self._onset:
                self.sink_armed = False
                ev |= _SINK
        elif tf <= self.ref + 0.5 * self._onset:
            self.sink_armed = self._onset > 0.0
        # insole liveness: the load must move while the thigh swings
        # (a swing flexes the thigh from its lowest point; a stance only extends it)
        # (an unloaded insole lives by a contact, so noise in swing or on a dead line is not life; a loaded one by a
        # change of fault_load_tol_n: a sit-down moves loaded feet by only ~10 %, so no wider band is safe)
        anchor = self.anchor
        if load > self.lmax:
            self.lmax = load
        if anchor < self._on:
            moved = load >= self._on
            if load < anchor:
                self.anchor = load  # the lowest unloaded reading names the fault (zero or stuck), not its start
        else:
            moved = load - anchor > self._tol or anchor - load > self._tol
            if moved and load >= self._on:
                self.stance_moved = True
        if moved:
            self.anchor = load
            self.t_anchor = t
            self.thmin = theta
            self.thmax = 0.0  # the largest flexion from the lowest angle since the anchor
        elif theta < self.thmin:
            self.thmin = theta
        elif theta - self.thmin > self.thmax:
            self.thmax = theta - self.thmin
        return ev


class Detector:
    """Thigh-angle ICF transition detector (Cheng et al. 2021; Orhan et al.).

    Args:
        config: a validated :class:`DetectorConfig`.
        backend: ``"threshold"`` (deployed comparisons) or ``"model"`` (the
            trained scikit-learn estimators); they decide the same.
        initial_mode: mode before the first transition; ``None`` (default)
            infers it from posture when ``posture_mode`` is on (seated = sit,
            else walk) and starts in walk otherwise.
        event_sink: optional ``f(t_s, leg, kind, value, features)`` called for
            every gait event the machine sees, whatever its state: ``value``
            is the paper's feature at that event, ``features`` a dict of every
            feature measured there (training builds its data set with it).

    Example:
        >>> from transition_detector import Detector, Mode
        >>> det = Detector.from_yaml()              # packaged thresholds
        >>> det.mode
        <Mode.WALK: 1>
        >>> det.update(0.000, 5.0, 5.0, 350.0, 350.0) is None
        True
        >>> det.update(0.000, 5.0, 5.0, 350.0, 350.0) is None   # repeated stamp
        True
        >>> det.rejected["time_not_increasing"]
        1
    """

    def __init__(
        self,
        config: DetectorConfig,
        backend: str = "threshold",
        initial_mode: Mode | None = None,
        event_sink: EventSink | None = None,
    ) -> None:
        if not isinstance(config, DetectorConfig):
            raise ConfigError(f"config: expected DetectorConfig, got {type(config).__name__}")
        self.config = config
        self.backend = backend
        self.initial_mode = None if initial_mode is None else Mode(initial_mode)
        self._sink = event_sink
        self._bind(config.events)
        self._build_rules(config, backend)
        self.rejected: dict[str, int] = dict.fromkeys(REJECT_REASONS, 0)
        self.fault_counts: dict[str, int] = dict.fromkeys(FAULTS, 0)
        self.reset()

    def _bind(self, ev: EventConfig) -> None:
        """The event parameters as attributes, read once (the per-sample path reads no config)."""
        self._tau = ev.velocity_tau_s
        self._spike_lag = 2.0 * self._tau  # the two low-pass stages' delay of the velocity
        self._max_gap = ev.max_gap_s
        self._resync = ev.resync_s
        self._neg_tol = -ev.load_negative_tolerance_n
        self._learn_ref = bool(ev.standing_reference)
        self._ref0 = ev.standing_default_deg if self._learn_ref else 0.0
        self._quiet_v = ev.standing_quiet_dps
        self._quiet_hold = ev.standing_hold_s
        self._ends_stairs = bool(ev.standing_ends_stairs)
        self._ref_tau = ev.standing_tau_s
        self._seat_tau = ev.seated_tau_s
        self._boundary = ev.sit_boundary_deg
        self._seated_above = ev.sit_boundary_deg + ev.sit_hysteresis_deg
        self._sit_h = ev.sit_hysteresis_deg
        self._sit_ds = ev.sit_min_double_support_s
        self._split = ev.sit_max_split_deg
        self._sit_rate = ev.sit_max_rate_dps
        self._one_step = bool(ev.one_step_rule)
        self._icf2_exit = bool(ev.descent_icf2_exit)
        self._confirm = ev.descent_confirm_s
        self._level_contra = {
            Mode.STAIR_DESCENT: ev.level_contra_deg if ev.level_contra_deg > -60.0 else -math.inf,
            Mode.STAIR_ASCENT: ev.level_contra_ascent_deg if ev.level_contra_ascent_deg > -60.0 else -math.inf,
        }
        self._posture = bool(ev.posture_mode)
        self._stair_hs = ev.ascent_hs_angle_deg if ev.ascent_hs_angle_deg < 90.0 else math.inf
        self._sa_other = ev.ascent_other_max_dps if ev.ascent_other_max_dps < 5000.0 else math.inf
        self._max_rate = ev.max_thigh_rate_dps
        self._max_jump = ev.max_jump_s
        self._fault_win = ev.fault_window_s
        self._loaded_win = min(ev.fault_window_s, _LOADED_FAULT_S)
        self._fault_range = ev.fault_thigh_range_deg
        self._fault_hold = ev.fault_hold_s
        self._adapt_n = int(ev.adapt_min_strides)
        self._adapt_rom = ev.adapt_nominal_rom_deg
        self._adapt_min = ev.adapt_min_scale
        self._adapt_margin = ev.adapt_margin
        self._adapt_early = adapt_early_strides(self._adapt_n)
        self._left = _Leg("left", ev)
        self._right = _Leg("right", ev)

    def _build_rules(self, config: DetectorConfig, backend: str) -> None:
        """Per state, the classifiers that may fire there, with their gates, bound to the back end once."""
        ev = config.events
        # per state: tuple of (event bit, feature, decide, target, classifier config, gates)
        rules: dict[Mode, list] = {m: [] for m in Mode}
        self._deciders = {}
        for spec in TRANSITIONS:
            cfg = config.classifiers[spec.name]
            decide = make_decider(cfg, backend)
            gates = tuple((g.feature, make_decider(g, backend)) for g in cfg.gates)
            self._deciders[spec.name] = decide
            rules[spec.source].append((int(spec.event), spec.feature, decide, spec.target, cfg, gates))
        # stair exits also need the feature clearly on the walking side of the entry cut (hysteresis)
        entry = {}
        for spec in TRANSITIONS:
            if spec.source is Mode.WALK and spec.target in _STAIRS:
                lo = config.classifiers[spec.name].intervals[0][0]
                entry[spec.target] = lo - ev.stair_hysteresis_deg if math.isfinite(lo) else math.inf
        self._stair_near = entry.get(Mode.STAIR_ASCENT, math.inf)  # a swing this high is no clear level swing
        for spec in TRANSITIONS:
            if spec.source in _STAIRS and spec.target is Mode.WALK:
                hi = entry.get(spec.source, math.inf)
                for i, r in enumerate(rules[spec.source]):
                    if r[3] is Mode.WALK and math.isfinite(hi):
                        band = _at_most(hi) if spec.source is Mode.STAIR_ASCENT else self._at_most_live(hi)
                        rules[spec.source][i] = r[:5] + (r[5] + ((spec.feature, band),),)
        # what a firing rule reports, built once: the cut ends nearest_threshold reads, mode_reason per leg
        # (a transition runs every few seconds, with cold caches: the less it builds, the shorter that step)
        self._rules = {m: tuple(r + (r[4].cut_ends(),
                                     {lg: f"{r[1]} at {lg} {_KIND_NAME[r[0]]}" for lg in ("left", "right")})
                                for r in rs) for m, rs in rules.items()}
        # the W->SD rule, for a first descent step whose heel strike cannot show (_dead_lead_descent)
        self._sd_rule = next((r for r in self._rules[Mode.WALK] if r[3] is Mode.STAIR_DESCENT and r[1] == "icf2"), None)
        # walking-side cuts the adaptation keeps the wearer's own level steps clear of
        self._walk_cuts = {}
        for spec in TRANSITIONS:
            # (a gated cut is kept clear of level steps by its gate; the clearance is for bare cuts)
            if spec.source is Mode.WALK and spec.feature in _SCALED and not config.classifiers[spec.name].gates:
                lo = config.classifiers[spec.name].intervals[0][0]
                if math.isfinite(lo):
                    self._walk_cuts[spec.feature] = lo

    def _at_most_live(self, hi: float):
        """The descent exit's band while both insoles live: with one dead, the W->SD it would undo needed the
        other thigh's rise to fire (no toe-off to wait for), and the level steps after a descent land their
        ICF-2 inside the band (7.6-10.8 deg with hs_angle past its gate: 60 heel strikes in walk labels of
        110 synthetic and 60 independent recordings, against 5 inside descent labels)."""
        left, right = self._left, self._right
        return lambda x: x <= hi or left.dead or right.dead

    @classmethod
    def from_yaml(
        cls,
        path: str | PathLike | None = None,
        backend: str = "threshold",
        initial_mode: Mode | None = None,
        **overrides: float,
    ) -> "Detector":
        """Build from a thresholds YAML (``None`` = the packaged defaults).

        Keyword overrides replace ``detector:`` parameters, e.g.
        ``Detector.from_yaml(sit_boundary_deg=40.0)``.
        """
        return cls(load_config(path, overrides or None), backend=backend, initial_mode=initial_mode)

    # -- state ---------------------------------------------------------------
    def reset(self) -> None:
        """Start over (a new wearer): initial mode, no history, nothing learnt; counters kept."""
        self._mode = self.initial_mode if self.initial_mode is not None else Mode.WALK
        self._active = self._rules[self._mode]
        self._t = -math.inf
        self._fresh_from = math.inf
        self._stale = True
        self._started = False
        self._quiet_since = _INF
        self._drift_since = -_INF  # the last time a thigh drifted _QUIET_DRIFT_DEG while still
        self._quiet_l = self._quiet_r = 0.0  # where the thighs stood then (read once _quiet_since is set)
        self._upright_since = _INF
        self._stop_t = -_INF  # the last stair mode ended by standing upright (_STAIR_STOP_S), and which mode it was
        self._stop_from = Mode.WALK
        self._step_to = False  # this wearer paused so on the stairs and went on (_STEP_TO_S): no more such stops
        self._stair_own = False  # the stair mode now was detected (entered by _fire), not given
        self._level_seen = False  # a clear level heel strike (the other thigh behind) since the last transition
        self._seat_since = self._seat_low = _INF
        self._upright_sit = _INF  # a thigh upright since, in sit
        self._one_since = _INF  # still and upright on one loaded foot since
        self._t_last = -math.inf
        self._off_foot = None  # the foot a seat-off on one foot read the last stand-up on (_seat_off_one_foot)
        # a W->SD waiting for the other foot's toe-off: (until, other leg, its thigh then, _fire arguments)
        self._pend = None
        self._pend_top = -math.inf  # the other thigh's highest angle since that heel strike
        self._left.ref = self._right.ref = self._ref0
        self._ref_new = True  # no standing seen yet: the first quiet standing sets the angles
        self._left.seat = self._right.seat = math.nan
        self._left.seat_load = self._right.seat_load = math.nan
        self._left.seat_own = self._right.seat_own = math.nan
        for lg in (self._left, self._right):
            lg.nm = lg.nd = lg.en = 0.0  # the insoles' swing noise and the encoders' noise are learnt anew
        self._en_n = 0.0  # samples the encoders' noise has been learnt from (until the low-pass takes over)
        self._w_stand = math.nan  # both feet's load standing quietly (learnt), N
        self._w_seat = math.nan  # both feet's load seated still (learnt each sitting), N
        for lg in (self._left, self._right):
            lg._b = self._boundary
            lg._h = self._sit_h
        self._dt_typ = 0.0
        self._spike_since = _INF
        self._spike_t = _INF  # the last rejected spike sample
        self._spike_l = self._spike_r = math.nan  # its angles, where a thigh that spiked then read
        self._keep_mode = False  # the restart was an angle step: keep the mode after it
        self._last_in = (math.nan, math.nan, math.nan, math.nan)  # the last sample's readings, and since when
        self._same_since = -_INF
        self._held = False
        self._moving_in = False  # a thigh or a load moved into the repeated reading
        self._t_in = -_INF  # the last sample's stamp
        self._jump_t = math.nan
        self._jump_n = 0
        self._fault_t = dict.fromkeys(FAULTS, -_INF)  # last time each transient fault was seen
        self._strides: list[float] = []
        self._scale = 1.0
        self._icf_scale = 1.0  # ICF-1 / ICF-2's (the scale, or before adapt_min_strides the early one)
        self._walk_hi = {f: [] for f in _SCALED}
        self.mode_reason = "initial mode (not yet decided)"
        self.samples = 0
        self.gaps = 0
        self.transitions = 0
        self.decisions = 0  # classifier calls (steps with an event that a rule of the current mode uses)

    @property
    def mode(self) -> Mode:
        """The current mode (check :attr:`stale` before trusting it)."""
        return self._mode

    @property
    def stale(self) -> bool:
        """True at start and after a gap, until ``resync_s`` of valid data."""
        return self._stale

    @property
    def last_time_s(self) -> float:
        return self._t

    def contact(self) -> tuple[bool, bool]:
        """Current (left, right) foot-contact state of the event detector."""
        return self._left.contact, self._right.contact

    def set_mode(self, mode: Mode) -> None:
        """Force the mode (e.g. a supervisor's override); history is kept."""
        self._mode = Mode(mode)
        self._active = self._rules[self._mode]
        self._pend = None
        self._started = True  # an explicit mode is not overridden by the start-up posture
        self._quiet_since = self._upright_since = _INF  # a standing under way does not undo it at once
        self._upright_sit = self._seat_since = _INF  # (nor a posture held: it counts from now)
        self._stop_t = -_INF
        self._stair_own = False  # a stair mode given, not detected: its stop says nothing of the wearer
        self._level_seen = False
        self.mode_reason = "set_mode"

    def set_event_sink(self, sink: EventSink | None) -> None:
        """Install (or remove, with ``None``) the gait-event callback."""
        self._sink = sink

    @property
    def active_faults(self) -> tuple[str, ...]:
        """Sensor faults seen now (stuck or zero insoles) or within ``fault_hold_s`` (spikes,
        dropouts, clock, negative loads), e.g. ``("insole_left_stuck",)``."""
        t = self._t
        out = [name for name, seen in self._fault_t.items() if t - seen <= self._fault_hold]
        for leg in (self._left, self._right):
            kind = self._insole_fault(leg)
            if kind:
                out.append(f"insole_{leg.name}_{kind}")
        return tuple(out)

    @property
    def adaptation_scale(self) -> float:
        """The wearer's scale (1.0 = the shipped cuts; below 1 the cuts shrink for a
        smaller range of motion, e.g. misalignment), learnt from ``adapt_min_strides``
        level strides; the angles the rules compare (ICF-1/ICF-2, ``contra_hs``,
        ``hs_angle``, toe-off and stance angles, the sit boundary) are divided by it;
        velocities and the SA->W ``stance_min`` exit are not."""
        return self._scale

    @property
    def icf_scale(self) -> float:
        """The scale ICF-1 and ICF-2 are read with: :attr:`adaptation_scale`, or
        from half of ``adapt_min_strides`` (10 at least) the one learnt so far."""
        return self._icf_scale

    def wearer(self) -> dict:
        """What was learnt about this wearer (save it as a per-wearer YAML)."""
        return {
            "standing_deg": [round(self._left.ref, 4), round(self._right.ref, 4)],
            "seated_deg": [None if math.isnan(x) else round(x, 4) for x in (self._left.seat, self._right.seat)],
            "adaptation_scale": round(self._scale, 4),
            "icf_scale": round(self._icf_scale, 4),
            "strides": len(self._strides),
        }

    def load_wearer(self, data: dict) -> None:
        """Restore :meth:`wearer` output (validated; raises ``ConfigError``)."""
        try:
            sl, sr = (float(x) for x in data["standing_deg"])
            scale = float(data.get("adaptation_scale", 1.0))
            icf = float(data.get("icf_scale", scale))
            strides = int(data.get("strides", self._adapt_n))
        except (KeyError, TypeError, ValueError) as err:
            raise ConfigError(f"wearer: expected standing_deg [left, right] and adaptation_scale: {err}") from None
        if not (-30.0 <= sl <= 30.0 and -30.0 <= sr <= 30.0):
            raise ConfigError(f"wearer.standing_deg: {sl}, {sr} outside [-30, 30] deg")
        for name, x in (("adaptation_scale", scale), ("icf_scale", icf)):
            if not (self._adapt_min <= x <= 1.0):
                raise ConfigError(f"wearer.{name}: {x} outside [{self._adapt_min}, 1.0]")
        if strides < 0:
            raise ConfigError(f"wearer.strides: {strides} < 0")
        self._left.ref, self._right.ref = sl, sr
        self._ref_new = False
        if strides >= self._adapt_n:  # learnt: every angle at that scale from the first step
            self._scale = self._icf_scale = scale
            self._strides = [scale * self._adapt_rom] * self._adapt_n
        else:  # saved before adapt_min_strides: the early ICF scale, and learning goes on from those strides
            self._scale, self._icf_scale = scale, icf
            self._strides = [icf * self._adapt_rom] * strides
        self._place_sit_boundary()

    def save_wearer(self, path: str | PathLike) -> None:
        """Write :meth:`wearer` as a per-wearer YAML (atomically)."""
        import yaml

        from ._atomic import atomic_write

        atomic_write(path, "# per-wearer state of transition_detector (Detector.load_wearer_yaml)\n"
                     + yaml.safe_dump(self.wearer(), sort_keys=False))

    def load_wearer_yaml(self, path: str | PathLike) -> None:
        """Read a per-wearer YAML written by :meth:`save_wearer`."""
        import yaml

        try:
            data = yaml.safe_load(open(path, encoding="utf-8").read())
        except (OSError, UnicodeDecodeError, yaml.YAMLError) as err:
            raise ConfigError(f"{path}: cannot read the wearer file: {err}") from None
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: expected a mapping (standing_deg, adaptation_scale)")
        self.load_wearer(data)

    # -- the per-sample path ---------------------------------------------------
    def update(
        self,
        t_s: float,
        thigh_left_deg: float,
        thigh_right_deg: float,
        load_left_n: float,
        load_right_n: float,
    ) -> Transition | None:
        """Process one sample; return the transition it causes, if any.

        Never raises on bad data: a sample with a non-number or non-finite value, an angle beyond
        +-180 deg, a stamp not after the previous one (or a clock jump) or an encoder spike is dropped and
        counted in :attr:`rejected`.  A negative load is read as 0 N; below ``-load_negative_tolerance_n`` it
        also counts as the fault ``insole_<leg>_negative``: the insole's zero is off, and the sample's thighs
        and other foot are still good (dropping it lost every swing of a cell reading -30 N).
        """
        ll, lr = load_left_n, load_right_n
        try:
            ok = (-180.0 <= thigh_left_deg <= 180.0 and -180.0 <= thigh_right_deg <= 180.0
                  and -_INF < ll < _INF and -_INF < lr < _INF)
            dt = t_s - self._t
            fine = 1e-6 <= dt <= self._max_jump and t_s < _INF
        except (TypeError, ValueError):
            self.rejected["not_numeric"] += 1
            return None
        if not ok:
            self._reject(thigh_left_deg, thigh_right_deg, ll, lr, t_s)
            return None
        if thigh_left_deg == 0.0 and thigh_right_deg == 0.0 and ll == 0.0 and lr == 0.0:
            # every channel exactly 0: a bridge filling a lost reading (upright thighs stand on loaded feet)
            self.rejected["zero_filled"] += 1
            return None
        last = self._last_in
        if thigh_left_deg == last[0] and thigh_right_deg == last[1] and ll == last[2] and lr == last[3]:
            # four sensors repeating exactly for _FROZEN_S, from a reading taken while a thigh moved: a bridge
            # holding it (a moving thigh decelerates; a still one, as in noise-free data, may repeat)
            self._held = self._moving_in and t_s - self._same_since >= _FROZEN_S
        else:
            # a thigh that moved into this reading (its last step and its filtered velocity above
            # standing_quiet_dps, so neither a smooth stop nor an encoder's quantisation step), or a load that
            # changed by more than _HELD_LOAD_N, cannot stop dead: if the reading repeats, it is held
            v = self._quiet_v
            lim = v * (t_s - self._t_in)
            lv, rv = self._left.v, self._right.v
            # (a load only between two loaded readings: a contact switch's edge from or to 0 is no motion)
            dll = ll - last[2] if ll > 0.0 and last[2] > 0.0 else 0.0
            dlr = lr - last[3] if lr > 0.0 and last[3] > 0.0 else 0.0
            self._moving_in = (((thigh_left_deg - last[0] > lim or last[0] - thigh_left_deg > lim
                                 or thigh_right_deg - last[1] > lim or last[1] - thigh_right_deg > lim)
                                and (lv > v or -lv > v or rv > v or -rv > v))
                               or dll > _HELD_LOAD_N or -dll > _HELD_LOAD_N or dlr > _HELD_LOAD_N
                               or -dlr > _HELD_LOAD_N)
            self._last_in = (thigh_left_deg, thigh_right_deg, ll, lr)
            self._same_since = t_s
            if self._held and fine:  # the readings come back after a hold: a dropout; what the legs did is lost
                self._held = False
                self._t_in = t_s
                self._restart_keeping_mode(t_s, thigh_left_deg, thigh_right_deg, ll if ll > 0.0 else 0.0,
                                           lr if lr > 0.0 else 0.0, dropout=True)
                return None
            self._held = False
        self._t_in = t_s
        if not fine:
            if not self._time_fault(t_s):
                return None
            dt = _INF  # a confirmed clock jump: restart as after a gap
        if ll < 0.0:
            if ll < self._neg_tol:
                self._fault("insole_left_negative", t_s)
            ll = 0.0
        if lr < 0.0:
            if lr < self._neg_tol:
                self._fault("insole_right_negative", t_s)
            lr = 0.0
        left, right = self._left, self._right
        if dt > self._max_gap:
            self.samples += 1
            if self._t != -math.inf:
                self.gaps += 1
                self._fault("dropout", t_s)
            self._restart(t_s, thigh_left_deg, thigh_right_deg, ll, lr)
            return None
        # an encoder spike: faster than a thigh can move
        if self._spike_since == _INF:
            lim = self._max_rate * dt
            dl = thigh_left_deg - left.raw
            dr = thigh_right_deg - right.raw
        else:  # within a spike: against where each thigh was heading, so the limit does not grow with the spike
            step = self._max_rate * (t_s - self._spike_t)  # one sample at the max rate
            lim = step + _SPIKE_NOISE_DEG + _SPIKE_ACC_DPS2 * dt * (self._spike_lag + 0.5 * dt)
            dl = thigh_left_deg - left.raw - left.v * dt
            dr = thigh_right_deg - right.raw - right.v * dt
            # a thigh still on its spike's plateau (no jump back from the level it jumped to, which stood off its
            # course) is still spiking, however close to where the thigh was heading the plateau has come
            pl = thigh_left_deg - self._spike_l
            pr = thigh_right_deg - self._spike_r
            ql = dl - pl  # the plateau's level against the course: off it by more than one sample's noise
            qr = dr - pr
            off = step + _SPIKE_NOISE_DEG
            if -step <= pl <= step and (ql > off or -ql > off):
                dl = _INF
            if -step <= pr <= step and (qr > off or -qr > off):
                dr = _INF
        lim_l = lim + _SPIKE_NOISE_K * left.en  # (a noisy encoder's own jitter is no spike, nor is it a spike's end)
        lim_r = lim + _SPIKE_NOISE_K * right.en
        if dl > lim_l or -dl > lim_l or dr > lim_r or -dr > lim_r:
            return self._spike(t_s, thigh_left_deg, thigh_right_deg, ll, lr, dl > lim_l or -dl > lim_l,
                               dr > lim_r or -dr > lim_r)
        ended = self._spike_since != _INF
        if ended:
            self._spike_since = _INF
            self._spike_l = self._spike_r = math.nan
        else:  # the encoders' noise, from a sample that follows an accepted one (a running mean at first)
            ae = dt / (_ENC_NOISE_TAU_S + dt)
            n = self._en_n
            if n * ae < 1.0:
                self._en_n = n + 1.0
                ae = 1.0 / (n + 1.0)
            left.learn_noise(thigh_left_deg, dt, ae)
            right.learn_noise(thigh_right_deg, dt, ae)
        a = dt / (self._tau + dt)
        inv_dt = 1.0 / dt
        an = dt / (_SWING_NOISE_TAU_S + dt)
        evl = left.step(t_s, thigh_left_deg, ll, a, inv_dt, an)
        evr = right.step(t_s, thigh_right_deg, lr, a, inv_dt, an)
        aq = dt / (_STILL_TAU_S + dt)
        left.vs += aq * (left.v - left.vs)
        right.vs += aq * (right.v - right.vs)
        if self._held:  # held readings: the filters settle, but a "peak" where the thigh froze is no gait event,
            evl = evr = 0  # nor is the stillness a standing
            self._quiet_since = _INF
            self._upright_since = _INF
        return self._machine(t_s, dt, evl, evr, ll, lr, ended)

    def _machine(self, t_s: float, dt: float, evl: int, evr: int, ll: float, lr: float,
                 after_spike: bool = False) -> Transition | None:
        """A valid sample, after the legs have stepped: faults, posture, then the state machine."""
        self.samples += 1
        typ = self._dt_typ
        if after_spike:
            pass  # the samples between were a spike, not missing: neither a dropout nor the sample period
        elif dt > _DROPOUT_RATIO * typ:  # a late sample: a dropout
            if typ > 0.0:
                self._fault("dropout", t_s)
            else:
                self._dt_typ = dt
        else:
            self._dt_typ = typ + 0.01 * (dt - typ)
        self._t = t_s
        left, right = self._left, self._right
        # name a stuck or zero insole; re-synchronise one that reads again
        if left.dead:
            if self._insole_fault(left) == "":
                left.revive(t_s, ll)
        elif self._insole_fault(left) != "":
            left.die()
        if right.dead:
            if self._insole_fault(right) == "":
                right.revive(t_s, lr)
        elif self._insole_fault(right) != "":
            right.die()
        if self._mode is not Mode.SIT and not (left.contact and right.contact):
            self._left_behind(t_s, left, right) or self._left_behind(t_s, right, left)
        lc = left.contact or left.dead  # a dead insole is read as "may be loaded" (gates use the other foot)
        rc = right.contact or right.dead
        q = self._quiet_v
        still = -q < left.vs < q and -q < right.vs < q  # both thighs still: standing or seated quietly
        if lc and rc:
            self._one_since = _INF
            if self._quiet(t_s, dt, left, right, ll + lr, still) and self._mode in _STAIRS and self._ends_stairs \
                    and not self._stale and not self._held:
                tr = self._standing_walk(t_s)
                if tr is not None:
                    return tr
        else:
            self._quiet_since = _INF
            self._upright_since = _INF
            if lc or rc:
                self._quiet_one(t_s, dt, left, right, still)
            else:
                self._one_since = _INF
        if left.tf > left._b + left._h and right.tf > right._b + right._h:  # seated (the wearer's adapted boundary)
            self._learn_seat(t_s, dt, left, right, ll, lr, still)
        else:
            self._seat_since = _INF
        if self._stale:
            if t_s < self._fresh_from:
                return None
            self._stale = False
            keep = self._keep_mode and self._started  # (at start-up the posture still decides)
            self._keep_mode = False
            if keep:
                self.mode_reason = f"{self._mode.label} kept after an angle step"
            else:
                tr = self._from_posture(t_s)
                if tr is not None:
                    return tr
        if self._mode is Mode.SIT and left.seat == left.seat:
            tr = self._seat_off(t_s, ll, lr)
            if tr is not None:
                return tr
        if self._mode is Mode.SIT or self._mode is Mode.WALK and self._seat_since != _INF:
            tr = self._posture_held(t_s, left, right, ll + lr)
            if tr is not None:
                return tr
        if self._mode is Mode.STAIR_ASCENT:
            tr = self._level_stance(t_s, left, right) or self._level_stance(t_s, right, left)
            if tr is not None:
                return tr
        if self._pend is not None:
            tr = self._confirm_descent(t_s, evl, evr)
            if tr is not None:
                return tr
        if not (evl or evr):
            return None
        return self._events(t_s, evl, evr, lc, rc, ll + lr)

    def _events(self, t_s: float, evl: int, evr: int, lc: bool, rc: bool, load: float) -> Transition | None:
        """Gate, measure and decide this sample's gait events (``lc``/``rc``: the foot may be loaded; ``load``:
        both feet's, N)."""
        left = self._left
        right = self._right
        if (evl | evr) & (_CROSS | _RISE | _SINK):
            evl = self._gate_cross(t_s, evl, left, right, load)
            evr = self._gate_cross(t_s, evr, right, left, load)
        if (evl | evr) & (_HS | _TO) and self._airborne_other(t_s, evl, evr):
            lc = left.contact or left.dead
            rc = right.contact or right.dead
        if (evl | evr) & _HS:
            # the other thigh, if its foot supports the body (a descent step lands while the trailing foot
            # still stands on the upper step; a contact seen late finds that foot already swinging)
            # (a dead insole reads "may be loaded": in walk, its thigh flexing at _DEAD_SWING_DPS swings)
            if evl & _HS:
                left.contra_hs = right.tf - right.ref if rc and not self._dead_swing(right) \
                    else self._contra_left(t_s, right)
            if evr & _HS:
                right.contra_hs = left.tf - left.ref if lc and not self._dead_swing(left) \
                    else self._contra_left(t_s, left)
            if self._adapt_n:
                self._adapt(evl, evr)
        if self._sink is not None:
            self._emit(t_s, left, evl)
            self._emit(t_s, right, evr)
        if evl:
            tr = self._decide(t_s, left, evl)
            if tr is not None:
                return tr
        if evr:
            tr = self._decide(t_s, right, evr)
            if tr is not None:
                return tr
        if self._mode in _STAIRS and (evl | evr) & _HS:
            tr = self._level_step(t_s, left if evl & _HS else right)
            if tr is not None:
                return tr
        if self._mode is Mode.WALK and (evl | evr) & _HS and self._stair_hs != _INF:
            tr = self._stair_step(t_s, left if evl & _HS else right)
            if tr is not None:
                return tr
        if self._mode is Mode.STAIR_DESCENT and (evl | evr) & _TO:
            leg, other = (left, right) if evl & _TO else (right, left)
            if other.unseen_since(leg.t_hs):  # the other foot's heel strikes unseen in the stance this toe-off ends
                return self._level_toe_off(t_s, leg)
        if self._mode is Mode.WALK and (evl | evr) & _TO and self._sd_rule is not None:
            leg, other = (left, right) if evl & _TO else (right, left)
            if other.dead and not leg.dead:
                return self._dead_lead_descent(t_s, leg, other)
        return None

    def _dead_lead_descent(self, t_s: float, leg: _Leg, other: _Leg) -> Transition | None:
        """In walk, with the other insole dead, a first descent step's heel strike cannot show: it is read at this
        (live) foot's toe-off, which in a descent follows the leading foot's landing within 0.2 s.  The trailing foot
        leaves the upper step with its thigh flexed over it (``_DEAD_LEAD_TO_DEG`` or more above standing), after a
        stance that never went back past ``_DEAD_LEAD_STANCE_MIN_DEG`` (a level stance goes back 15-25 deg, and its
        toe-off read 50-150 ms late finds the thigh already swinging forward past 10 deg), and the dead leg's thigh
        has dropped from its swing's peak (taken in this foot's stance, and left within ``_DEAD_LEAD_RECENT_S``) by the
        W->SD cut on ICF-2: W->SD now, where a live leading insole's heel strike would have fired it, at the same
        toe-off."""
        if other.mhf_done or not other.t_swing > leg.t_hs or (self._one_step and other.t_swing <= self._t_last) \
                or t_s - other.t_swing > _DEAD_LEAD_RECENT_S:
            return None  # (a dead leg's extension after its peak starts its next swing: t_swing, mhf_done False)
        if not self._flexed_toe_off(leg):
            return None
        to = (leg.theta_to - leg.ref) / self._scale
        x = (other.theta_mhf - other.tf) / self._icf_scale
        _bit, feature, decide, _target, _cfg, _gates, ends, _reasons = self._sd_rule
        if not decide(x):
            return None
        return self._fire(t_s, Mode.STAIR_DESCENT, other.name, feature, x, nearest_end(ends, x),
                          f"walk_to_stair_descent at {leg.name} toe-off ({other.name} insole dead, its thigh "
                          f"{x:.1f} deg below its swing peak; {leg.name} thigh {to:.0f} deg at the toe-off)")

    def _dead_swing(self, other: _Leg) -> bool:
        """In walk, ``other``'s insole is dead and its thigh flexes at ``_DEAD_SWING_DPS`` or faster (``vs``): that foot
        swings, whatever its insole cannot say (a level heel strike of fast walking read late finds the other
        thigh already swinging through, 8-31 deg in front: it read as a trailing foot on the upper step, W->SD)."""
        return other.dead and self._mode is Mode.WALK and other.vs >= _DEAD_SWING_DPS * self._scale

    def _contra_left(self, t_s: float, other: _Leg) -> float:
        """In a descent, the other thigh at a heel strike whose other foot left the ground just before it (within
        ``_FLIGHT_LEAD_S``: walking off the stairs briskly, the stance foot on the floor leaves as this one lands):
        that thigh at its toe-off.  A foot leaving a stair leaves with its thigh flexed (the body is lowered over
        it), one leaving the floor with its thigh behind: the level step can judge it.  Else none (NaN)."""
        if self._mode is Mode.STAIR_DESCENT and t_s - other.t_change <= _FLIGHT_LEAD_S:
            return other.theta_to - other.ref
        return math.nan

    def _airborne_other(self, t_s: float, evl: int, evr: int) -> bool:
        """Walking has no flight phase: a heel strike whose other foot has read airborne since before this
        foot's swing began shows that insole dead (named ``zero``/``stuck`` now, until its load moves); so does
        one that read loaded but did not move by ``fault_load_tol_n`` all through this foot's swing, after it had
        moved in that stance (single support moves a live foot's load by a tenth of the body weight or more; a
        contact switch, or a load filled in at a constant value, reads one value through the whole stance).
        A toe-off judges a loaded one the same way over this foot's stance: still since before this foot landed
        (the weight this foot took and now gives back moved no load there: S5000-26's insole, stuck before a last
        stair swing too short for the liveness check's 20 deg, is named a stance sooner, so its descent ends at
        the toe-off on the floor).  Not an airborne one: contacts taken from foot kinematics (Camargo) read
        flights of 0.2 s and more, so a foot leaving while the other reads airborne names nothing.
        Only for a gait stride (this thigh moved ``_GAIT_STRIDE_DEG`` from stance to swing), not while
        seated, where a foot may rest off the floor while the other shifts, and not when both feet left
        the ground together (within ``_FLIGHT_LEAD_S``: a two-footed hop, a swing-through crutch step)."""
        named = False
        stride = _GAIT_STRIDE_DEG * self._scale
        gait = self._mode is not Mode.SIT
        for leg, other, ev in ((self._left, self._right, evl), (self._right, self._left, evr)):
            if not ev & (_HS | _TO):
                continue
            if gait and leg.rom >= stride and not other.dead:
                if not other.contact:  # airborne since before this swing (at a toe-off: nothing, above)
                    dead = ev & _HS and other.t_change < leg.t_swing - _FLIGHT_LEAD_S
                else:  # loaded, moved in its stance, then still since before this swing (at a toe-off: this stance)
                    since = leg.t_swing if ev & _HS else leg.t_hs
                    dead = other.stance_moved and other.t_anchor < since \
                        and other.anchor < other.lmax - other._tol  # (not at its ceiling: a saturating insole)
                    # (this stance began at a heel strike, not at a too-short swing's silent landing; the insole was
                    # not read again in it)
                    if not dead and ev & _TO and other.sw_t0 == leg.t_hs and other.t_change < leg.t_hs \
                            and not other.unseen_since(leg.t_hs) and t_s - leg.t_hs <= _PRELOAD_STANCE_S \
                            and leg.theta_hs - leg.theta_to >= stride \
                            and other.sw_lift >= stride and other.sw_hi - other.ref >= stride:
                        dead = other.preload = True  # loaded all through this foot's stance, its thigh swung
                if dead:
                    other.t_flag = t_s
                    other.die()
                    named = True
            if ev & _HS:  # the other thigh's swing is looked for anew, over this foot's next stance
                other.sw_lo = other.sw_hi = other.tf
                other.sw_lift = 0.0
                other.sw_t0 = t_s
        return named

    def _left_behind(self, t_s: float, leg: _Leg, other: _Leg) -> bool:
        """The hop's exception of :meth:`_airborne_other` (both feet leaving within ``_FLIGHT_LEAD_S``) ends when
        they do not land together: this foot's heel strike after a gait stride has stood ``_FLIGHT_LEAD_S`` while the
        other, which left at the latest ``_FLIGHT_LEAD_S`` after this foot, still reads airborne.  No gait leaves a
        foot in the air through the other's whole swing and into its stance, so that insole is dead: an insole that
        died just after the other foot's toe-off, in the stance of a first descent step (S5000-05: it died 5 ms
        after; the heel strike read it airborne, and W->SD waited a stride, 1.66 s after the descent began)."""
        if not leg.contact or other.contact or other.dead or leg.dead or t_s - leg.t_change < _FLIGHT_LEAD_S \
                or other.t_change > leg.t_swing + _FLIGHT_LEAD_S or leg.t_change - leg.t_swing < leg._min_swing \
                or not leg.rom >= _GAIT_STRIDE_DEG * self._scale:
            return False
        other.t_flag = t_s
        other.die()
        return True

    def _level_toe_off(self, t_s: float, leg: _Leg) -> Transition | None:
        """In a descent, a foot leaves a stair with its thigh flexed (the body is lowered over it); a foot
        that leaves the ground with its thigh behind the standing angle walked on the level: back to walk.
        It reads one foot and its own thigh, so it ends a descent while the other foot's heel strikes go unseen
        (its insole dead, or read again during this stance), and only then: at a real trailing toe-off the thigh
        can come near vertical (the pelvis already over the lower step), much closer to the cut than at the other
        foot's heel strike, which the level step reads."""
        x = (leg.theta_to - leg.ref) / self._scale
        cut = self._level_contra[Mode.STAIR_DESCENT]
        if x <= cut and not (self._one_step and leg.t_hs <= self._t_last):
            return self._fire(t_s, Mode.WALK, leg.name, "to_angle", x, cut,
                              f"level step (to_angle at {leg.name} toe-off)")
        return None

    def _level_stance(self, t_s: float, leg: _Leg, other: _Leg) -> Transition | None:
        """In an ascent, ``leg`` (live) stands: the trailing foot on a stair stands a step below the other, so its
        thigh stays near vertical all stance (-12 deg at most, synthetic populations; -7, independent generator); on
        the level it goes back past the cut at the other foot's landing (-17 to -24 deg).  Judged while the other
        foot's heel strikes go unseen (its insole dead, or read again during this stance: the landing the level
        step would read cannot show), and in the double support after the other foot's landing while the thigh
        still goes back at ``_DS_BACK_DPS`` or faster: a contact seen 50 ms early reads the trailing thigh at that
        heel strike 3-5 deg short of how far back it goes (the independent generator's top step: -10.8 deg at the
        heel strike, -17.5 before its toe-off)."""
        if not (leg.contact and not leg.dead):
            return None
        if other.unseen_since(leg.t_change):
            since = leg.t_change
        elif other.contact and leg.t_change < other.t_change < t_s and leg.v <= -_DS_BACK_DPS:
            since = other.t_swing  # the double support after the other foot's landing (at it the level step judges;
            # one step: that swing began after the last transition), the thigh still going back fast
        else:
            return None
        x = leg.tf - leg.ref  # not scaled by the adaptation: a short-strided wearer's stair stance would read as far
        cut = self._level_contra[Mode.STAIR_ASCENT] - _STANCE_MIN_MARGIN_DEG  # back as a level one
        if x <= cut and not (self._one_step and since <= self._t_last):
            return self._fire(t_s, Mode.WALK, leg.name, "stance_min", x, cut,
                              f"level step (stance_min at {leg.name} stance)")
        return None

    def _level_step(self, t_s: float, leg: _Leg) -> Transition | None:
        """On stairs, a heel strike whose other thigh trails behind the standing
        angle is a level step (on a stair the trailing foot stands on another
        step and its thigh is flexed or near vertical): back to walk."""
        x = self._feature(leg, "contra_hs")
        cut = self._level_contra[self._mode]
        if x <= cut and not (self._one_step and leg.t_swing <= self._t_last):
            return self._fire(t_s, Mode.WALK, leg.name, "contra_hs", x, cut, f"level step (contra_hs at {leg.name} HS)")
        return None

    def _stair_step(self, t_s: float, leg: _Leg) -> Transition | None:
        """In walk, a heel strike that lands like a stair step: the thigh lands still flexed (``hs_angle`` at or
        above ``ascent_hs_angle_deg``; level steps land at 15-25 deg, stair steps at 37-60), the other thigh does
        not trail (``contra_hs`` at or above ``_LEVEL_CONTRA_DEG``: that foot stands on the step below; on the level
        it is 15-20 deg behind), and this swing's ICF-1, taken before the landing, was within
        ``stair_hysteresis_deg`` of the W->SA cut.  A low stair swing (a low riser, a short wearer) that the
        paper's W->SA missed by a few degrees is caught at its landing, a step later, not a flight later.  Only
        after a clear level heel strike (the other thigh behind) since the last transition: the SA->W exit on
        ICF-1 ends at the same cut, so a stair swing read just under it mid-flight would flip the mode back and
        forth (misaligned wearers without a warm-up: 4 -> 9 false)."""
        c = self._feature(leg, "contra_hs")
        if c <= _LEVEL_CONTRA_DEG:
            self._level_seen = True
            return None
        if not self._level_seen or self._one_step and leg.t_swing <= self._t_last:
            return None
        x = self._feature(leg, "hs_angle")
        if x >= self._stair_hs and self._feature(leg, "icf1") > self._stair_near and c == c:  # (NaN: no support)
            return self._fire(t_s, Mode.STAIR_ASCENT, leg.name, "hs_angle", x, self._stair_hs,
                              f"stair step (hs_angle at {leg.name} HS)")
        return None

    def _fire(self, t_s: float, target: Mode, leg: str, feature: str, x: float, cut: float,
              reason: str) -> Transition:
        """Go to ``target`` now: the rules of that mode, a transition counted, ``reason`` reported."""
        source = self._mode
        if target is self._stop_from and 0.0 <= t_s - self._stop_t <= _STEP_TO_S:
            self._step_to = True  # back on the stairs right after standing upright on them: a step-to wearer
        self._stair_own = target in _STAIRS
        self._upright_sit = _INF
        self._level_seen = False
        self._mode = target
        self._active = self._rules[target]
        self.transitions += 1
        self._t_last = t_s
        self._off_foot = None
        self.mode_reason = reason
        return Transition(source, target, t_s, leg, feature, x, cut)

    # -- events and gates --------------------------------------------------------
    def _gate_cross(self, t_s: float, ev: int, leg: _Leg, other: _Leg, load: float) -> int:
        """Keep a sit crossing only if it can be a sit-down or stand-up: both
        thighs together and moving the same way, not faster than a sit, feet loaded (both, for
        ``sit_min_double_support_s``, at the boundary; one, standing up from
        the seated angle, the feet (``load``, N) then carrying ``_RISE_LOAD_RATIO`` times the learnt seated load
        where the seat took weight and both insoles live: standing up moves weight onto the feet, leaning back or
        uncrossing the legs does not).  A rise becomes a CROSS event."""
        cross = ev & _CROSS
        rise = ev & _RISE
        # (a sit-down's onset: above the standing angles this wearer stood at; the 5 deg default is no reference; the
        # other thigh flexed _SINK_OTHER_FRAC of the way, both feet carrying _SINK_LOAD_FRAC of the standing load: one
        # thigh may lead a slow sit-down by 0.1-0.4 s.  Else both the whole way: beside a dead insole, which reads "may
        # be loaded", or a preloaded one, which reads loaded in swing, a descent's stance thigh flexes at 60 deg/s as
        # the body is lowered while the other leg swings forward)
        sink = False
        if ev & _SINK and self._mode is Mode.WALK and not self._ref_new:
            least = _SINK_LOAD_FRAC * self._w_stand
            half = not (leg.dead or other.dead) and leg.load >= least and other.load >= least
            sink = other.tf >= other.ref + (_SINK_OTHER_FRAC * other._onset if half else other._onset)
        ev &= ~(_CROSS | _RISE | _SINK)
        if not (cross or rise or sink):
            return ev
        d = leg.tf - other.tf
        dead = leg.dead or other.dead
        # a thigh following the other one, already on the seat, down onto it (both feet really down: insoles live)
        follows = not sink and 0.0 < leg.v <= self._sit_rate and other.tf >= other._b and other.v > -self._quiet_v \
            and not dead
        # else both thighs together, moving the same way (a stair step moves them apart)
        if not follows and not (-self._split <= d <= self._split and -self._sit_rate <= leg.v <= self._sit_rate
                                and leg.v * other.v > 0.0):
            return ev
        # flexing beside a dead insole (which reads "may be loaded"), the other thigh not yet on the seat: also
        # alike, as with both feet planted the pelvis turns both thighs, a swing moves one alone (W->S at ICF-3
        # 206 deg/s, the stance thigh at 12); both speeds are > 0 here.  With both insoles live the double support
        # keeps swings out.
        # (both flexing, and alike, on their speeds low-passed over 50 ms, `vs`: 0.5-1 deg of encoder noise moves the
        # 10 ms velocity of a thigh standing still by +-50 deg/s, so a descent's slow trailing swing at 67 deg/s beside
        # a still stance thigh read as alike, and a slow walker's stance thigh lowering the body at 50 deg/s beside
        # a swing ending read as both flexing: W->S)
        if dead and leg.v > 0.0 and other.tf < other._b and (
                leg.vs <= 0.0 or other.vs <= 0.0 or leg.vs > _SIT_SPEED_RATIO * other.vs + _SIT_SPEED_SLACK_DPS
                or other.vs > _SIT_SPEED_RATIO * leg.vs + _SIT_SPEED_SLACK_DPS):
            return ev
        if (cross or sink) and (leg.contact or leg.dead) and (other.contact or other.dead) and \
                t_s - max(-_INF if leg.dead else leg.t_change, -_INF if other.dead else other.t_change) >= self._sit_ds:
            # (both insoles dead: the thighs alone, together, the same way and slowly; refusing it read the sit-down
            # as a swing's flexion peak, W->SA at ICF-1 70 deg)
            return ev | _CROSS
        if rise and (leg.contact or other.contact or leg.dead or other.dead):
            ws, wt = self._w_seat, self._w_stand
            if leg.dead or other.dead or not (ws < _SEATED_LOAD_FRAC * wt or ws == ws and wt != wt) \
                    or load >= _RISE_LOAD_RATIO * ws or self._rise_on_one_foot(leg, other):
                return ev | _CROSS
        return ev

    def _rise_on_one_foot(self, leg: _Leg, other: _Leg) -> bool:
        """Both thighs rising off the seat together (the caller's gate) with one insole reading its foot off the
        floor: nobody stands up so, that insole is unread (reading zero under a seated wearer is named only at the
        first step), and the other foot's own load decides: ``_RISE_LOAD_RATIO`` times its seated load and
        ``_RISE_ONE_FOOT_FRAC`` of the standing load (rising, each foot takes about half the body).  Against both
        feet's seated load, taken before that insole failed, the live foot alone fell short (helper-32's sit/stand
        with an insole zero: S->W 1.5-2.5 s late, from the posture or the sit boundary).  A seated wearer who lifts
        one foot loads the other 1.25-1.35 x, and leaning back then reads as the thighs rising to a pelvis-frame
        encoder: helper-35's false stand-ups without the standing-load bound."""
        least = _RISE_ONE_FOOT_FRAC * self._w_stand
        for a, b in ((leg, other), (other, leg)):
            if a.contact and not b.contact and a.load >= _RISE_LOAD_RATIO * a.seat_load and a.load >= least:
                return True
        return False

    def _quiet(self, t_s: float, dt: float, left: _Leg, right: _Leg, load: float, still: bool) -> bool:
        """Quiet standing (both feet loaded, both thighs still and clearly below the
        sit boundary, not in sit) for ``standing_hold_s``?  Learns the standing
        angles meanwhile, and the feet's total ``load`` (the seat-off reference).  Also true after
        ``_STAIR_STOP_S`` upright (both thighs within ``_STAIR_STOP_BAND_DEG`` of their standing angles, moving
        no faster than ``_STAIR_STOP_V_RATIO`` times the quiet speed), except for a step-to wearer.  ``still``: both
        thighs' slow velocities under ``standing_quiet_dps`` (the caller's, shared with the seated stillness)."""
        if not (left.tf < left._b - left._h and right.tf < right._b - right._h and self._mode is not Mode.SIT):
            self._quiet_since = _INF
            self._upright_since = _INF
            return False
        qs = _STAIR_STOP_V_RATIO * self._quiet_v
        band = _STAIR_STOP_BAND_DEG * self._scale
        if (-qs < left.vs < qs and -qs < right.vs < qs and -band < left.tf - left.ref < band
                and -band < right.tf - right.ref < band):
            if self._upright_since == _INF:
                self._upright_since = t_s
        else:
            self._upright_since = _INF
        if still:
            if self._quiet_since == _INF or not (-_QUIET_DRIFT_DEG <= left.tf - self._quiet_l <= _QUIET_DRIFT_DEG
                                                 and -_QUIET_DRIFT_DEG <= right.tf - self._quiet_r <= _QUIET_DRIFT_DEG):
                # (a thigh that has travelled since the stillness began is moving, however slowly: it ends no stair
                # mode, see _standing_walk; the standing angles are learnt as before)
                if self._quiet_since == _INF:
                    self._quiet_since = t_s
                self._drift_since = t_s
                self._quiet_l = left.tf
                self._quiet_r = right.tf
            if t_s - self._quiet_since >= self._quiet_hold:
                self._learn_standing(dt, left, right)
                if not (left.dead or right.dead):
                    w = self._w_stand
                    self._w_stand = load if w != w else w + dt / (self._ref_tau + dt) * (load - w)
                return True
        else:
            self._quiet_since = _INF
        return t_s - self._upright_since >= _STAIR_STOP_S and not self._step_to

    def _learn_standing(self, dt: float, left: _Leg, right: _Leg) -> None:
        """Standing quietly: each thigh's standing angle (the ICF-1 reference), set at the first quiet standing
        with the thighs together, then followed with ``standing_tau_s``."""
        if self._learn_ref:
            if self._ref_new and -_STANDING_SPLIT_DEG <= left.tf - right.tf <= _STANDING_SPLIT_DEG:
                left.ref = left.tf  # the wearer's first quiet standing: their angles, not the default
                right.ref = right.tf
                self._ref_new = False
            k = dt / (self._ref_tau + dt)
            left.ref += k * (left.tf - left.ref)
            right.ref += k * (right.tf - right.ref)
            self._place_sit_boundary()

    def _place_sit_boundary(self) -> None:
        """Each thigh's sit boundary as far above its standing angle as ``sit_boundary_deg`` above the default (an
        encoder offset shifts both), that span and the hysteresis times the adaptation scale (a misaligned seated
        thigh reads lower): after the standing angles, or the scale, changed."""
        span = self._boundary - self._ref0
        for lg in (self._left, self._right):
            lg._b = lg.ref + span * self._scale
            lg._h = self._sit_h * self._scale

    def _quiet_one(self, t_s: float, dt: float, left: _Leg, right: _Leg, still: bool) -> None:
        """One foot reads loaded, the other not, both thighs upright and still for ``standing_hold_s``: the
        standing angles are still learnt (not the standing load, nor a stop).  An insole that reads zero from the
        start is named only at the first steps: the first standing was lost, the reference stayed at the default,
        and the independent stairs read ICF-1 and the trailing thigh 6-8 deg off (helper probe: indep_s13 a false
        SA->W / W->SA pair, 23 of 140 transitions lost or late)."""
        if not (left.tf < left._b - left._h and right.tf < right._b - right._h and self._mode is not Mode.SIT
                and still):
            self._one_since = _INF
        elif self._one_since == _INF:
            self._one_since = t_s
        elif t_s - self._one_since >= self._quiet_hold:
            self._learn_standing(dt, left, right)

    def _learn_seat(self, t_s: float, dt: float, left: _Leg, right: _Leg, ll: float, lr: float, still: bool) -> None:
        """Seated posture (both thighs past the boundary, both still): learn each thigh's seated angle, the
        reference of the stand-up event, and the feet's loads, each and together.  A thigh whose foot is off the
        floor while the other's is down is not resting on the seat (legs crossed: that thigh 20 deg higher), so its
        seated angle keeps its last value, except at the sitting's first estimate (a crossed thigh's drifted seat
        made uncrossing a stand-up)."""
        if still:
            if self._seat_since == _INF:
                self._seat_since = t_s
                self._seat_low = _INF  # (read only once this stillness has lasted: no other reset is needed)
            elif t_s - self._seat_since >= 0.5 * self._quiet_hold:
                alive = not (left.dead or right.dead)
                load = ll + lr
                if left.seat != left.seat:  # first estimate of this sitting
                    left.seat = left.tf
                    right.seat = right.tf
                    self._w_seat = load if alive else math.nan
                    left.seat_load = ll if alive else math.nan
                    right.seat_load = lr if alive else math.nan
                    left.seat_own = ll if right.dead and not left.dead else math.nan
                    right.seat_own = lr if left.dead and not right.dead else math.nan
                else:
                    k = dt / (self._seat_tau + dt)
                    lc, rc = left.contact or left.dead, right.contact or right.dead
                    if lc or not rc:
                        left.seat += k * (left.tf - left.seat)
                    if rc or not lc:
                        right.seat += k * (right.tf - right.seat)
                    w = self._w_seat
                    if alive and (w != w or _SEAT_BAND_LO * w <= load <= _SEAT_BAND_HI * w):
                        # a steady seat only: the feet loading for a stand-up (thighs still on the seat) is not it
                        self._seat_low = _INF
                        self._w_seat = load if w != w else w + k * (load - w)
                        for lg, x in ((left, ll), (right, lr)):
                            lg.seat_load = x if lg.seat_load != lg.seat_load else lg.seat_load + k * (x - lg.seat_load)
                    elif alive and load < _SEAT_BAND_LO * w and left.contact and right.contact:
                        # below the band for standing_hold_s, both feet down: the seat took more of the weight than
                        # when the first estimate was taken (a slow sit-down is still before the seat carries the
                        # body: helper-32's 2-3 s sit-downs learnt 550 N, 85 % of standing, and the seat-off rule
                        # was off for that sitting); learnt anew there (never upwards: a reach loads the feet)
                        if self._seat_low == _INF:
                            self._seat_low = t_s
                        elif t_s - self._seat_low >= self._quiet_hold:
                            self._seat_low = _INF
                            self._w_seat = load
                            left.seat_load = ll
                            right.seat_load = lr
                    else:
                        self._seat_low = _INF
        else:
            self._seat_since = _INF

    def _posture_held(self, t_s: float, left: _Leg, right: _Leg, load: float) -> Transition | None:
        """The posture, held ``standing_hold_s``, corrects a missed stand-up or sit-down, as it decides at start:
        in sit, a thigh below the sit boundary (near vertical: nobody sits so, and walking always has a stance thigh
        there) is walk; in walk, both thighs seated
        and still since the last transition, a foot on the floor but the feet carrying less than
        ``_SIT_LOAD_RATIO`` times the seated load or less than ``_SEATED_LOAD_FRAC`` of the standing load (a squat
        carries it all), insoles live, is sit (both insoles reading zero unnamed: no sitting is read from them).  A
        failed first attempt that the thigh's rise took for a stand-up, and a wearer whose second thigh rose too
        late for the stand-up gate, had left the mode wrong until the next movement (helper probe)."""
        if self._mode is Mode.SIT:
            q = self._quiet_v
            if not (left.tf < left._b - left._h or right.tf < right._b - right._h) or left.vs > q or right.vs > q:
                # (a thigh still flexing is a sit-down under way, read at its onset: sit_onset_deg)
                self._upright_sit = _INF
                return None
            if self._upright_sit == _INF:
                self._upright_sit = t_s
            if t_s - self._upright_sit < self._quiet_hold:
                return None
            x = 0.5 * (left.tf + right.tf)
            return self._fire(t_s, Mode.WALK, "both", "posture", x, self._boundary - self._sit_h,
                              f"a thigh upright in sit (thighs {left.tf:.0f}/{right.tf:.0f} deg)")
        ws, wt = self._w_seat, self._w_stand
        if t_s - max(self._seat_since, self._t_last) < self._quiet_hold or left.dead or right.dead \
                or not (left.contact or right.contact) or not (load < _SIT_LOAD_RATIO * ws
                                                               or load < _SEATED_LOAD_FRAC * wt):
            return None
        if self._off_foot is not None and self._off_foot.load >= _RISE_ONE_FOOT_FRAC * wt:
            return None  # (a stand-up read on one foot, that foot still carrying a rising foot's share: the other
            # insole's reading is no evidence of sitting)
        x = 0.5 * (left.tf + right.tf)
        return self._fire(t_s, Mode.SIT, "both", "posture", x, self._seated_above,
                          f"seated posture held in walk (thighs {left.tf:.0f}/{right.tf:.0f} deg)")

    def _seat_off(self, t_s: float, ll: float, lr: float) -> Transition | None:
        """Seated (this sitting's angles learnt): the feet take the body's weight off the seat.  Against the
        standing load once the wearer has stood (``_SEAT_OFF_FRAC`` of it), else against the seated load
        (``_SEAT_OFF_RATIO`` times it, or ``_SEAT_OFF_LEAVING_RATIO`` times it with both thighs already
        ``_SEAT_OFF_LEAVING_DEG`` off the seat and extending); only when the seat took weight
        (``_SEATED_LOAD_FRAC``), so feet that read the same seated as standing leave the stand-up to the thigh's
        rise.  Each foot takes
        ``_SEAT_OFF_OWN`` times its own seated load at least (and ``contact_on_n``): an insole stuck high under a
        seated wearer is not a stand-up, and a wearer who rises mostly on one leg (75-80 % of the weight on it:
        a hemiparetic wearer) still takes weight onto the other."""
        ws, wt = self._w_seat, self._w_stand
        left, right = self._left, self._right
        if wt == wt and (ws < _SEATED_LOAD_FRAC * wt or ws != ws and (left.dead or right.dead)):
            tr = self._seat_off_one_foot(t_s, wt, left, right) or self._seat_off_one_foot(t_s, wt, right, left)
            if tr is not None:
                return tr
        if left.dead or right.dead:
            return None
        load = ll + lr
        if wt == wt:
            cut, ref, why = _SEAT_OFF_FRAC, wt, "seat-off (the feet carry the standing load)"
            if not ws < _SEATED_LOAD_FRAC * wt:
                return None
        elif ws > 0.0:
            cut, ref, why = _SEAT_OFF_RATIO, ws, "seat-off (the feet carry 3.5x the seated load; no standing seen yet)"
            if _SEAT_OFF_LEAVING_RATIO * ws <= load < cut * ws and left.v < 0.0 and right.v < 0.0 \
                    and left.tf <= left.seat - _SEAT_OFF_LEAVING_DEG and right.tf <= right.seat - _SEAT_OFF_LEAVING_DEG:
                cut, why = _SEAT_OFF_LEAVING_RATIO, ("seat-off (the feet carry 2.5x the seated load, both thighs "
                                                     "leaving the seat; no standing seen yet)")
        else:
            return None
        if load >= cut * ref and ll >= _SEAT_OFF_OWN * left.seat_load and lr >= _SEAT_OFF_OWN * right.seat_load \
                and ll >= left._on and lr >= right._on and load >= _SEAT_OFF_MIN_ON * left._on:
            return self._fire(t_s, Mode.WALK, "both", "foot_load", load / ref, cut, why)
        return None

    def _seat_off_one_foot(self, t_s: float, wt: float, leg: _Leg, other: _Leg) -> Transition | None:
        """Seated, with the other insole reading nothing (dead, its foot off the floor, or its load unmoved by
        ``fault_load_tol_n`` for ``_SEAT_OFF_STILL_S``: an insole that failed under a seated wearer is named only at
        the first step), this foot alone carries ``_SEAT_OFF_ONE_FOOT_FRAC`` of the standing load (and
        ``_SEAT_OFF_OWN`` times its own seated load, its load moving within ``_SEAT_OFF_MOVING_S``): half the body is
        on one foot only once it is off the seat.  Seated reaches load one foot to 43 % of the standing load
        (helper-32's sit_028); the two-foot seat-off cannot fire beside an unread insole, and the thigh's rise came
        0.5-1.2 s after seat-off (helper-32's sit/stand with an insole zero: 18-21 false).  Sat down beside an insole
        already dead, the feet's seated load is unknown: this foot's own (``seat_own``) stands in, under half of
        ``_SEATED_LOAD_FRAC`` of the standing load (the seat took weight)."""
        alone = self._w_seat != self._w_seat  # (sat down beside a dead insole: this foot's own seated load only)
        own = leg.seat_own if alone else leg.seat_load
        if leg.dead or leg.load < _SEAT_OFF_ONE_FOOT_FRAC * wt or leg.load < _SEAT_OFF_OWN * own \
                or t_s - leg.t_anchor > _SEAT_OFF_MOVING_S or alone and not own < 0.5 * _SEATED_LOAD_FRAC * wt:
            return None  # (this foot's load moving: an insole stuck at a loaded value beside a foot slid off is not it;
            # alone, this foot's seated load shows the seat took weight, as the feet's does)
        if not (other.dead or other.load < other._off or t_s - other.t_anchor >= _SEAT_OFF_STILL_S):
            return None
        tr = self._fire(t_s, Mode.WALK, leg.name, "foot_load", leg.load / wt, _SEAT_OFF_ONE_FOOT_FRAC,
                        f"seat-off on the {leg.name} foot ({leg.load / wt:.2f} of the standing load; the "
                        f"{other.name} insole reads nothing)")
        self._off_foot = leg
        return tr

    def _from_posture(self, t_s: float) -> Transition | None:
        """At start and after a gap: sit when seated, walk when upright."""
        left, right = self._left, self._right
        seated = left.tf > self._seated_above and right.tf > self._seated_above
        desc = f"thighs {left.tf:.0f}/{right.tf:.0f} deg"
        first = not self._started
        self._started = True
        if first and self.initial_mode is not None:
            self.mode_reason = f"initial_mode {self.initial_mode.label} (given)"
            return None
        if not self._posture:
            self.mode_reason = "initial mode walk (posture_mode off)" if first else self.mode_reason
            return None
        target = Mode.SIT if seated else (Mode.WALK if self._mode is Mode.SIT or first else self._mode)
        why = (f"posture at {'start' if first else 'resync'}: "
               + (f"seated ({desc} > {self._seated_above:g})" if seated else f"upright ({desc})"))
        if target is self._mode:
            self.mode_reason = why + ("" if first else f", {target.label} kept")
            return None
        source = self._mode
        self._mode = target
        self._active = self._rules[target]
        self.mode_reason = why
        self._off_foot = None
        if first:
            return None
        self.transitions += 1
        self._t_last = t_s
        x = 0.5 * (left.tf + right.tf)
        return Transition(source, target, t_s, "both", "posture", x, self._seated_above)

    def _standing_walk(self, t_s: float) -> Transition | None:
        """Standing still ends a stair mode (``standing_ends_stairs``); for a step-to wearer only after
        ``_STEP_TO_HOLD_S`` (or ``standing_hold_s``, if longer).  A stop standing upright (both feet on one
        level) in a stair mode the detector found is remembered: the stairs resuming soon after it show step-to."""
        since = self._quiet_since if self._quiet_since > self._drift_since else self._drift_since
        if self._step_to:
            hold = self._quiet_hold if self._quiet_hold > _STEP_TO_HOLD_S else _STEP_TO_HOLD_S
            if t_s - since < hold:
                return None
            x, cut, why = t_s - since, hold, "quiet standing (a step-to wearer)"
        elif t_s - since >= self._quiet_hold:
            x, cut, why = t_s - since, self._quiet_hold, "quiet standing"
        elif t_s - self._upright_since >= _STAIR_STOP_S:
            x, cut, why = (t_s - self._upright_since, _STAIR_STOP_S,
                           "standing upright (both thighs near their standing angles)")
        else:
            return None  # (still, but a thigh drifted: a slow swing, not a stop)
        if self._stair_own and self._upright_since != _INF:
            self._stop_t, self._stop_from = t_s, self._mode
        return self._fire(t_s, Mode.WALK, "both", "standing_s", x, cut, why)

    def standing_angles(self) -> tuple[float, float]:
        """Learnt (left, right) standing thigh angles, deg (the ICF-1 reference)."""
        return self._left.ref, self._right.ref

    def seated_angles(self) -> tuple[float, float]:
        """Learnt (left, right) seated thigh angles, deg (NaN until seated still)."""
        return self._left.seat, self._right.seat

    def _decide(self, t_s: float, leg: _Leg, ev: int) -> Transition | None:
        if self._mode is Mode.STAIR_DESCENT and not (self._icf2_exit or self._left.dead or self._right.dead
                                                     or leg.contra_hs != leg.contra_hs
                                                     or self._feature(leg, "contra_hs") <= _SD_EXIT_CONTRA_DEG):
            # the descent ends at the level step (_level_step) or at quiet standing.  The paper's ICF-2
            # exit is kept where the level step cannot judge: an insole dead (half the heel strikes are
            # gone), or the other foot reading airborne at this heel strike (no trailing thigh to read);
            # and where the trailing thigh is not flexed (the trailing foot is no longer on a higher step)
            return None
        for bit, feature, decide, target, _cfg, gates, ends, reasons in self._active:
            if ev & bit:
                if self._one_step and bit != _CROSS and leg.t_swing <= self._t_last:
                    continue  # this swing began before the last transition: one step first
                self.decisions += 1
                x = self._feature(leg, feature)
                if not decide(x):
                    continue
                failed = [f for f, g in gates if not g(self._feature(leg, f))]
                if failed == ["contra_hs"] and target is Mode.STAIR_DESCENT and self._confirm > 0.0 \
                        and self._feature(leg, "contra_hs") > _SD_EXIT_CONTRA_DEG:
                    # the trailing thigh in front of standing but under the gate: a step down whose trailing knee
                    # bends little (helper-30's stairs: 1.2-3.5 deg at 10 of 40 first descent steps; the synthetic
                    # population's 6.9 or more taught the gate), or a stopping step.  The trailing foot's toe-off
                    # tells them: a foot leaving a stair leaves with its thigh flexed over it (_flexed_toe_off); a
                    # dead insole's, its thigh rising unless already swinging at the heel strike (_hold_descent)
                    if self._hold_descent(t_s, leg, (target, leg.name, feature, x, nearest_end(ends, x),
                                                     reasons[leg.name]), flexed=True):
                        return None
                    continue
                if not failed:
                    if bit == _MHF and target is Mode.WALK and self._mode is Mode.STAIR_ASCENT \
                            and leg.theta_mhf - leg.sstart < _MHF_MIN_RISE_DEG:
                        # a "peak" in the swing's first degrees is no swing's: a stair foot leaves with its thigh
                        # already flexing, and 1 deg of encoder noise there read ICF-1 3-6 deg (SA->W mid-flight,
                        # then W->SA at the next swing; helper probe).  A descent swing may rise only a few degrees
                        # above its toe-off, so a live leg's event itself keeps the stance's lowest angle as its
                        # reference (a dead leg's thigh-only peak already needs this rise)
                        continue
                    cut = nearest_end(ends, x)
                    if target is Mode.STAIR_ASCENT and bit == _MHF:
                        o = self._right if leg is self._left else self._left
                        # (the other thigh past the sit boundary is seated, not standing on the step below: at every
                        # stair entry of the synthetic and independent stairs it stood at 12.8 deg at most; a sit-down
                        # beside a dead insole read the seated thigh's peak as a swing's, ICF-1 70-82 deg)
                        if o.tf > o._b or self._sa_other != _INF and (
                                o.vs > self._sa_other or not (o.contact or o.dead)
                                or o.vs < -_SA_STANCE_BACK_DPS and x - cut < _SA_FAST_BAND_DEG
                                and (o.tf - o.ref) / self._scale <= _SA_LEVEL_STANCE_DEG):
                            continue
                    if target is Mode.STAIR_DESCENT and self._confirm > 0.0 and self._hold_descent(
                            t_s, leg, (target, leg.name, feature, x, cut, reasons[leg.name])):
                        return None
                    return self._fire(t_s, target, leg.name, feature, x, cut, reasons[leg.name])
        return None

    def _hold_descent(self, t_s: float, leg: _Leg, args: tuple, flexed: bool = False) -> bool:
        """Whether a W->SD met at ``leg``'s heel strike does not fire now: it waits for the other foot's
        toe-off (``_confirm_descent``), read from the other thigh when that insole is dead.  ``args``: those
        of :meth:`_fire`.  ``flexed``: met with the trailing thigh under the ``contra_hs`` gate, so a live
        insole's toe-off confirms it only with the thigh flexed over the step (:meth:`_flexed_toe_off`), a dead
        one's as any other (its thigh rising: after a stopping step the stance thigh stands still) if that thigh
        was not already swinging at the heel strike (``_FLEXED_DEAD_DPS``)."""
        other = self._right if leg is self._left else self._left
        swinging = other.vs > _FLEXED_DEAD_DPS * self._scale  # (a dead trailing thigh already swinging: no step)
        if other.contact and not other.dead or other.dead and not (flexed and swinging):
            self._pend = (t_s + self._confirm, other, other.tf, args, flexed)
            self._pend_top = other.tf
            return True
        return False

    def _flexed_toe_off(self, leg: _Leg) -> bool:
        """``leg``'s foot left a stair, not the floor: its thigh at the toe-off ``_DEAD_LEAD_TO_DEG`` or more in
        front of standing, after a stance that went back no further than ``_DEAD_LEAD_STANCE_MIN_DEG`` (a level
        toe-off comes 15-25 deg behind standing, and one read late finds the thigh swinging forward from there)."""
        return (leg.theta_to - leg.ref) / self._scale >= _DEAD_LEAD_TO_DEG \
            and not (leg.smin - leg.ref) / self._scale < _DEAD_LEAD_STANCE_MIN_DEG

    def _confirm_descent(self, t_s: float, evl: int, evr: int) -> Transition | None:
        """A W->SD met at a heel strike fires when the other foot leaves the ground within
        ``descent_confirm_s`` (it leaves the upper step: the descent goes on, and this toe-off starts the
        first swing the descent assistance changes); after a stopping step both feet stay down and it lapses.
        A dead insole's toe-off is its thigh flexing ``_DEAD_TO_RISE_DEG`` above its angle at the heel
        strike, at any time since then (after a stopping step the stance thigh stands still or extends); so is
        that of an insole whose load has not moved for ``_STILL_LOAD_S`` after it moved in this stance (stuck, not
        yet named).  A load that has not moved all stance is a contact switch or a contact from kinematics, whose
        toe-off edge comes: it is waited for (a Camargo stopping step with its range of motion x 1.3 and contacts
        +50 ms: the standing thigh wobbled 2 deg on a constant kinematic load, and W->SD fired)."""
        until, other, theta0, args, flexed = self._pend
        if self._mode is not Mode.WALK or t_s > until:
            self._pend = None
            return None
        if other.tf > self._pend_top:
            self._pend_top = other.tf  # the thigh's highest since the heel strike (the insole may die later)
        if (evl if other is self._left else evr) & _TO and not other.dead:
            if flexed and not self._flexed_toe_off(other):
                self._pend = None  # a foot leaving the floor: no descent
                return None
            how = f"{other.name} toe-off" + (f" (its thigh {other.theta_to - other.ref:.0f} deg flexed: leaving a "
                                             f"step)" if flexed else "")
        elif flexed and not other.dead:
            return None  # (a dead insole's toe-off is its thigh rising, below: a stopping step's stance thigh does not)
        elif other.dead or t_s - other.t_anchor >= _STILL_LOAD_S and other.stance_moved:
            if self._pend_top - theta0 < _DEAD_TO_RISE_DEG * self._scale:
                return None
            how = f"{other.name} thigh leaving its stance (insole {'dead' if other.dead else 'not moving'})"
        else:
            return None
        self._pend = None
        target, leg, feature, x, cut, reason = args
        return self._fire(t_s, target, leg, feature, x, cut, f"{reason}, confirmed at {how}")

    def _feature(self, leg: _Leg, feature: str) -> float:
        if feature == "icf1":
            return (leg.theta_mhf - leg.ref) / self._icf_scale
        if feature == "icf2":
            return (leg.theta_mhf - leg.theta_hs) / self._icf_scale
        if feature == "contra_hs":
            return leg.contra_hs / self._scale
        if feature == "hs_angle":
            return (leg.theta_hs - leg.ref) / self._scale
        return leg.v

    def _emit(self, t_s: float, leg: _Leg, ev: int) -> None:
        for kind in (EventKind.MHF, EventKind.HS, EventKind.CROSS):
            if ev & kind:
                names = FEATURES_AT[kind]
                feats = {f: self._feature(leg, f) for f in names}
                self._sink(t_s, leg.name, kind, feats[names[0]], feats)

    # -- per-wearer adaptation ------------------------------------------------------
    def _adapt(self, evl: int, evr: int) -> None:
        """Level-walking strides teach the wearer's range of motion; the ICF-1/ICF-2
        cuts scale with it (never above the shipped cuts, never below
        ``adapt_min_scale``) while the wearer's own level steps stay clear of
        the walking-side cuts by ``adapt_margin``.  From ``adapt_min_strides``
        every angle is read at that scale; from half of it (``_ADAPT_EARLY_FRAC``,
        ``_ADAPT_Q95_MIN`` steps at least) ICF-1 and ICF-2 alone (:attr:`icf_scale`)."""
        if self._mode is not Mode.WALK or self._stale:
            return
        for leg, ev in ((self._left, evl), (self._right, evr)):
            if not ev & _HS or not (leg.rom == leg.rom) or leg.t_swing <= self._t_last:
                continue
            if not leg.contra_hs <= _LEVEL_CONTRA_DEG * self._scale:
                continue  # only clear level steps (the other thigh trails behind): not an undetected stair
            insort(self._strides, leg.rom)
            if len(self._strides) > 2 * _ADAPT_KEEP:
                del self._strides[::2]  # keep a bounded, still-sorted sample
            # (a swing still flexing at its heel strike has its MHF to come: its peak so far stands for it here)
            peak = leg.smax if leg.fast and not leg.mhf_done else leg.theta_mhf
            for f, x in (("icf1", peak - leg.ref), ("icf2", peak - leg.theta_hs)):
                if x == x:
                    hist = self._walk_hi[f]
                    insort(hist, x)
                    if len(hist) > 2 * _ADAPT_KEEP:
                        del hist[::2]
        n = len(self._strides)
        early = n < self._adapt_n
        if early and (n < self._adapt_early or any(len(h) < _ADAPT_Q95_MIN for h in self._walk_hi.values())):
            return
        rom = self._strides[n // 2]
        scale = min(1.0, max(self._adapt_min, rom / self._adapt_rom))
        # the wearer's own level steps (95th percentile) stay below each walking cut by the margin
        for f, cut in self._walk_cuts.items():
            hist = self._walk_hi[f]
            if len(hist) >= _ADAPT_Q95_MIN:
                q95 = hist[int(0.95 * (len(hist) - 1))]
                scale = max(scale, q95 / (cut * (1.0 - self._adapt_margin)))
        if early:  # (ICF-1 / ICF-2 only; the guard above holds the wearer's level swings clear of ICF-1's cut)
            self._icf_scale = min(1.0, scale)
            return
        self._scale = self._icf_scale = min(1.0, scale)
        self._place_sit_boundary()  # (the sit boundary shrinks with the range of motion too)

    # -- faults and bad samples -------------------------------------------------------
    def _insole_fault(self, leg: _Leg) -> str:
        """'stuck' / 'zero' when this insole's load has not moved since a heel strike or toe-off of the other foot
        showed it dead (:meth:`_airborne_other`), or for ``fault_window_s`` (``_LOADED_FAULT_S`` at a loaded value)
        while its thigh swung (flexed by ``fault_thigh_range_deg`` from its lowest angle) and the other insole's
        load moved (or that insole is dead itself: a second insole failing is named too).  No live insole is named
        while both thighs are seated, and a loaded one not while both thighs move together (feet that read a
        constant load through a sit-down are not stuck)."""
        other = self._right if leg is self._left else self._left
        if leg.preload:
            return "preloaded"
        if leg.t_anchor <= leg.t_flag:
            return "zero" if leg.anchor < leg._off else "stuck"
        if not leg.dead and leg.tf > leg._b + leg._h and other.tf > other._b + other._h:
            leg.thmin = leg.raw  # not named while seated, and the sitting is no swing: the flexion that must move
            leg.thmax = 0.0  # a live insole counts again from here (a crossed leg's foot is off the floor, its
            return ""  # thigh 20 deg up: it named that insole zero, and the uncrossing passed for a stand-up)
        if leg.anchor < leg._on:
            win = self._fault_win
        else:  # loaded: not named while both thighs move together the same way (a sit-down or a stand-up, feet
            # loaded: a contact switch reads them constant); once named it stays dead until its load moves
            if not leg.dead:
                d = leg.tf - other.tf
                if -_STANDING_SPLIT_DEG <= d <= _STANDING_SPLIT_DEG and leg.v * other.v > 0.0:
                    return ""
            win = self._loaded_win
        if self._t - leg.t_anchor >= win and leg.thmax >= self._fault_range \
                and (other.t_anchor > leg.t_anchor or other.dead):
            return "zero" if leg.anchor < leg._off else "stuck"
        return ""

    def _fault(self, name: str, t_s: float) -> None:
        self.fault_counts[name] += 1
        self._fault_t[name] = t_s

    def _spike(self, t_s: float, thl: float, thr: float, ll: float, lr: float, bad_l: bool, bad_r: bool) -> None:
        """Drop a sample whose thigh jumped faster than ``max_thigh_rate_dps``;
        a jump that persists past ``_SPIKE_PERSIST_S`` is a new level: restart there."""
        if self._spike_since != _INF and t_s - self._spike_since > _SPIKE_PERSIST_S:
            self._spike_since = _INF  # not a spike: the angle stepped (re-homing); accept it as after a gap
            self._restart_keeping_mode(t_s, thl, thr, ll, lr, dropout=False)
            return None
        self.rejected["spike"] += 1
        if bad_l:
            self._fault("encoder_left_spike", t_s)
        if bad_r:
            self._fault("encoder_right_spike", t_s)
        if self._spike_since == _INF:
            self._spike_since = t_s
        self._spike_t = t_s
        if bad_l and self._spike_l != self._spike_l:  # the level a thigh jumped to (NaN: judged by its heading)
            self._spike_l = thl
        if bad_r and self._spike_r != self._spike_r:
            self._spike_r = thr
        return None

    def _time_fault(self, t_s: float) -> bool:
        """A stamp that does not follow the previous one.  Returns True when the
        clock has really jumped (three samples continue from the new time):
        the caller then restarts as after a gap."""
        if not (-_INF < t_s < _INF):
            self.rejected["not_finite"] += 1
            return False
        if self._t == -math.inf:  # the first sample (or the first after a confirmed jump)
            return True
        j = self._jump_t
        if j == j and 1e-6 <= t_s - j <= self._max_gap:
            self._jump_n += 1
        else:
            self._jump_n = 1
        self._jump_t = t_s
        if t_s - self._t > self._max_jump or t_s - self._t < -CLOCK_BACK_S:
            self._fault("clock_jump", t_s)
            if self._jump_n >= 3:  # the data continue from the new time: a clock step, not a bad stamp
                self._jump_t = math.nan
                self._jump_n = 0
                self._t = -math.inf
                self._t_last = -math.inf  # stamps of the old clock: no step "since" them, no stop "just before"
                self._stop_t = -_INF
                return True
            self.rejected["time_jump"] += 1
            return False
        self.rejected["time_not_increasing"] += 1
        return False

    def _restart_keeping_mode(self, t_s: float, thl: float, thr: float, ll: float, lr: float, dropout: bool) -> None:
        """Restart as after a gap, on a sample that is kept, without re-inferring the mode from the posture
        after it (an encoder stepping or a bridge's held readings are no posture); ``dropout``: name one."""
        self.samples += 1
        self.gaps += 1
        if dropout:
            self._fault("dropout", t_s)
        self._restart(t_s, thl, thr, ll, lr)
        self._keep_mode = True

    def _restart(self, t_s: float, thl: float, thr: float, ll: float, lr: float) -> None:
        self._t = t_s
        self._stale = True
        self._pend = None
        self._fresh_from = t_s + self._resync
        self._keep_mode = False
        self._spike_since = _INF
        self._spike_l = self._spike_r = math.nan
        self._quiet_since = _INF
        self._upright_since = _INF
        self._seat_since = _INF
        self._upright_sit = _INF
        self._one_since = _INF
        self._left.restart(t_s, thl, ll)
        self._right.restart(t_s, thr, lr)

    def _reject(self, thl: float, thr: float, ll: float, lr: float, t_s: float) -> None:
        values = (thl, thr, ll, lr)
        if not all(_finite(v) for v in values):
            self.rejected["not_finite"] += 1
        else:
            self.rejected["angle_range"] += 1


def adapt_early_strides(adapt_min_strides: int) -> int:
    """Strides from which ICF-1 and ICF-2 are read at the scale learnt so far: ``_ADAPT_EARLY_FRAC`` of
    ``adapt_min_strides``, ``_ADAPT_Q95_MIN`` at least, ``adapt_min_strides`` at most."""
    early = max(_ADAPT_Q95_MIN, math.ceil(_ADAPT_EARLY_FRAC * adapt_min_strides))
    return min(early, adapt_min_strides)


def _at_most(hi: float):
    return lambda x: x <= hi


def _finite(v) -> bool:
    try:
        return math.isfinite(v)
    except (TypeError, ValueError):
        return False
