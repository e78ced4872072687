"""Locomotion modes, transitions and the events that decide them."""

from __future__ import annotations

from enum import Enum, IntEnum
from typing import NamedTuple

__all__ = [
    "Mode",
    "EventKind",
    "Transition",
    "TRANSITIONS",
    "TransitionSpec",
    "transition_name",
    "Feature",
    "FEATURES_AT",
    "DEFAULT_GATES",
    "NEGATIVE_COST",
]


class Mode(IntEnum):
    """The four states of the machine (Cheng et al. 2021).

    Level walking, standing and ramps are all ``WALK``.  The integer values are
    the ids published on ROS (``lifecycle_msgs/State.id``) and stored in bags.
    """

    SIT = 0
    WALK = 1
    STAIR_ASCENT = 2
    STAIR_DESCENT = 3

    @property
    def label(self) -> str:
        """Lower-case name used in files, topics and YAML (``stair_ascent``)."""
        return self.name.lower()

    @classmethod
    def from_label(cls, label: str) -> "Mode":
        """Parse a label; raises ``ValueError`` naming the allowed labels."""
        try:
            return cls[label.strip().upper()]
        except KeyError:
            allowed = " ".join(m.label for m in cls)
            raise ValueError(f"unknown mode {label!r}; allowed: {allowed}") from None


class EventKind(IntEnum):
    """Gait events found per leg by the detector (:class:`transition_detector.detector.Detector`, per-leg state)."""

    MHF = 1  # maximum hip flexion during swing
    HS = 2  # heel strike (foot load rises through its contact threshold)
    CROSS = 4  # a sit crossing: the sit boundary (both feet loaded) or, standing up, the learnt seated angle


class TransitionSpec(NamedTuple):
    """One of the six classifiers: which event it runs at and on which feature."""

    source: Mode
    target: Mode
    event: EventKind
    feature: str  # "icf1" | "icf2" | "icf3"

    @property
    def name(self) -> str:
        return transition_name(self.source, self.target)


def transition_name(source: Mode, target: Mode) -> str:
    """``walk_to_stair_ascent`` style name of a transition."""
    return f"{source.label}_to_{target.label}"


#: The six transitions of the state machine, in the paper's order.
TRANSITIONS: tuple[TransitionSpec, ...] = (
    TransitionSpec(Mode.WALK, Mode.SIT, EventKind.CROSS, "icf3"),
    TransitionSpec(Mode.SIT, Mode.WALK, EventKind.CROSS, "icf3"),
    TransitionSpec(Mode.WALK, Mode.STAIR_ASCENT, EventKind.MHF, "icf1"),
    TransitionSpec(Mode.STAIR_ASCENT, Mode.WALK, EventKind.MHF, "icf1"),
    TransitionSpec(Mode.WALK, Mode.STAIR_DESCENT, EventKind.HS, "icf2"),
    TransitionSpec(Mode.STAIR_DESCENT, Mode.WALK, EventKind.HS, "icf2"),
)

FEATURE_UNITS = {"icf1": "deg", "icf2": "deg", "icf3": "deg/s", "contra_hs": "deg", "hs_angle": "deg",
                 "to_angle": "deg", "stance_min": "deg"}
FEATURE_DEFINITIONS = {
    "icf1": "thigh angle at maximum hip flexion (above the learnt standing angle)",
    "icf2": "thigh angle at the last maximum hip flexion minus thigh angle at heel strike",
    "icf3": "thigh angular velocity when the thigh crosses the sit boundary (sign = paper's ICF-3)",
    "contra_hs": "the other thigh's angle above its standing angle at this leg's heel strike, while the other "
                 "foot supports the body (undefined, so never a transition, when that foot is in the air)",
    "hs_angle": "this thigh's angle above its standing angle at its heel strike (a descent step lands with the "
                "thigh near vertical, a level step well forward)",
}

class Feature(str, Enum):
    """The features a classifier or a gate can read (:data:`FEATURE_DEFINITIONS`); equal to its name."""

    ICF1 = "icf1"
    ICF2 = "icf2"
    ICF3 = "icf3"
    CONTRA_HS = "contra_hs"
    HS_ANGLE = "hs_angle"


#: The features measured at each event: the first is the paper's; the rest can gate it (a box).
FEATURES_AT = {
    EventKind.MHF: (Feature.ICF1.value,),
    EventKind.HS: (Feature.ICF2.value, Feature.CONTRA_HS.value, Feature.HS_ANGLE.value),
    EventKind.CROSS: (Feature.ICF3.value,),
}

#: Gates the training adds by default (beyond the paper; docs/DESIGN.md, "Real wearers").
DEFAULT_GATES = {"walk_to_stair_descent": ("contra_hs",), "stair_descent_to_walk": ("hs_angle",)}

#: Weight of a false "transition" relative to a missed one, per transition, where they are not equal:
#: a false SD->W mid-flight is two false transitions (out and back in), a missed SD->W at the bottom step
#: is one step of delay (the level-step rule, ``level_contra_deg``, ends the descent at the next step);
#: the same holds for SA->W (``level_contra_ascent_deg``).  A false W->SD on level ground is two false
#: transitions (into descent assistance and back out), a missed one is one.
NEGATIVE_COST = {"stair_descent_to_walk": 4.0, "stair_ascent_to_walk": 4.0, "walk_to_stair_descent": 2.0}


class Transition(NamedTuple):
    """A detected transition, as returned by :meth:`Detector.update`.

    Attributes:
        source: mode before.
        target: mode after.
        t_s: time stamp (s) of the sample that caused it.
        leg: ``"left"`` or ``"right"``, the leg whose event decided.
        feature: ``icf1``/``icf2``/``icf3``.
        value: the feature value at the event.
        threshold: the decision boundary nearest to ``value``.
    """

    source: Mode
    target: Mode
    t_s: float
    leg: str
    feature: str
    value: float
    threshold: float

    @property
    def name(self) -> str:
        return transition_name(self.source, self.target)
