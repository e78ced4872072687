"""Validated, frozen detector configuration built from YAML or ROS parameters.

Every time constant is in seconds, every angle in degrees, every load in
newtons, so one configuration serves 50 Hz, 200 Hz and 1 kHz input.
"""

from __future__ import annotations

import enum
import math
import os
import sys
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping, NamedTuple, Sequence

import yaml

from .errors import ConfigError
from .modes import FEATURES_AT, TRANSITIONS

__all__ = [
    "Algorithm",
    "EventConfig",
    "ClassifierConfig",
    "DetectorConfig",
    "PARAMETERS",
    "ParamSpec",
    "default_config_path",
    "load_config",
]

class Algorithm(str, enum.Enum):
    """Who made a classifier's intervals: one of the paper's six scikit-learn models, or a person."""

    LOGISTIC_REGRESSION = "logistic_regression"
    LINEAR_SVM = "linear_svm"
    KNN = "knn"
    NAIVE_BAYES = "naive_bayes"
    RANDOM_FOREST = "random_forest"
    GRADIENT_BOOSTING = "gradient_boosting"
    MANUAL = "manual"


#: The algorithm names, as a thresholds file spells them.
ALGORITHMS = tuple(a.value for a in Algorithm)


class ParamSpec(NamedTuple):
    """A scalar detector parameter: default, allowed closed range and meaning."""

    default: float
    lo: float
    hi: float
    unit: str
    description: str


#: Every scalar parameter of the event detector and state machine.  The ROS
#: detector node declares these with the same ranges and descriptions.
PARAMETERS: dict[str, ParamSpec] = {
    "velocity_tau_s": ParamSpec(
        0.01, 0.001, 0.2, "s",
        "time constant of each of the two first-order low-pass stages used to differentiate "
        "the thigh angle; the velocity lags by about 2*tau",
    ),
    "contact_on_n": ParamSpec(
        40.0, 1.0, 2000.0, "N", "foot load at or above which a swinging foot is in contact (heel strike)"
    ),
    "contact_off_n": ParamSpec(
        20.0, 0.0, 2000.0, "N", "foot load below which a loaded foot leaves contact (toe-off); < contact_on_n"
    ),
    "min_swing_s": ParamSpec(0.15, 0.0, 2.0, "s", "shortest swing that ends in a heel strike"),
    "min_stance_s": ParamSpec(0.08, 0.0, 2.0, "s", "shortest contact before a toe-off is accepted"),
    "mhf_min_velocity_dps": ParamSpec(
        20.0, 0.0, 1000.0, "deg/s", "flexion velocity the swing must exceed before its maximum counts"
    ),
    "sit_boundary_deg": ParamSpec(
        35.0, 10.0, 85.0, "deg", "thigh angle whose crossing (both feet loaded) is the sit event; once the "
        "wearer's standing angle is learnt, it stands as far above that angle as above standing_default_deg "
        "(times the adaptation scale)"
    ),
    "sit_hysteresis_deg": ParamSpec(
        3.0, 0.0, 20.0, "deg", "the thigh must leave the boundary by this much before it can cross again"
    ),
    "sit_min_double_support_s": ParamSpec(
        0.3, 0.0, 5.0, "s",
        "both feet must have been in contact this long for a boundary crossing to count (walking's double "
        "support is shorter; sitting down and standing up start from longer)",
    ),
    "max_gap_s": ParamSpec(
        0.25, 0.001, 10.0, "s",
        "a longer gap between samples makes the mode stale and restarts the events (a shorter one is bridged: "
        "at most a quarter stride is missing, and the stride's events still read)"
    ),
    "resync_s": ParamSpec(
        0.3, 0.0, 10.0, "s", "continuous valid data needed after a gap before the mode is fresh again"
    ),
    "standing_reference": ParamSpec(
        1.0, 0.0, 1.0, "flag",
        "1: ICF-1 is the peak flexion above the wearer's standing thigh angle, learnt online during quiet "
        "standing (removes joint-zero/homing offsets); 0: the paper's absolute angle",
    ),
    "standing_default_deg": ParamSpec(
        5.0, -30.0, 30.0, "deg", "standing thigh angle assumed until the wearer has stood still once"
    ),
    "standing_quiet_dps": ParamSpec(
        30.0, 0.5, 200.0, "deg/s", "both thighs slower than this, both feet loaded = quiet standing"
    ),
    "standing_hold_s": ParamSpec(0.5, 0.0, 10.0, "s", "quiet standing must last this long before it is learnt"),
    "standing_tau_s": ParamSpec(2.0, 0.05, 120.0, "s", "time constant of the standing-angle estimate"),
    "standing_ends_stairs": ParamSpec(
        1.0, 0.0, 1.0, "flag",
        "1: quiet standing (as for standing_hold_s) in stair ascent or descent returns the mode to walk "
        "(beyond the paper: bounds a false or late stair mode to the next stop); 0: off",
    ),
    "load_negative_tolerance_n": ParamSpec(
        5.0, 0.0, 100.0, "N", "negative loads are read as 0; below minus this they also name the insole's zero offset "
        "(fault insole_<leg>_negative)"
    ),
    # -- beyond the paper: robustness on real wearers (docs/DESIGN.md, "Real wearers") --
    "one_step_rule": ParamSpec(
        1.0, 0.0, 1.0, "flag",
        "1: after a transition, a gait event decides again only if its swing began after that transition (one "
        "step in the new mode: no SA->W and W->SD on the same step off the top stair); 0: off",
    ),
    "descent_icf2_exit": ParamSpec(
        0.0, 0.0, 1.0, "flag",
        "1: the paper's SD->W (ICF-2 at heel strike) ends stair descent; 0: stair descent ends at the first "
        "heel strike whose other thigh trails behind (level_contra_deg) or at quiet standing. The first floor step "
        "is a descent step to the thigh, and a contact seen early shrinks every descent step's ICF-2 to a floor "
        "step's: the paper's exit then fires mid-flight (docs/DESIGN.md, \"Real wearers\"). Where the level step "
        "cannot judge (an insole dead, or the other foot reading airborne at this heel strike), or where the "
        "trailing thigh is at or behind standing (off the stairs), the paper's exit is used either way",
    ),
    "descent_confirm_s": ParamSpec(
        0.6, 0.0, 2.0, "s",
        "W->SD that meets its cuts at a heel strike fires at the other foot's toe-off if that comes within this "
        "long (the trailing foot leaves the upper step: the descent goes on); a stopping step, after which both "
        "feet stay down, never fires. The transition is stamped at that toe-off, the start of the first swing "
        "the descent assistance changes. With the other insole dead, its toe-off is read from its thigh (flexed 2 "
        "deg above its angle at the heel strike); 0: always at the heel strike (the paper)",
    ),
    "level_contra_deg": ParamSpec(
        -5.0, -60.0, 60.0, "deg",
        "in stair descent, a heel strike with the other thigh this far or more behind its standing angle (the "
        "trailing foot no longer on a higher step: a level step) returns to walk, whatever ICF-2 says (a late "
        "exit when the paper's SD->W missed the bottom step); -60 = off",
    ),
    "level_contra_ascent_deg": ParamSpec(
        -11.0, -60.0, 60.0, "deg",
        "the same in stair ascent (the trailing thigh on a stair is at most ~8 deg behind standing, on level "
        "ground 14+); 4 deg below it is also the stance_min cut that ends an ascent while one foot's heel strikes "
        "go unseen (a dead insole), and in the double support after a landing while the trailing thigh still goes "
        "back at 60 deg/s or faster; -60 = off",
    ),
    "ascent_hs_angle_deg": ParamSpec(
        32.0, 0.0, 90.0, "deg",
        "in walk, a heel strike that lands like a stair step ends walking: the thigh still flexed this far above "
        "standing (a level step lands at 15-25), the other thigh not behind (-6 deg or more: it stands on the step "
        "below), and the swing's ICF-1 within stair_hysteresis_deg of the W->SA cut (a low stair swing the "
        "paper's W->SA missed by a few degrees); only after a heel strike with the other thigh behind since the "
        "last transition; 90 = off",
    ),
    "ascent_other_max_dps": ParamSpec(
        0.0, -100.0, 5000.0, "deg/s",
        "W->SA at a swing's flexion peak only while the other foot is down (or its insole dead) and its thigh "
        "moves no faster forward than this (its velocity low-passed over 0.05 s): a stair swing peaks while the "
        "other leg lifts the body from the step below, its thigh extending; a level step's peak read at its "
        "landing finds the other foot off or its thigh swinging forward, and a descent's stance thigh flexes as "
        "the body is lowered (a stair swing refused so is still caught at its landing, ascent_hs_angle_deg); "
        "on, a peak within 8 deg of the W->SA cut also needs that thigh, if it stands 1 deg or more behind "
        "standing (a stance on the level), going back no faster than 120 deg/s (a stance thigh turns with the "
        "body's forward speed: 19-90 deg/s at a first stair swing's peak, 110 at most in harder synthetic stairs, "
        "165-250 in fast level walking); "
        "5000 = off",
    ),
    "stair_hysteresis_deg": ParamSpec(
        3.0, 0.0, 30.0, "deg",
        "a stair exit on the paper's feature (SA->W on ICF-1, SD->W on ICF-2) also needs the feature this far "
        "on the walking side of the entry cut (no flip-flop of one noisy feature around one cut); the W->SA cut "
        "less this also opens the stair step's ICF-1 window (ascent_hs_angle_deg)",
    ),
    "sit_max_split_deg": ParamSpec(
        20.0, 1.0, 90.0, "deg",
        "a sit crossing counts only while the two thighs are within this of each other (sitting moves both "
        "thighs together; a swing moves one)",
    ),
    "sit_max_rate_dps": ParamSpec(
        250.0, 10.0, 5000.0, "deg/s",
        "a sit crossing faster than this is not a sit-down or stand-up (a swing crosses at 300+ deg/s)",
    ),
    "sit_onset_deg": ParamSpec(
        15.0, 0.0, 90.0, "deg",
        "sit-down event before the sit boundary: both thighs flexed this far above the standing angles learnt "
        "(standing_reference), together and both flexing, feet planted for sit_min_double_support_s (0: off, "
        "only the boundary crossing)",
    ),
    "stand_rise_deg": ParamSpec(
        8.0, 0.0, 40.0, "deg",
        "stand-up event: the thigh falls this far below the wearer's seated angle, learnt while seated "
        "(0: off, only the sit boundary crossing)",
    ),
    "seated_tau_s": ParamSpec(0.5, 0.05, 60.0, "s", "time constant of the seated-angle estimate"),
    "posture_mode": ParamSpec(
        1.0, 0.0, 1.0, "flag",
        "1: at start and after a stale gap the mode comes from posture (both thighs past the sit boundary = "
        "sit, else walk); 0: the initial mode, kept across gaps",
    ),
    "max_thigh_rate_dps": ParamSpec(
        1500.0, 100.0, 100000.0, "deg/s",
        "a thigh faster than this between two samples is an encoder spike: the sample is dropped and counted",
    ),
    "max_jump_s": ParamSpec(
        10.0, 0.01, 1e6, "s",
        "a stamp this far past the previous one (or before it) is a clock fault: rejected and counted unless "
        "the next samples continue from it, then it is a gap",
    ),
    "fault_window_s": ParamSpec(
        1.2, 0.2, 30.0, "s",
        "an insole whose load stays within fault_load_tol_n this long while its thigh swings (flexes by "
        "fault_thigh_range_deg from its lowest angle) and the other foot's load changes is stuck (or dead at zero); "
        "at a loaded value 0.4 s (or this, if shorter) is enough: a loaded foot cannot swing",
    ),
    "fault_load_tol_n": ParamSpec(
        2.0, 0.0, 100.0, "N",
        "load change that proves a loaded insole alive; an unloaded insole is proven alive only by a contact "
        "(contact_on_n), so noise on a dead line is not life"
    ),
    "fault_thigh_range_deg": ParamSpec(
        20.0, 1.0, 180.0, "deg", "flexion from the thigh's lowest angle (a swing) that must move a live insole"
    ),
    "fault_hold_s": ParamSpec(2.0, 0.0, 60.0, "s", "a transient fault (spike, dropout, clock) stays reported this long"),
    "adapt_min_strides": ParamSpec(
        20.0, 0.0, 512.0, "strides",
        "per-wearer adaptation: level-walking strides needed before the cuts adapt to the wearer's range of motion; "
        "ICF-1/ICF-2 alone from half as many, 10 at least (0: off)",
    ),
    "adapt_nominal_rom_deg": ParamSpec(
        44.0, 5.0, 120.0, "deg",
        "thigh range of motion per level stride of the population the shipped cuts were trained on (median "
        "43 deg; real level walking: 35-43 deg median per Camargo trial, kept clear by adapt_margin)"
    ),
    "adapt_min_scale": ParamSpec(
        0.5, 0.1, 1.0, "-", "the cuts shrink at most to this fraction (misalignment shrinking the range of motion)"
    ),
    "adapt_margin": ParamSpec(
        0.25, 0.0, 1.0, "-",
        "adapted cuts keep the wearer's own level steps (95th percentile) this fraction of the cut below them",
    ),
}

#: Keys that are on/off switches (unit ``flag``): 0/1 in the core, ``true``/``false`` accepted in YAML.
FLAGS = tuple(k for k, spec in PARAMETERS.items() if spec.unit == "flag")


def _check_scalar(section: str, key: str, value: Any) -> float:
    spec = PARAMETERS[key]
    if isinstance(value, bool) and key in FLAGS:
        return float(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(
            f"{section}.{key}: expected a number in [{spec.lo}, {spec.hi}] {spec.unit}, got {value!r}"
        )
    v = float(value)
    if not (spec.lo <= v <= spec.hi):  # also rejects NaN
        raise ConfigError(f"{section}.{key}: {v} is outside the allowed range [{spec.lo}, {spec.hi}] {spec.unit}")
    return v


@dataclass(frozen=True)
class EventConfig:
    """Parameters of the per-leg event detector and the sit crossing."""

    velocity_tau_s: float = PARAMETERS["velocity_tau_s"].default
    contact_on_n: float = PARAMETERS["contact_on_n"].default
    contact_off_n: float = PARAMETERS["contact_off_n"].default
    min_swing_s: float = PARAMETERS["min_swing_s"].default
    min_stance_s: float = PARAMETERS["min_stance_s"].default
    mhf_min_velocity_dps: float = PARAMETERS["mhf_min_velocity_dps"].default
    sit_boundary_deg: float = PARAMETERS["sit_boundary_deg"].default
    sit_hysteresis_deg: float = PARAMETERS["sit_hysteresis_deg"].default
    sit_min_double_support_s: float = PARAMETERS["sit_min_double_support_s"].default
    max_gap_s: float = PARAMETERS["max_gap_s"].default
    resync_s: float = PARAMETERS["resync_s"].default
    standing_reference: float = PARAMETERS["standing_reference"].default
    standing_default_deg: float = PARAMETERS["standing_default_deg"].default
    standing_quiet_dps: float = PARAMETERS["standing_quiet_dps"].default
    standing_hold_s: float = PARAMETERS["standing_hold_s"].default
    standing_tau_s: float = PARAMETERS["standing_tau_s"].default
    standing_ends_stairs: float = PARAMETERS["standing_ends_stairs"].default
    load_negative_tolerance_n: float = PARAMETERS["load_negative_tolerance_n"].default
    one_step_rule: float = PARAMETERS["one_step_rule"].default
    descent_icf2_exit: float = PARAMETERS["descent_icf2_exit"].default
    descent_confirm_s: float = PARAMETERS["descent_confirm_s"].default
    level_contra_deg: float = PARAMETERS["level_contra_deg"].default
    level_contra_ascent_deg: float = PARAMETERS["level_contra_ascent_deg"].default
    ascent_hs_angle_deg: float = PARAMETERS["ascent_hs_angle_deg"].default
    ascent_other_max_dps: float = PARAMETERS["ascent_other_max_dps"].default
    stair_hysteresis_deg: float = PARAMETERS["stair_hysteresis_deg"].default
    sit_max_split_deg: float = PARAMETERS["sit_max_split_deg"].default
    sit_max_rate_dps: float = PARAMETERS["sit_max_rate_dps"].default
    sit_onset_deg: float = PARAMETERS["sit_onset_deg"].default
    stand_rise_deg: float = PARAMETERS["stand_rise_deg"].default
    seated_tau_s: float = PARAMETERS["seated_tau_s"].default
    posture_mode: float = PARAMETERS["posture_mode"].default
    max_thigh_rate_dps: float = PARAMETERS["max_thigh_rate_dps"].default
    max_jump_s: float = PARAMETERS["max_jump_s"].default
    fault_window_s: float = PARAMETERS["fault_window_s"].default
    fault_load_tol_n: float = PARAMETERS["fault_load_tol_n"].default
    fault_thigh_range_deg: float = PARAMETERS["fault_thigh_range_deg"].default
    fault_hold_s: float = PARAMETERS["fault_hold_s"].default
    adapt_min_strides: float = PARAMETERS["adapt_min_strides"].default
    adapt_nominal_rom_deg: float = PARAMETERS["adapt_nominal_rom_deg"].default
    adapt_min_scale: float = PARAMETERS["adapt_min_scale"].default
    adapt_margin: float = PARAMETERS["adapt_margin"].default

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, _check_scalar("detector", f.name, getattr(self, f.name)))
        for key in FLAGS:
            if getattr(self, key) not in (0.0, 1.0):
                raise ConfigError(f"detector.{key}: {getattr(self, key)} must be 0 or 1")
        if self.contact_off_n >= self.contact_on_n:
            raise ConfigError(
                f"detector.contact_off_n: {self.contact_off_n} must be below contact_on_n ({self.contact_on_n})"
            )

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any] | None, section: str = "detector") -> "EventConfig":
        if data is not None and not isinstance(data, Mapping):
            raise ConfigError(f"{section}: must be a mapping of parameter to value, got {type(data).__name__}")
        data = dict(data or {})
        unknown = sorted(set(data) - set(PARAMETERS))
        if unknown:
            raise ConfigError(f"{section}.{unknown[0]}: unknown key; allowed: {', '.join(PARAMETERS)}")
        return cls(**data)


@dataclass(frozen=True)
class ClassifierConfig:
    """One transition's deployed decision: the feature is 'in' any interval.

    Intervals are half-open ``(lo, hi]``; ``-inf``/``inf`` are allowed ends.
    ``model`` is the path of the trained scikit-learn estimator (joblib) that
    the ``model`` back end loads; the intervals are derived from it.
    """

    name: str
    intervals: tuple[tuple[float, float], ...]
    algorithm: str = "manual"
    model: str | None = None
    feature: str | None = None
    #: further 1-D cuts on other features of the same event, all required (a box)
    gates: tuple["ClassifierConfig", ...] = ()
    sha256: str | None = None

    def __post_init__(self) -> None:
        key = f"classifiers.{self.name}"
        if not isinstance(self.algorithm, str):
            raise ConfigError(f"{key}.algorithm: expected a name, got {self.algorithm!r}")
        if self.model is not None and not isinstance(self.model, str):
            raise ConfigError(f"{key}.model: expected a file name, got {self.model!r}")
        if self.sha256 is not None and not (isinstance(self.sha256, str) and len(self.sha256) == 64):
            raise ConfigError(f"{key}.sha256: expected 64 hex digits, got {self.sha256!r}")
        if not isinstance(self.intervals, (tuple, list)):
            raise ConfigError(f"{key}.intervals: expected a list of [lo, hi] pairs, got {self.intervals!r}")
        if self.algorithm not in ALGORITHMS:
            raise ConfigError(f"{key}.algorithm: {self.algorithm!r} unknown; allowed: {', '.join(ALGORITHMS)}")
        if not self.intervals:
            raise ConfigError(f"{key}.intervals: at least one (lo, hi] interval is required")
        prev_hi = -math.inf
        clean = []
        for i, iv in enumerate(self.intervals):
            try:
                lo, hi = (float(v) for v in iv)
            except (TypeError, ValueError, OverflowError):
                raise ConfigError(f"{key}.intervals[{i}]: expected [lo, hi] numbers, got {iv!r}") from None
            if math.isnan(lo) or math.isnan(hi) or not lo < hi:
                raise ConfigError(f"{key}.intervals[{i}]: need lo < hi, got [{lo}, {hi}]")
            if lo < prev_hi:
                raise ConfigError(f"{key}.intervals[{i}]: intervals must be sorted and disjoint")
            prev_hi = hi
            clean.append((lo, hi))
        object.__setattr__(self, "intervals", tuple(clean))

    def cut_ends(self) -> tuple[float, ...]:
        """The finite interval ends, in order: the cuts."""
        return tuple(v for iv in self.intervals for v in iv if math.isfinite(v))

    def nearest_threshold(self, x: float) -> float:
        """The finite interval end nearest to ``x`` (the cut that decided)."""
        return nearest_end(self.cut_ends(), x)


def nearest_end(ends: Sequence[float], x: float) -> float:
    """The end nearest to ``x``, the first of equals (the first end when ``x`` is NaN), as ``min`` picks;
    NaN if there are none.  The detector calls it on ends built once per rule."""
    if not ends:
        return math.nan
    best = ends[0]
    gap = abs(best - x)
    for v in ends[1:]:
        d = abs(v - x)
        if d < gap:
            best, gap = v, d
    return best


@dataclass(frozen=True)
class DetectorConfig:
    """Everything a :class:`~transition_detector.Detector` needs."""

    events: EventConfig = field(default_factory=EventConfig)
    classifiers: Mapping[str, ClassifierConfig] = field(default_factory=dict)
    source: str = "<defaults>"

    def __post_init__(self) -> None:
        names = {t.name for t in TRANSITIONS}
        missing = sorted(names - set(self.classifiers))
        if missing:
            raise ConfigError(f"classifiers.{missing[0]}: missing; every transition needs one ({', '.join(sorted(names))})")
        extra = sorted(set(self.classifiers) - names)
        if extra:
            raise ConfigError(f"classifiers.{extra[0]}: unknown transition; allowed: {', '.join(sorted(names))}")

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], source: str = "<mapping>", base_dir: Path | None = None) -> "DetectorConfig":
        if not isinstance(data, Mapping):
            raise ConfigError(f"{source}: top level must be a mapping with 'detector' and 'classifiers'")
        unknown = sorted(set(data) - {"detector", "classifiers", "training"})
        if unknown:
            raise ConfigError(f"{unknown[0]}: unknown top-level key in {source}; allowed: detector, classifiers, training")
        events = EventConfig.from_mapping(data.get("detector"))
        raw = data.get("classifiers") or {}
        if not isinstance(raw, Mapping):
            raise ConfigError("classifiers: must be a mapping of transition name to classifier")
        classifiers = {}
        for name, c in raw.items():
            classifiers[name] = _classifier_from_mapping(str(name), c, base_dir)
        return cls(events=events, classifiers=classifiers, source=source)


_CLASSIFIER_KEYS = {"intervals", "algorithm", "model", "feature", "validation_score", "gates", "sha256", "moved"}


def _classifier_from_mapping(name: str, c: Any, base_dir: Path | None, gate_of: str | None = None) -> ClassifierConfig:
    """One ``classifiers:`` entry (or one of its ``gates:``), checked key by key."""
    key = f"classifiers.{gate_of}.gates.{name}" if gate_of else f"classifiers.{name}"
    if not isinstance(c, Mapping):
        raise ConfigError(f"{key}: must be a mapping with 'intervals'")
    bad = sorted(set(c) - _CLASSIFIER_KEYS)
    if bad:
        raise ConfigError(f"{key}.{bad[0]}: unknown key")
    spec = {t.name: t for t in TRANSITIONS}.get(gate_of or name)
    feature = c.get("feature")
    if feature is not None and not isinstance(feature, str):
        raise ConfigError(f"{key}.feature: expected a feature name, got {feature!r}")
    if spec is not None and gate_of is None and feature is not None and feature != spec.feature:
        raise ConfigError(f"{key}.feature: {feature!r}; this transition is decided on {spec.feature!r}")
    if spec is not None and gate_of is not None:
        allowed = FEATURES_AT[spec.event]
        if feature not in allowed:
            raise ConfigError(f"{key}.feature: {feature!r} is not measured at this transition's event; "
                              f"allowed: {', '.join(allowed)}")
    model = c.get("model")
    if model is not None:
        if not isinstance(model, str) or not model:
            raise ConfigError(f"{key}.model: expected a file name, got {model!r}")
        rel = Path(model)
        # a model file is code (a pickle): only files beside the thresholds file are loaded
        if rel.is_absolute() or ".." in rel.parts:
            raise ConfigError(f"{key}.model: {model!r} must be a path relative to the thresholds file, "
                              "inside its folder (a model file is code and is loaded only from there)")
        if base_dir is not None:
            model = str(base_dir / rel)
    raw_gates = c.get("gates") or []
    if isinstance(raw_gates, Mapping):
        raw_gates = [dict(g, feature=g.get("feature", k)) if isinstance(g, Mapping) else g
                     for k, g in raw_gates.items()]
    if not isinstance(raw_gates, (list, tuple)):
        raise ConfigError(f"{key}.gates: expected a list of classifiers, got {raw_gates!r}")
    if gate_of is not None and raw_gates:
        raise ConfigError(f"{key}.gates: a gate has no gates of its own")
    gates = tuple(_classifier_from_mapping(str(i), g, base_dir, gate_of=name) for i, g in enumerate(raw_gates))
    ivs = c.get("intervals")
    if not isinstance(ivs, (list, tuple)):
        raise ConfigError(f"{key}.intervals: expected a list of [lo, hi] pairs, got {ivs!r}")
    return ClassifierConfig(
        name=f"{gate_of}.{feature}" if gate_of else name,
        intervals=tuple(tuple(iv) if isinstance(iv, (list, tuple)) else iv for iv in ivs),
        algorithm=c.get("algorithm", "manual"),
        model=model,
        feature=feature if feature is not None else (spec.feature if spec else None),
        gates=gates,
        sha256=c.get("sha256"),
    )


def config_dir() -> Path:
    """The packaged ``config/`` folder.

    Looked up in the source tree (editable install), then in the install
    prefix's ``share/transition_detector/config`` (pip or colcon install).
    """
    here = Path(__file__).resolve()
    candidates = [here.parents[1] / "config"]
    if len(here.parents) > 4:  # <prefix>/lib/pythonX.Y/site-packages/transition_detector/config.py
        candidates.append(here.parents[4] / "share" / "transition_detector" / "config")
    candidates.append(Path(sys.prefix) / "share" / "transition_detector" / "config")
    for c in candidates:
        if (c / "thresholds.yaml").is_file():
            return c
    raise ConfigError(
        "packaged config/thresholds.yaml not found (looked in "
        + ", ".join(str(c) for c in candidates) + "); pass a path explicitly"
    )


def default_config_path() -> Path:
    """The packaged thresholds file (``config/thresholds.yaml``)."""
    return config_dir() / "thresholds.yaml"


def load_config(path: str | os.PathLike | None = None, overrides: Mapping[str, Any] | None = None) -> DetectorConfig:
    """Read a thresholds YAML (None = packaged defaults), with detector overrides."""
    p = Path(path) if path is not None else default_config_path()
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise ConfigError(f"{p}: cannot read config: {err.strerror}") from err
    except UnicodeDecodeError as err:
        raise ConfigError(f"{p}: not a UTF-8 text file ({err.reason} at byte {err.start})") from err
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise ConfigError(f"{p}: not valid YAML: {err}") from err
    if overrides:
        if not isinstance(data, Mapping):
            raise ConfigError(f"{p}: top level must be a mapping with 'detector' and 'classifiers'")
        data = dict(data)
        det = data.get("detector") or {}
        if not isinstance(det, Mapping):
            raise ConfigError(f"{p}: detector: must be a mapping of parameter to value")
        data["detector"] = {**det, **overrides}
    return DetectorConfig.from_mapping(data, source=str(p), base_dir=p.parent)
