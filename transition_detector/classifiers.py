"""The two interchangeable classifier back ends.

``threshold``: the deployed form, plain comparisons on the 1-D feature read
from YAML.  ``model``: the trained scikit-learn estimator, called on one
sample the way the detector calls it.  Both return ``True`` when the feature
says "the mode changes here".
"""

from __future__ import annotations

import enum

import io
import math
from functools import lru_cache
from pathlib import Path
from typing import Callable

from .config import ClassifierConfig
from .errors import ConfigError

__all__ = ["Backend", "BACKENDS", "threshold_decider", "model_decider", "make_decider", "load_model"]

class Backend(str, enum.Enum):
    """How a classifier decides: the deployed thresholds, or the trained scikit-learn model (the same decisions)."""

    THRESHOLD = "threshold"
    MODEL = "model"


#: The back end names, for command-line choices.
BACKENDS = tuple(b.value for b in Backend)

Decider = Callable[[float], bool]


def threshold_decider(intervals: tuple[tuple[float, float], ...]) -> Decider:
    """A function ``x -> bool`` true when ``lo < x <= hi`` for some interval.

    The common single-cut case is bound to one comparison (``x > lo`` or
    ``x <= hi``); NaN is never inside.
    """
    if len(intervals) == 1:
        lo, hi = intervals[0]
        if hi == math.inf and lo == -math.inf:
            return lambda x: x == x
        if hi == math.inf:
            return lambda x: x > lo
        if lo == -math.inf:
            return lambda x: x <= hi
        return lambda x: lo < x <= hi
    ivs = tuple(intervals)
    return lambda x: any(lo < x <= hi for lo, hi in ivs)


@lru_cache(maxsize=64)
def load_model(path: str, sha256: str | None = None):
    """Load (once per process) a joblib-saved scikit-learn estimator.

    A model file is a pickle, i.e. code: it is loaded only when its SHA-256
    equals the one training recorded in the thresholds YAML (``sha256``), so a
    swapped file is refused before it is unpickled.
    """
    import hashlib

    import joblib  # only the model back end needs it

    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"model file {path} not found; run `transition-detector train` to make it") from None
    except OSError as err:
        raise ConfigError(f"model file {path} cannot be read: {err.strerror}") from None
    if sha256 is None:
        raise ConfigError(f"model file {path}: no sha256 recorded for it in the thresholds YAML; a model file is "
                          "code and is loaded only with its checksum (re-run `transition-detector train`)")
    digest = hashlib.sha256(data).hexdigest()
    if digest != sha256.lower():
        raise ConfigError(f"model file {path}: sha256 {digest[:16]}... differs from the thresholds YAML's "
                          f"{sha256[:16]}...; refusing to load it")
    try:
        est = joblib.load(io.BytesIO(data))
    except Exception as err:  # corrupt or incompatible pickle
        raise ConfigError(f"model file {path} cannot be loaded: {err}") from err
    classes = list(getattr(est, "classes_", []))
    if sorted(classes) != [0, 1]:
        raise ConfigError(f"model file {path}: expected a binary classifier with classes [0, 1], got {classes}")
    return est


def model_decider(cfg: ClassifierConfig) -> Decider:
    """Call the scikit-learn estimator on one sample (a reused 1x1 array)."""
    import numpy as np

    if not cfg.model:
        raise ConfigError(f"classifiers.{cfg.name}.model: the model back end needs a model file path")
    est = load_model(cfg.model, cfg.sha256)
    buf = np.zeros((1, 1))
    predict = est.predict

    def decide(x: float) -> bool:
        if x != x:  # NaN: same answer as the threshold back end
            return False
        buf[0, 0] = x
        return bool(predict(buf)[0] == 1)

    return decide


def make_decider(cfg: ClassifierConfig, backend: str) -> Decider:
    if backend == "threshold":
        return threshold_decider(cfg.intervals)
    if backend == "model":
        return model_decider(cfg)
    raise ConfigError(f"backend: {backend!r} unknown; allowed: {', '.join(BACKENDS)}")
