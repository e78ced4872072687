"""A synthetic eWalk: scripted courses walked by a population of virtual subjects.

The thigh trajectories are built per leg from key points of each step
(toe-off, swing peak, heel strike and stance extremes) joined by a shape-
preserving cubic (PCHIP), with the key values taken from published normative
thigh/hip kinematics (see docs/DESIGN.md for sources):

* level walking: about +25 deg at heel strike, -15 to -20 deg near toe-off,
  peak flexion +28 to +35 deg in swing (Winter 2009; Perry & Burnfield 2010),
  larger and faster with speed;
* ramps of 5-10 deg: more flexion going up (McIntosh et al. 2006), a slightly
  larger peak-to-contact drop going down; they are ``walk``;
* stair ascent: peak swing flexion 55-65 deg, foot contact just below it
  (Riener et al. 2002; Protopapadaki et al. 2007);
* stair descent: peak ~30-35 deg then a large extension of 18-26 deg before
  the foot lands on the lower step (Riener et al. 2002), the trailing thigh on
  the upper step flexed by ~10-15 deg at that contact (McFadyen & Winter 1988);
* sitting: minimum-jerk sit-down and stand-up between a standing angle of
  2-8 deg and a seated angle of 60-90 deg (seat height), feet loaded.

Foot loads are the body weight shared between the feet in contact (with load
acceptance and push-off ramps), reduced to ~25 % while seated.  Misalignment
of the orthosis joints is a range-of-motion scale and an offset applied to the
measured angle (Orhan et al., the paper's eWalk failure case).

What people do besides (each a :class:`Subject` field; the default
``Subject()`` is the clean demo wearer with all of them off, while
:func:`sample_subject` / :func:`population` turn them all on).  Angles "rel"
are relative to the wearer's standing thigh angle; the target ranges in
brackets are the ones this package measured on the Camargo et al. 2021
level-ground trials (ICF-2 = peak swing flexion minus thigh angle at heel
strike; "contra" = the other thigh at that heel strike):

* ``initiation`` -- gait initiation: the first step from standing is short,
  landing at +6..+13 rel with a swing peak 1.5..7 deg above it while the
  stance thigh is still near upright (+1..+8 rel); the second step lies
  35-65 % of the way from that to steady walking, and the trailing leg's first
  push-off is shallow (-2..-7 rel).  Steady state is reached within one to
  two steps (Mann et al. 1979; Nissan & Whittle 1990; Miff et al. 2008).
  [ICF-2 1..8, HS +6..+13 rel, contra +0..+8 rel]
* ``stopping`` -- gait termination: the last step of a bout decelerates
  (stride 5-20 % longer, heel strike 55-80 % of the steady angle above
  standing), then the closing swing peaks 6.5-14.5 deg above its contact
  (``stop_retraction_deg`` per subject plus N(0, 2) per stop) and retracts to
  land either beside the other foot (+3..+6.5 rel) or a short step ahead
  (+6.5..+10.5 rel), half the time each, with the stance thigh near upright
  (+0..+9 rel) -- peaks of ~13-30 deg (Jian et al. 1993; Miff et al. 2008;
  Ridge et al. 2013).  [ICF-2 6..13.4, HS +6..+11 rel, contra +0..+9 rel]
* ``turn_prob`` -- the chance that a level-walking segment of five steps or
  more holds a turn of 2-4 steps: the inside leg's steps are shorter (peak
  3-8 deg and contact 4-10 deg lower, stance 3-7 deg less extended, stride
  0-15 % shorter), the outside leg's nearly normal, both with twice the usual
  step-to-step scatter (Courtine & Schieppati 2003; Orendurff et al. 2006).
* ``fast_retraction_deg`` -- fast walking with late-swing retraction: peak
  flexion grows with speed (Lelas et al. 2003) and the thigh retracts in
  terminal swing (Perry & Burnfield 2010); for ``walk_fast`` the contact is at
  27 +- 1.5 deg and the peak-to-contact drop is lognormal (median
  ``fast_retraction_deg``, log-sd 0.35, at most 18 deg) with the peak capped
  near 41 deg.
  [fast-walking ICF-2 mean ~7, 95th percentile ~14]
* ``landings`` -- transitional steps at the ends of a flight (transitions take
  up to one stride, Grimmer et al. 2019): the swing from the last stair onto
  the top landing peaks between stair and level values (40-50 deg) and lands
  5-11 deg lower; the first swing off the stairs onto level ground peaks at
  27-33 deg, drops 8-12 deg before contact, while the trailing thigh on the
  bottom stair is still flexed (+10..+18 rel); that trailing leg then pushes
  off flexed, as on the stairs.  Both steps are ``walk`` by the label rule.
  The first swing onto a flight leaves from a level-walking stance (and the
  other leg, still on the ground, extends as in walking before its own first
  swing up), and in stair descent the trailing thigh on the upper step is
  +10..+19 rel at each contact below (McFadyen & Winter 1988).
  [stair-descent contra about +10..+20 rel]
* ``contact_bias_s`` / ``contact_jitter_s`` -- insole timing error: every
  heel-strike and toe-off edge of the load envelope is moved, relative to
  the kinematics, by the subject's bias (+ = late) plus per-edge Gaussian
  jitter (sd ``contact_jitter_s``, clipped at 2.5 sd), like a worn, shifted
  or slow insole.  In-shoe sensors miss force-plate events by tens of ms
  (Catalfamo et al. 2008); this package's kinematic contact for the Camargo
  trials is off by a median 130 ms (docs/DESIGN.md).

Misaligned wearers: ``population(n, seed, rom_range=(0.5, 0.8))`` draws the
range-of-motion scale in another range (default 0.85-1.05).

References: Catalfamo P, Moser D, Ghoussayni S, Ewins D, Gait Posture 28
(2008) 420-426; Courtine G, Schieppati M, Eur J Neurosci 18 (2003) 191-205;
Grimmer M et al., PLoS ONE 14 (2019); Jian Y, Winter DA, Ishac MG,
Gilchrist L, Gait Posture 1 (1993) 9-22; Lelas JL et al., Gait Posture 17
(2003) 106-112; Mann RA et al., J Bone Joint Surg Am 61 (1979) 232-239;
McFadyen BJ, Winter DA, J Biomech 21 (1988) 733-744; Miff SC et al., Gait
Posture 27 (2008) 316-322; Nissan M, Whittle MW, J Biomed Eng 12 (1990)
165-171; Orendurff MS et al., Gait Posture 23 (2006) 106-111; Ridge ST et al.,
Gait Posture 37 (2013) 178-182; Camargo J et al., J Biomech 119 (2021) 110320.

Labelling rule (the observer's ground truth): a transition's label time is
the onset of the first movement that belongs to the new mode -- the toe-off
that starts the first swing onto or off the stairs, or the start of the
sit-down / stand-up motion.  Standing, level walking and ramps are ``walk``.
The insole timing error moves only the loads, never the labels.

Every recording's ``meta["steps"]`` lists its steps (leg, kind, mode,
kinematic toe-off and heel-strike times, and the load edges as rendered).
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
from scipy.interpolate import PchipInterpolator

from .errors import ConfigError
from .modes import Mode
from .recording import Recording

__all__ = ["Subject", "sample_subject", "population", "Course", "parse_course", "DEMO_COURSE",
           "random_course", "simulate", "G", "ROM_RANGE"]

G = 9.81

#: The scripted demo course: every one of the six transitions, ramps and speed changes.
DEMO_COURSE = (
    "stand:2,sit:4,walk:6,stairs_up:8,walk:6,ramp_up:6,ramp_down:6,walk_fast:6,"
    "stairs_down:8,walk:4,walk_slow:4,stand:1.5,sit:3,stand:1.5"
)

SEGMENTS = ("stand", "sit", "walk", "walk_slow", "walk_fast", "ramp_up", "ramp_down", "stairs_up", "stairs_down")

#: The population's range-of-motion scale (misalignment), lowest and highest.
ROM_RANGE = (0.85, 1.05)


@dataclass(frozen=True)
class Subject:
    """A virtual wearer.  Angles in degrees, masses in kg, rates in Hz, times in s.

    The fields after ``stride_var`` are what people do besides (module
    docstring): off by default (the clean demo wearer), on for the
    population drawn by :func:`sample_subject`.
    """

    name: str = "S00"
    body_mass_kg: float = 72.0
    cadence_scale: float = 1.0  # stride time multiplier
    rom_scale: float = 1.0  # misalignment: measured = offset + rom_scale * true
    offset_deg: float = 0.0
    stair_peak_deg: float = 60.0
    descent_drop_deg: float = 22.0
    seat_angle_deg: float = 80.0
    stand_angle_deg: float = 5.0
    noise_deg: float = 0.1
    load_noise_n: float = 5.0
    rate_hz: float = 200.0
    asym_deg: float = 0.0
    stride_var: float = 0.03
    initiation: bool = False  # short first steps from standing
    stopping: bool = False  # decelerating last step, retracting closing swing
    landings: bool = False  # transitional steps at the top and bottom of a flight
    turn_prob: float = 0.0  # chance that a level-walking segment holds a turn
    fast_retraction_deg: float = 0.0  # walk_fast: median peak-to-contact drop; 0 = the old fixed model
    stop_retraction_deg: float = 9.0  # stopping: mean peak-to-contact drop of the closing swing
    contact_bias_s: float = 0.0  # insole timing: every load edge this much late (+) or early (-)
    contact_jitter_s: float = 0.0  # insole timing: sd of each edge's own error
    rise_momentum_s: float = 0.0  # stand-up: the trunk's flexion-momentum phase, thighs still on the seat, feet loading

    @property
    def body_weight_n(self) -> float:
        return self.body_mass_kg * G

    @property
    def human(self) -> bool:
        """True when any of the human behaviours is on."""
        return bool(self.initiation or self.stopping or self.landings or self.turn_prob > 0
                    or self.fast_retraction_deg > 0 or self.contact_bias_s != 0 or self.contact_jitter_s > 0
                    or self.rise_momentum_s > 0)


def _rom_range(rom_range: Sequence[float]) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in rom_range)
    except (TypeError, ValueError):
        raise ConfigError(f"rom_range: expected (lo, hi), got {rom_range!r}") from None
    if not (0.1 <= lo <= hi <= 2.0):
        raise ConfigError(f"rom_range: ({lo}, {hi}) must satisfy 0.1 <= lo <= hi <= 2")
    return lo, hi


def sample_subject(rng: np.random.Generator, name: str, rate_hz: float | None = None,
                   rom_range: Sequence[float] = ROM_RANGE, human: bool = True) -> Subject:
    """Draw one subject from the population (truncated, plausible ranges).

    ``rom_range`` bounds the range-of-motion scale (a truncated normal centred
    in the range, sd a quarter of it; the default is the population's
    0.85-1.05).  ``human=False`` gives the old easy subject (no initiation,
    stopping, turn, landing or insole-timing behaviour); the fields drawn for
    it are the same either way.
    """
    lo, hi = _rom_range(rom_range)

    def tn(mean, sd, lo, hi):
        return float(np.clip(rng.normal(mean, sd), lo, hi))

    subj = Subject(
        name=name,
        body_mass_kg=tn(72, 12, 50, 110),
        cadence_scale=tn(1.0, 0.06, 0.88, 1.15),
        rom_scale=tn(0.95, 0.05, 0.85, 1.05) if (lo, hi) == ROM_RANGE else tn((lo + hi) / 2, (hi - lo) / 4, lo, hi),
        offset_deg=tn(0.0, 2.0, -4.0, 4.0),
        stair_peak_deg=tn(60, 3, 55, 65),
        descent_drop_deg=tn(22, 2.5, 17, 27),
        seat_angle_deg=float(rng.uniform(60, 90)),
        stand_angle_deg=float(rng.uniform(2, 8)),
        noise_deg=float(rng.uniform(0.02, 0.4)),
        load_noise_n=float(rng.uniform(2, 10)),
        rate_hz=float(rate_hz if rate_hz is not None else rng.choice([100.0, 200.0, 500.0])),
        asym_deg=tn(0.0, 1.0, -2.5, 2.5),
        stride_var=float(rng.uniform(0.02, 0.05)),
    )
    if not human:
        return subj
    return replace(
        subj,
        initiation=True,
        stopping=True,
        landings=True,
        turn_prob=float(rng.uniform(0.2, 0.6)),
        # fast-walking retraction: median 7.4 deg per subject (sd 1.5, 4.5-11.5)
        # -> ICF-2 mean ~7, p95 ~14 as in the Camargo et al. 2021 fast trials
        fast_retraction_deg=tn(7.4, 1.5, 4.5, 11.5),
        # closing swing: 8.5-11.5 deg mean drop per subject -> ICF-2 5-14 (Camargo 2021 stopping steps 6-13.4)
        stop_retraction_deg=float(rng.uniform(8.5, 11.5)),
        # insole timing: bias N(0, 30 ms) within +-80 ms, jitter 10-30 ms per edge (Catalfamo et al. 2008)
        contact_bias_s=tn(0.0, 0.03, -0.08, 0.08),
        contact_jitter_s=float(rng.uniform(0.01, 0.03)),
        # sit-to-stand: 0.35-0.6 s of trunk flexion with the thighs on the seat before seat-off, the feet taking
        # the weight meanwhile (Schenkman et al. 1990; Hughes et al. 1996); the label is its onset
        # (from its own stream, so adding it left every other draw of the population as it was)
        rise_momentum_s=float(np.random.default_rng(zlib.crc32(name.encode())).uniform(0.35, 0.6)),
    )


def population(n: int, seed: int, rate_hz: float | None = None, prefix: str = "S",
               rom_range: Sequence[float] = ROM_RANGE, human: bool = True) -> list[Subject]:
    """``n`` subjects drawn with ``seed``; ``rom_range`` e.g. ``(0.5, 0.8)`` for
    misaligned wearers, ``human=False`` for the old easy population."""
    _rom_range(rom_range)
    rng = np.random.default_rng(seed)
    return [sample_subject(rng, f"{prefix}{seed:03d}-{i:02d}", rate_hz, rom_range=rom_range, human=human)
            for i in range(n)]


Course = list[tuple[str, float]]


def parse_course(text: str) -> Course:
    """``"stand:2,walk:6,stairs_up:8"`` -> segments.  Gait counts are steps,
    stand/sit values are seconds (sit = time seated, motions added)."""
    course: Course = []
    for i, part in enumerate(p.strip() for p in text.split(",") if p.strip()):
        kind, _, val = part.partition(":")
        if kind not in SEGMENTS:
            raise ConfigError(f"course segment {i} {part!r}: unknown kind {kind!r}; allowed: {', '.join(SEGMENTS)}")
        try:
            v = float(val) if val else (2.0 if kind in ("stand", "sit") else 6.0)
        except ValueError:
            raise ConfigError(f"course segment {i} {part!r}: {val!r} is not a number") from None
        if not (0 < v <= 1000):
            raise ConfigError(f"course segment {i} {part!r}: value must be in (0, 1000]")
        if kind.startswith(("walk", "ramp", "stairs")) and v < 2:
            raise ConfigError(f"course segment {i} {part!r}: gait segments need at least 2 steps")
        course.append((kind, v))
    if not course:
        raise ConfigError("course is empty")
    return course


def random_course(rng: np.random.Generator, repeats: int = 1) -> Course:
    """A course with every transition ``repeats`` times, in random order, with
    ramps, speed changes and standing pauses in between."""
    blocks = ["sit", "stairs_up", "stairs_down", "ramp_up", "ramp_down", "walk_fast", "walk_slow"] * repeats
    rng.shuffle(blocks)
    course: Course = [("stand", float(rng.uniform(1.0, 2.5)))]
    for b in blocks:
        course.append(("walk", float(rng.integers(3, 7))))
        if b == "sit":
            course += [("stand", float(rng.uniform(0.5, 2.0))), ("sit", float(rng.uniform(2.0, 6.0)))]
        elif b.startswith("stairs"):
            course.append((b, float(rng.integers(4, 13))))
        else:
            course.append((b, float(rng.integers(4, 9))))
        if rng.random() < 0.3:
            course.append(("stand", float(rng.uniform(0.5, 2.0))))
    course += [("walk", float(rng.integers(3, 6))), ("stand", 1.5)]
    return course


@dataclass(frozen=True)
class _Step:
    mode: Mode
    T: float  # stride period, s
    swing_frac: float
    peak: float
    peak_frac: float  # of swing
    hs: float
    stance: tuple  # ((fraction of stance, deg), ...) key points before toe-off
    to: float
    kind: str = ""  # course segment, or what the step became (init1, stop, turn_in, stair_top, ...)
    contra: float | None = None  # the other thigh's angle at this step's heel strike (None: its own stance)


def _gait_step(kind: str, subj: Subject, rng: np.random.Generator) -> _Step:
    var = subj.stride_var

    def jit(x, sd=1.2):
        return x + rng.normal(0, sd)

    if kind.startswith("walk") or kind.startswith("ramp"):
        speed = {"walk_slow": 0.75, "walk_fast": 1.3}.get(kind, float(np.clip(rng.normal(1.0, 0.05), 0.9, 1.1)))
        slope = {"ramp_up": rng.uniform(5, 10), "ramp_down": -rng.uniform(5, 10)}.get(kind, 0.0)
        peak = 31 + 10 * (speed - 1)
        drop = 4 + 2 * (speed - 1)
        low = -16 - 8 * (speed - 1)
        if slope > 0:
            peak += 0.9 * slope
            low += 0.4 * slope
        elif slope < 0:
            peak += 0.3 * slope
            drop += 0.3 * -slope
            low += 0.2 * slope
        T = 1.08 / math.sqrt(speed) * subj.cadence_scale * (1 + rng.normal(0, var))
        if kind == "walk_fast" and subj.fast_retraction_deg > 0:
            return _fast_step(T, low, subj, rng)
        return _Step(Mode.WALK, T, 0.39, jit(peak), float(np.clip(rng.normal(0.72, 0.04), 0.6, 0.85)),
                     jit(peak - drop, 0.8), ((0.45, jit(4)), (0.9, jit(low))), jit(low + 4), kind)
    if kind == "stairs_up":
        peak = subj.stair_peak_deg
        T = 1.3 * subj.cadence_scale * (1 + rng.normal(0, var))
        return _Step(Mode.STAIR_ASCENT, T, 0.38, jit(peak), float(np.clip(rng.normal(0.72, 0.05), 0.6, 0.86)),
                     jit(peak - 3, 0.8), ((0.5, jit(25)), (0.9, jit(1))), jit(6), kind)
    if kind == "stairs_down":
        hs = 10.0
        T = 1.15 * subj.cadence_scale * (1 + rng.normal(0, var))
        return _Step(Mode.STAIR_DESCENT, T, 0.40, jit(hs + subj.descent_drop_deg),
                     float(np.clip(rng.normal(0.45, 0.05), 0.35, 0.55)), jit(hs, 0.8),
                     ((0.4, jit(5)), (0.85, jit(18))), jit(22), kind)
    raise ConfigError(f"not a gait segment: {kind}")


def _fast_step(T: float, low: float, subj: Subject, rng: np.random.Generator) -> _Step:
    """``walk_fast`` with late-swing retraction.

    Contact at 27 +- 1.5 deg (Winter 2009: ~+25 deg at heel strike, a little
    more when fast); the thigh retracts in terminal swing (Perry & Burnfield
    2010), the more the faster: the drop is lognormal with the subject's median
    ``fast_retraction_deg`` and log-sd 0.35, at most 18 deg, and the peak
    (Lelas et al. 2003: peak hip flexion grows with speed) is capped near
    41 deg, a larger drop then lowering the contact.  The peak comes earlier
    in the swing (48-72 %) so that the retraction has time.  Tuned to the
    Camargo et al. 2021 fast trials as measured here: ICF-2 mean ~7 deg,
    95th percentile ~14 deg.
    """

    def jit(x, sd=1.2):
        return x + rng.normal(0, sd)

    drop = min(subj.fast_retraction_deg * math.exp(rng.normal(0.0, 0.35)), 18.0)
    hs = 27.0 + rng.normal(0.0, 1.5)
    peak = min(hs + drop, 41.0 + rng.normal(0.0, 1.0))
    hs = peak - drop
    pf = float(np.clip(rng.normal(0.6, 0.05), 0.48, 0.72))
    return _Step(Mode.WALK, T, 0.39, peak, pf, hs, ((0.45, jit(4)), (0.9, jit(low))), jit(low + 4), "walk_fast")


# -- what people do besides: rewriting a bout's steps --------------------------------------------------------------

def _initiation(p0: _Step, p1: _Step | None, subj: Subject, rng: np.random.Generator) -> tuple[_Step, _Step | None]:
    """Gait initiation (Mann et al. 1979; Nissan & Whittle 1990; Miff et al. 2008).

    First step: contact at +6..+13 deg rel with a swing peak 1.5..7 deg above it,
    the stance thigh still near upright (+1..+8 rel) at that contact.
    Second step (the trailing leg's first swing): a shallow first push-off
    (-2..-7 rel), then contact and drop 35-65 % of the way from the first
    step's to steady walking's; the stance thigh at its contact -3..-12 rel.
    """
    st = subj.stand_angle_deg
    hs0 = st + rng.uniform(6.0, 13.0)
    a = replace(p0, peak=hs0 + rng.uniform(1.5, 7.0), hs=hs0, contra=st + rng.uniform(1.0, 8.0), kind="init1")
    if p1 is None:
        return a, None
    f = rng.uniform(0.35, 0.65)
    hs_i = st + rng.uniform(6.0, 13.0)
    d_i = rng.uniform(1.5, 7.0)
    hs1 = hs_i + f * (p1.hs - hs_i)
    peak1 = hs1 + d_i + f * ((p1.peak - p1.hs) - d_i)
    b = replace(p1, peak=peak1, hs=hs1, to=st + rng.uniform(-7.0, -2.0), contra=st + rng.uniform(-12.0, -3.0),
                kind="init2")
    return a, b


def _decelerate(p: _Step, subj: Subject, rng: np.random.Generator) -> _Step:
    """The step before the closing step slows down (Jian et al. 1993; Ridge et
    al. 2013): stride 5-20 % longer, contact at 55-80 % of the steady angle
    above standing, drop 0.8-1.2x, the other thigh at its contact -6..-16 rel."""
    st = subj.stand_angle_deg
    hs = st + rng.uniform(0.55, 0.8) * (p.hs - st)
    peak = hs + rng.uniform(0.8, 1.2) * max(p.peak - p.hs, 0.5)
    return replace(p, T=p.T * rng.uniform(1.05, 1.2), peak=peak, hs=hs, contra=st + rng.uniform(-16.0, -6.0),
                   kind="decel")


def _turn(p: _Step, inside: bool, rng: np.random.Generator) -> _Step:
    """A turn step (Courtine & Schieppati 2003; Orendurff et al. 2006): the
    inside leg steps shorter -- peak 3-8 deg and contact 4-10 deg lower, stance
    3-7 deg less extended, stride up to 15 % shorter -- the outside leg nearly
    normal; both with twice the usual scatter."""
    if inside:
        less = rng.uniform(3.0, 7.0)
        stance = tuple((f, th + less * f) for f, th in p.stance)
        return replace(p, T=p.T * rng.uniform(0.85, 1.0), peak=p.peak - rng.uniform(3.0, 8.0) + rng.normal(0, 2.0),
                       hs=p.hs - rng.uniform(4.0, 10.0) + rng.normal(0, 1.5), stance=stance, to=p.to + less,
                       kind="turn_in")
    return replace(p, peak=p.peak + rng.normal(0, 2.5), hs=p.hs - rng.uniform(0.0, 4.0) + rng.normal(0, 1.5),
                   stance=tuple((f, th + rng.normal(0, 2.0)) for f, th in p.stance), kind="turn_out")


def _stair_top(p: _Step, subj: Subject, rng: np.random.Generator) -> _Step:
    """The swing from the last stair onto the top landing: it starts from a
    stair stance (push-up, thigh 25 -> 1 -> 6 deg, Riener et al. 2002), peaks
    between stair and level values (40-50 deg) and lands 5-11 deg lower on the
    landing (transition strides, Grimmer et al. 2019)."""
    up = _gait_step("stairs_up", subj, rng)
    peak = rng.uniform(40.0, 50.0)
    return replace(p, T=up.T, swing_frac=up.swing_frac, peak=peak,
                   peak_frac=float(np.clip(rng.normal(0.65, 0.05), 0.55, 0.8)), hs=peak - rng.uniform(5.0, 11.0),
                   stance=up.stance, to=up.to, kind="stair_top")


def _stair_first(p: _Step, level: _Step) -> _Step:
    """The first swing onto the stairs leaves from level ground: the stance
    before it is a level-walking stance (thigh extended at toe-off), not a
    stair stance."""
    return replace(p, stance=level.stance, to=level.to)


def _stair_second(p: _Step, subj: Subject, rng: np.random.Generator) -> _Step:
    """The trailing leg's stance on level ground while the leading foot steps
    onto the first stair: it extends as in a walking stance (to -9 rel near the
    other foot's contact on the stair, toe-off at -5 rel, Winter 2009) before
    its own swing onto the second stair."""
    st = subj.stand_angle_deg
    return replace(p, stance=((0.5, st + 2.0 + rng.normal(0, 1.2)), (0.9, st - 9.0 + rng.normal(0, 1.2))),
                   to=st - 5.0 + rng.normal(0, 1.2))


def _stair_bottom(p: _Step, q: _Step | None, subj: Subject, rng: np.random.Generator):
    """The first swing off the stairs onto level ground, from a stair-descent
    stance (thigh flexed at toe-off, Riener et al. 2002): peak 27-33 deg, drop
    8-12 deg before contact, the trailing thigh on the bottom stair still flexed
    (+10..+18 rel, McFadyen & Winter 1988).  The next swing (``q``) is that
    trailing leg's: it pushes off from the stair flexed (2-6 deg below a stair
    toe-off), then swings as in level walking."""
    down = _gait_step("stairs_down", subj, rng)
    peak = rng.uniform(27.0, 33.0)
    a = replace(p, T=down.T, swing_frac=down.swing_frac, peak=peak,
                peak_frac=float(np.clip(rng.normal(0.5, 0.05), 0.4, 0.6)), hs=peak - rng.uniform(8.0, 12.0),
                stance=down.stance, to=down.to, contra=subj.stand_angle_deg + rng.uniform(10.0, 18.0),
                kind="stair_bottom")
    if q is None:
        return a, None
    down2 = _gait_step("stairs_down", subj, rng)
    return a, replace(q, stance=down2.stance, to=down2.to - rng.uniform(2.0, 6.0), kind="stair_bottom2")


def _humanise(steps: list[_Step], seg: list[int], subj: Subject, rng: np.random.Generator) -> list[_Step]:
    """One bout's steps with the subject's human behaviours (``seg``: the
    course segment each step comes from)."""
    steps = list(steps)
    n = len(steps)
    if subj.landings:
        for i, p in enumerate(steps):
            if p.mode == Mode.STAIR_DESCENT:
                # the trailing thigh on the upper step, flexed at each contact below (McFadyen & Winter 1988)
                steps[i] = replace(p, contra=subj.stand_angle_deg + rng.uniform(10.0, 19.0))
        i = 1
        while i < n:
            a, b = steps[i - 1].mode, steps[i].mode
            if b in (Mode.STAIR_ASCENT, Mode.STAIR_DESCENT) and a == Mode.WALK:
                steps[i] = _stair_first(steps[i], steps[i - 1])
                if b == Mode.STAIR_ASCENT and i + 1 < n and steps[i + 1].mode == Mode.STAIR_ASCENT:
                    steps[i + 1] = _stair_second(steps[i + 1], subj, rng)
            if a == Mode.STAIR_ASCENT and b == Mode.WALK:
                steps[i] = _stair_top(steps[i], subj, rng)
            elif a == Mode.STAIR_DESCENT and b == Mode.WALK:
                nxt = steps[i + 1] if i + 1 < n and steps[i + 1].mode == Mode.WALK else None
                steps[i], q = _stair_bottom(steps[i], nxt, subj, rng)
                if q is not None:
                    steps[i + 1] = q
                    i += 1
            i += 1
    if subj.turn_prob > 0:
        k = 0
        while k < n:
            j = k
            while j < n and seg[j] == seg[k]:
                j += 1
            # a segment [k, j): turns only in level walking, away from the bout's first and last two steps
            lo, hi = max(k, 2), min(j, n - 2)
            if steps[k].kind in ("walk", "walk_slow") and j - k >= 5 and hi - lo >= 2 \
                    and rng.random() < subj.turn_prob:
                m = int(rng.integers(2, 5))
                start = int(rng.integers(lo, max(hi - m, lo) + 1))
                par = int(rng.integers(0, 2))
                for q in range(start, min(start + m, hi)):
                    if steps[q].kind in ("walk", "walk_slow"):
                        steps[q] = _turn(steps[q], (q - start) % 2 == par, rng)
            k = j
    if subj.initiation and steps[0].mode == Mode.WALK and steps[0].kind in SEGMENTS:
        p1 = steps[1] if n > 1 and steps[1].mode == Mode.WALK and steps[1].kind in SEGMENTS else None
        steps[0], p1 = _initiation(steps[0], p1, subj, rng)
        if p1 is not None:
            steps[1] = p1
    if subj.stopping and n >= 3 and steps[-1].mode == Mode.WALK and steps[-1].kind not in ("init1", "init2"):
        steps[-1] = _decelerate(steps[-1], subj, rng)
    return steps


def _min_jerk(u: np.ndarray) -> np.ndarray:
    return 10 * u**3 - 15 * u**4 + 6 * u**5


class _Builder:
    def __init__(self, subj: Subject, rng: np.random.Generator) -> None:
        self.s = subj
        self.rng = rng
        self.t = 0.0
        self.kp = ([], [])  # per leg (t, deg), true angles
        self.pins = ([], [])  # per leg, times of key points set by the other leg's step (stance keys keep off)
        self.contact_off = ([], [])  # per leg toe-off times
        self.contact_on = ([], [])  # per leg heel-strike times
        self.seat = [(0.0, 0.0)]  # (t, fraction of weight on the seat)
        self.changes: list[tuple[float, Mode]] = []
        self.log: list[dict] = []  # one entry per step
        self.mode = Mode.WALK
        self.stand = subj.stand_angle_deg
        for leg in (0, 1):
            self.kp[leg].append((0.0, self.stand))

    def label(self, t: float, mode: Mode) -> None:
        if mode != self.mode:
            self.changes.append((t, mode))
            self.mode = mode

    def stand_for(self, dur: float) -> None:
        self.t += dur
        for leg in (0, 1):
            self.kp[leg].append((self.t, self.stand + self.rng.normal(0, 0.3)))

    def sit(self, dur: float) -> None:
        rng, s = self.rng, self.s
        seat = (s.seat_angle_deg, s.seat_angle_deg + rng.normal(0, 2.0))
        share = float(rng.uniform(0.7, 0.8))
        u = np.linspace(0, 1, 9)
        d1 = float(rng.uniform(1.2, 2.2))
        t0 = self.t
        self.label(t0, Mode.SIT)
        for leg in (0, 1):
            lag = 0.0 if leg == 0 else float(rng.uniform(-0.06, 0.06))
            for ui, m in zip(u[1:], _min_jerk(u[1:])):
                self.kp[leg].append((t0 + max(ui * d1 + lag, 0.01), self.stand + (seat[leg] - self.stand) * m))
        self.seat += [(t0 + 0.55 * d1, 0.0), (t0 + d1, share)]
        # seated, with a little fidgeting
        t1 = t0 + d1
        n = max(int(dur / 1.0), 1)
        for k in range(1, n + 1):
            for leg in (0, 1):
                self.kp[leg].append((t1 + k * dur / n, seat[leg] + rng.normal(0, 1.0)))
        t2 = t1 + dur
        d2 = float(rng.uniform(1.0, 2.0))
        self.label(t2, Mode.WALK)
        p = s.rise_momentum_s  # the trunk flexes first: the thighs stay on the seat while the feet take the weight
        for leg in (0, 1):
            lag = 0.0 if leg == 0 else float(rng.uniform(-0.06, 0.06))
            if p > 0.0:
                self.kp[leg].append((t2 + p, seat[leg]))
            for ui, m in zip(u[1:], _min_jerk(u[1:])):
                self.kp[leg].append((t2 + p + max(ui * d2 + lag, 0.01), seat[leg] + (self.stand - seat[leg]) * m))
        self.seat += [(t2, share), (t2 + p, 0.0)] if p > 0.0 else [(t2, share), (t2 + 0.45 * d2, 0.0)]
        self.t = t2 + p + d2 + 0.1

    def _contact(self, leg: int, to: float, hs: float, mode: Mode, kind: str) -> None:
        self.log.append({"leg": ("left", "right")[leg], "kind": kind, "mode": mode.label, "t_to_s": to, "t_hs_s": hs,
                         "_i": len(self.contact_off[leg])})
        self.contact_off[leg].append(to)
        self.contact_on[leg].append(hs)

    def _pin(self, leg: int, t: float, deg: float) -> None:
        self.kp[leg].append((t, deg))
        self.pins[leg].append(t)

    def _stance(self, leg: int, t0: float, t1: float, keys: tuple) -> None:
        """Stance key points of ``leg`` between its heel strike ``t0`` and toe-off ``t1``."""
        st = t1 - t0
        for frac, th in keys:
            tk = t0 + frac * st
            if not any(abs(tk - tp) < 0.06 for tp in self.pins[leg]):
                self.kp[leg].append((tk, th))

    def gait(self, steps: Sequence[_Step]) -> None:
        """One bout from standing to standing; either leg may lead."""
        rng = self.rng
        lead = int(rng.integers(0, 2))
        t = self.t + 0.05
        last_hs: list[float | None] = [None, None]
        started = [False, False]
        prev = None
        for k, p in enumerate(steps):
            leg = lead if k % 2 == 0 else 1 - lead
            sw = p.T * p.swing_frac * (1 + rng.normal(0, self.s.stride_var))
            to = t
            if last_hs[leg] is not None:
                self._stance(leg, last_hs[leg], to, p.stance)
                self.kp[leg].append((to, p.to))
            elif k > 0:  # trailing leg's first push-off after standing
                if p.kind == "init2":  # its angle at the first heel strike is pinned: push off from there
                    self.kp[leg].append((to, p.to))
                else:
                    self.kp[leg].append((to - 0.15, self.stand - 3))
                    self.kp[leg].append((to, p.to * 0.5))
            if k == 0:
                self.kp[leg].append((to, self.stand))
            started[leg] = True
            peak = p.peak if k > 0 or p.kind == "init1" else 0.85 * p.peak
            self.kp[leg].append((to + p.peak_frac * sw, peak))
            hs = to + sw
            self.kp[leg].append((hs, p.hs))
            if p.contra is not None:
                self._pin(1 - leg, hs, p.contra)
            self._contact(leg, to, hs, p.mode, p.kind)
            if prev is None or p.mode != prev:
                self.label(to, p.mode)
            prev = p.mode
            last_hs[leg] = hs
            ds = p.T * (0.5 - p.swing_frac) * (1 + rng.normal(0, self.s.stride_var))
            t = hs + max(ds, 0.04)
        # closing step: the other leg comes beside the stance leg
        leg = lead if len(steps) % 2 == 0 else 1 - lead
        other = 1 - leg
        to = t
        if self.s.stopping:
            self._stop(leg, to, last_hs[leg], steps[-1])
            return
        sw = 0.36
        if last_hs[leg] is not None:
            self.kp[leg].append((to, steps[-1].to))
        self.kp[leg].append((to + 0.55 * sw, self.stand + 10 + rng.normal(0, 1)))
        self.kp[leg].append((to + sw, self.stand + 5))
        self._contact(leg, to, to + sw, Mode.WALK, "close")
        self.label(to, Mode.WALK)
        end = to + sw + 0.35
        self.kp[other].append((end - 0.1, self.stand))
        for lg in (0, 1):
            self.kp[lg].append((end, self.stand))
        self.t = end

    def _stop(self, leg: int, to: float, last_hs: float | None, last: _Step) -> None:
        """The stopping step (Jian et al. 1993; Miff et al. 2008): a slow closing
        swing (0.36-0.5 s) from a shallow push-off (1-4 deg above the pinned
        stance angle, else -4..-12 rel) that peaks at 45-62 % of the swing,
        6.5-14.5 deg above its contact, and retracts to land beside the other foot
        (+3..+6.5 rel) or a short step ahead (+6.5..+10.5 rel); the stance thigh
        is near upright (+0..+9 rel) at that contact; both settle to standing
        in 0.3-0.5 s."""
        rng, st = self.rng, self.stand
        other = 1 - leg
        sw = float(rng.uniform(0.36, 0.5))
        beside = rng.random() < 0.5
        hs_rel = rng.uniform(3.0, 6.5) if beside else rng.uniform(6.5, 10.5)
        drop = float(np.clip(self.s.stop_retraction_deg + rng.normal(0, 2.0), 6.5, 14.5))
        push = (last.contra + rng.uniform(1.0, 4.0)) if last.contra is not None else st + rng.uniform(-12.0, -4.0)
        if last_hs is not None:
            self._stance(leg, last_hs, to, ((0.45, st - 1 + rng.normal(0, 1.2)),))
            self.kp[leg].append((to, push))
        hs = to + sw
        self.kp[leg].append((to + rng.uniform(0.45, 0.62) * sw, st + hs_rel + drop))
        self.kp[leg].append((hs, st + hs_rel))
        self._pin(other, hs, st + rng.uniform(0.0, 9.0))
        self._contact(leg, to, hs, Mode.WALK, "stop_beside" if beside else "stop_ahead")
        self.label(to, Mode.WALK)
        end = hs + float(rng.uniform(0.3, 0.5))
        self.kp[other].append((end - 0.1, st))
        for lg in (0, 1):
            self.kp[lg].append((end, st))
        self.t = end


def _check_subject(s: Subject) -> None:
    if not (20.0 <= s.rate_hz <= 5000.0):
        raise ConfigError(f"rate_hz: {s.rate_hz} outside [20, 5000] Hz")
    if not (0.0 <= s.turn_prob <= 1.0):
        raise ConfigError(f"turn_prob: {s.turn_prob} outside [0, 1]")
    if not (0.0 <= s.fast_retraction_deg <= 20.0):
        raise ConfigError(f"fast_retraction_deg: {s.fast_retraction_deg} outside [0, 20] deg")
    if not (0.0 <= s.stop_retraction_deg <= 20.0):
        raise ConfigError(f"stop_retraction_deg: {s.stop_retraction_deg} outside [0, 20] deg")
    if not (-0.2 <= s.contact_bias_s <= 0.2):
        raise ConfigError(f"contact_bias_s: {s.contact_bias_s} outside [-0.2, 0.2] s")
    if not (0.0 <= s.contact_jitter_s <= 0.05):
        raise ConfigError(f"contact_jitter_s: {s.contact_jitter_s} outside [0, 0.05] s")


def simulate(
    course: Course | str = DEMO_COURSE,
    subject: Subject | None = None,
    seed: int = 0,
    rate_hz: float | None = None,
    name: str | None = None,
) -> Recording:
    """Walk ``course`` with ``subject`` and return the labelled recording.

    The same (course, subject, seed) always gives the same recording.
    """
    subj = subject or Subject()
    if rate_hz is not None:
        subj = replace(subj, rate_hz=float(rate_hz))
    _check_subject(subj)
    if isinstance(course, str):
        course = parse_course(course)
    rng = np.random.default_rng(seed)
    b = _Builder(subj, rng)
    human = subj.initiation or subj.stopping or subj.landings or subj.turn_prob > 0
    i = 0
    while i < len(course):
        kind, v = course[i]
        if kind == "stand":
            b.stand_for(v)
            i += 1
        elif kind == "sit":
            b.sit(v)
            i += 1
        else:
            steps: list[_Step] = []
            seg: list[int] = []
            while i < len(course) and course[i][0] not in ("stand", "sit"):
                k, n = course[i]
                steps += [_gait_step(k, subj, rng) for _ in range(int(n))]
                seg += [i] * int(n)
                i += 1
            if steps[-1].mode != Mode.WALK:  # always leave stairs onto level ground
                steps += [_gait_step("walk", subj, rng) for _ in range(2)]
                seg += [-1, -1]
            if human:
                steps = _humanise(steps, seg, subj, rng)
            b.gait(steps)
    b.stand_for(0.5)
    return _render(b, subj, rng, name or f"{subj.name}-seed{seed}")


def _interp(points: list[tuple[float, float]], t: np.ndarray) -> np.ndarray:
    pts = sorted(points)
    xs, ys = [pts[0][0]], [pts[0][1]]
    for x, y in pts[1:]:
        if x - xs[-1] < 1e-3:
            xs[-1], ys[-1] = x, y  # later point wins
        else:
            xs.append(x)
            ys.append(y)
    return PchipInterpolator(np.asarray(xs), np.asarray(ys), extrapolate=True)(np.clip(t, xs[0], xs[-1]))


def _shift_edges(offs: np.ndarray, ons: np.ndarray, s: Subject, rng: np.random.Generator):
    """Insole timing error: each toe-off and heel-strike edge moved by the bias
    plus its own jitter, keeping every swing >= 60 % of its true length and
    every stance >= 0.1 s."""
    m = len(offs)
    j = s.contact_jitter_s
    d = np.clip(rng.normal(0.0, j, (m, 2)), -2.5 * j, 2.5 * j) if j > 0 and m else np.zeros((m, 2))
    to = offs + s.contact_bias_s + d[:, 0]
    hs = ons + s.contact_bias_s + d[:, 1]
    for k in range(m):
        if k:
            to[k] = max(to[k], hs[k - 1] + 0.1)
        hs[k] = max(hs[k], to[k] + 0.6 * (ons[k] - offs[k]))
    return to, hs


def _render(b: _Builder, s: Subject, rng: np.random.Generator, name: str) -> Recording:
    dt = 1.0 / s.rate_hz
    n = int(b.t / dt) + 1
    t = np.arange(n) * dt
    theta = []
    for leg in (0, 1):
        true = _interp(b.kp[leg], t)
        sway = np.convolve(rng.normal(0, 1, n), np.ones(max(int(0.5 / dt), 1)), mode="same")
        sway *= 0.25 / max(np.std(sway), 1e-9)
        asym = s.asym_deg / 2 * (1 if leg else -1)
        theta.append(s.offset_deg + asym + s.rom_scale * true + sway + rng.normal(0, s.noise_deg, n))
    # foot contact envelopes
    env = []
    edges = []
    for leg in (0, 1):
        on = np.ones(n)
        offs = np.asarray(b.contact_off[leg], dtype=float)
        ons = np.asarray(b.contact_on[leg], dtype=float)
        if s.contact_bias_s != 0 or s.contact_jitter_s > 0:
            offs, ons = _shift_edges(offs, ons, s, rng)
        edges.append((offs, ons))
        for to, hs in zip(offs, ons):
            on[(t >= to) & (t < hs)] = 0.0
            # load acceptance after contact, push-off before toe-off
            m = (t >= hs) & (t < hs + 0.06)
            on[m] = np.minimum(on[m], (t[m] - hs) / 0.06)
            m = (t > to - 0.08) & (t < to)
            on[m] = np.minimum(on[m], (to - t[m]) / 0.08)
        env.append(np.clip(on, 0, 1))
    total = env[0] + env[1]
    seat_t, seat_v = zip(*sorted(b.seat))
    seat = np.interp(t, seat_t, seat_v)
    w = s.body_weight_n * (1 - seat)
    loads = []
    for leg in (0, 1):
        share = np.divide(env[leg], total, out=np.zeros(n), where=total > 1e-9)
        hump = 1 + 0.12 * np.sin(2 * np.pi * t / 0.55 + leg) * (share > 0.9)
        load = w * share * hump + rng.normal(0, s.load_noise_n, n)
        loads.append(np.maximum(load, 0.0))
    mode = np.full(n, int(Mode.WALK), dtype=np.int8)
    for tc, m in b.changes:
        mode[t >= tc] = int(m)
    steps = []
    for e in b.log:
        leg = 0 if e["leg"] == "left" else 1
        i = e["_i"]
        d = {k: v for k, v in e.items() if k != "_i"}
        d["t_to_load_s"] = float(edges[leg][0][i])
        d["t_hs_load_s"] = float(edges[leg][1][i])
        steps.append(d)
    return Recording(t, theta[0], theta[1], loads[0], loads[1], mode=mode, name=name, subject=s.name,
                     meta={"subject": s, "source": "synthetic", "steps": steps})
