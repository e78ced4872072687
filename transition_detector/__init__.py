"""Real-time locomotion-mode transition detection for a hip exoskeleton.

The core has no ROS in it and never reads a clock::

    from transition_detector import Detector
    det = Detector.from_yaml()            # packaged thresholds, threshold back end
    tr = det.update(t_s, thigh_left_deg, thigh_right_deg, load_left_n, load_right_n)
    if tr is not None:
        print(tr.source.label, "->", tr.target.label, "at", tr.t_s)
"""

from .config import DetectorConfig, EventConfig, ClassifierConfig, load_config, default_config_path
from .detector import Detector, REJECT_REASONS
from .errors import ConfigError, RecordingError, TransitionDetectorError
from .modes import Mode, EventKind, Transition, TRANSITIONS, TransitionSpec, transition_name
from .recording import Recording, LabelChange, read_csv, write_csv

__all__ = [
    "Detector",
    "DetectorConfig",
    "EventConfig",
    "ClassifierConfig",
    "load_config",
    "default_config_path",
    "REJECT_REASONS",
    "ConfigError",
    "RecordingError",
    "TransitionDetectorError",
    "Mode",
    "EventKind",
    "Transition",
    "TRANSITIONS",
    "TransitionSpec",
    "transition_name",
    "Recording",
    "LabelChange",
    "read_csv",
    "write_csv",
]

__version__ = "0.1.0"
