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
  the foot lands on the lower step (Riener et al. 2002);
* sitting: minimum-jerk sit-down and stand-up between a standing angle of
  2-8 deg and a seated angle of 60-90 deg (seat height), feet loaded.

Foot loads are the body weight shared between the feet in contact (with load
acceptance and push-off ramps), reduced to ~25 % while seated.  Misalignment
of the orthosis joints is a range-of-motion scale and an offset applied to the
measured angle (Orhan et al., the paper's eWalk failure case).

Labelling rule (the observer's ground truth): a transition's label time is
the onset of the first movement that belongs to the new mode -- the toe-off
that starts the first swing onto or off the stairs, or the start of the
sit-down / stand-up motion.  Standing, level walking and ramps are ``walk``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np
from scipy.interpolate import PchipInterpolator

from .errors import ConfigError
from .modes import Mode
from .recording import Recording

__all__ = ["Subject", "sample_subject", "population", "Course", "parse_course", "DEMO_COURSE",
           "random_course", "simulate", "G"]

G = 9.81

#: The scripted demo course: every one of the six transitions, ramps and speed changes.
DEMO_COURSE = (
    "stand:2,sit:4,walk:6,stairs_up:8,walk:6,ramp_up:6,ramp_down:6,walk_fast:6,"
    "stairs_down:8,walk:4,walk_slow:4,stand:1.5,sit:3,stand:1.5"
)

SEGMENTS = ("stand", "sit", "walk", "walk_slow", "walk_fast", "ramp_up", "ramp_down", "stairs_up", "stairs_down")


@dataclass(frozen=True)
class Subject:
    """A virtual wearer.  Angles in degrees, masses in kg, rates in Hz."""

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

    @property
    def body_weight_n(self) -> float:
        return self.body_mass_kg * G


def sample_subject(rng: np.random.Generator, name: str, rate_hz: float | None = None) -> Subject:
    """Draw one subject from the population (truncated, plausible ranges)."""

    def tn(mean, sd, lo, hi):
        return float(np.clip(rng.normal(mean, sd), lo, hi))

    return Subject(
        name=name,
        body_mass_kg=tn(72, 12, 50, 110),
        cadence_scale=tn(1.0, 0.06, 0.88, 1.15),
        rom_scale=tn(0.95, 0.05, 0.85, 1.05),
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


def population(n: int, seed: int, rate_hz: float | None = None, prefix: str = "S") -> list[Subject]:
    rng = np.random.default_rng(seed)
    return [sample_subject(rng, f"{prefix}{seed:03d}-{i:02d}", rate_hz) for i in range(n)]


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
        return _Step(Mode.WALK, T, 0.39, jit(peak), float(np.clip(rng.normal(0.72, 0.04), 0.6, 0.85)),
                     jit(peak - drop, 0.8), ((0.45, jit(4)), (0.9, jit(low))), jit(low + 4))
    if kind == "stairs_up":
        peak = subj.stair_peak_deg
        T = 1.3 * subj.cadence_scale * (1 + rng.normal(0, var))
        return _Step(Mode.STAIR_ASCENT, T, 0.38, jit(peak), float(np.clip(rng.normal(0.72, 0.05), 0.6, 0.86)),
                     jit(peak - 3, 0.8), ((0.5, jit(25)), (0.9, jit(1))), jit(6))
    if kind == "stairs_down":
        hs = 10.0
        T = 1.15 * subj.cadence_scale * (1 + rng.normal(0, var))
        return _Step(Mode.STAIR_DESCENT, T, 0.40, jit(hs + subj.descent_drop_deg),
                     float(np.clip(rng.normal(0.45, 0.05), 0.35, 0.55)), jit(hs, 0.8),
                     ((0.4, jit(5)), (0.85, jit(18))), jit(22))
    raise ConfigError(f"not a gait segment: {kind}")


def _min_jerk(u: np.ndarray) -> np.ndarray:
    return 10 * u**3 - 15 * u**4 + 6 * u**5


class _Builder:
    def __init__(self, subj: Subject, rng: np.random.Generator) -> None:
        self.s = subj
        self.rng = rng
        self.t = 0.0
        self.kp = ([], [])  # per leg (t, deg), true angles
        self.contact_off = ([], [])  # per leg toe-off times
        self.contact_on = ([], [])  # per leg heel-strike times
        self.seat = [(0.0, 0.0)]  # (t, fraction of weight on the seat)
        self.changes: list[tuple[float, Mode]] = []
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
        for leg in (0, 1):
            lag = 0.0 if leg == 0 else float(rng.uniform(-0.06, 0.06))
            for ui, m in zip(u[1:], _min_jerk(u[1:])):
                self.kp[leg].append((t2 + max(ui * d2 + lag, 0.01), seat[leg] + (self.stand - seat[leg]) * m))
        self.seat += [(t2, share), (t2 + 0.45 * d2, 0.0)]
        self.t = t2 + d2 + 0.1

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
                st = to - last_hs[leg]
                for frac, th in p.stance:
                    self.kp[leg].append((last_hs[leg] + frac * st, th))
                self.kp[leg].append((to, p.to))
            elif k > 0:  # trailing leg's first push-off after standing
                self.kp[leg].append((to - 0.15, self.stand - 3))
                self.kp[leg].append((to, p.to * 0.5))
            if k == 0:
                self.kp[leg].append((to, self.stand))
            started[leg] = True
            peak = p.peak if k > 0 else 0.85 * p.peak
            self.kp[leg].append((to + p.peak_frac * sw, peak))
            hs = to + sw
            self.kp[leg].append((hs, p.hs))
            self.contact_off[leg].append(to)
            self.contact_on[leg].append(hs)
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
        sw = 0.36
        if last_hs[leg] is not None:
            self.kp[leg].append((to, steps[-1].to))
        self.kp[leg].append((to + 0.55 * sw, self.stand + 10 + rng.normal(0, 1)))
        self.kp[leg].append((to + sw, self.stand + 5))
        self.contact_off[leg].append(to)
        self.contact_on[leg].append(to + sw)
        self.label(to, Mode.WALK)
        end = to + sw + 0.35
        self.kp[other].append((end - 0.1, self.stand))
        for lg in (0, 1):
            self.kp[lg].append((end, self.stand))
        self.t = end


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
    if not (20.0 <= subj.rate_hz <= 5000.0):
        raise ConfigError(f"rate_hz: {subj.rate_hz} outside [20, 5000] Hz")
    if isinstance(course, str):
        course = parse_course(course)
    rng = np.random.default_rng(seed)
    b = _Builder(subj, rng)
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
            while i < len(course) and course[i][0] not in ("stand", "sit"):
                k, n = course[i]
                steps += [_gait_step(k, subj, rng) for _ in range(int(n))]
                i += 1
            if steps[-1].mode != Mode.WALK:  # always leave stairs onto level ground
                steps += [_gait_step("walk", subj, rng) for _ in range(2)]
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
    for leg in (0, 1):
        on = np.ones(n)
        offs = np.asarray(b.contact_off[leg])
        ons = np.asarray(b.contact_on[leg])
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
    return Recording(t, theta[0], theta[1], loads[0], loads[1], mode=mode, name=name, subject=s.name,
                     meta={"subject": s, "source": "synthetic"})
