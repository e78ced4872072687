"""transition_detector.classifiers: the deployed thresholds and the trained models decide the same."""
import math

import numpy as np

import pytest

from transition_detector import ConfigError, load_config
from transition_detector.classifiers import Backend, make_decider, threshold_decider


@pytest.mark.parametrize("intervals, inside, outside", [
    (((2.0, math.inf),), [2.0001, 1e9], [2.0, -1.0]),
    (((-math.inf, 2.0),), [2.0, -1e9], [2.0001]),
    (((1.0, 2.0),), [1.5, 2.0], [1.0, 2.5]),
    (((-math.inf, 0.0), (1.0, 2.0)), [-5.0, 0.0, 2.0], [0.5, 1.0, 3.0]),
    (((-math.inf, math.inf),), [0.0, 1e300], []),
])
def test_intervals_are_half_open_and_nan_is_never_inside(intervals, inside, outside):
    d = threshold_decider(intervals)
    assert all(d(x) for x in inside) and not any(d(x) for x in outside)
    assert d(math.nan) is False


def test_both_back_ends_decide_the_same_around_every_shipped_cut():
    cfg = load_config(None)
    for c in cfg.classifiers.values():
        for spec in (c, *c.gates):
            thr, mod = make_decider(spec, Backend.THRESHOLD), make_decider(spec, Backend.MODEL)
            ends = [v for iv in spec.intervals for v in iv if math.isfinite(v)]
            xs = np.concatenate([np.linspace(-200, 200, 801)] + [e + np.array([-1e-6, 0.0, 1e-6]) for e in ends])
            xs = xs[(np.abs(xs - np.array(ends)[:, None]) > 1e-9).all(axis=0)] if ends else xs  # off the cuts
            assert [thr(x) for x in xs] == [mod(x) for x in xs], spec.name
            assert thr(math.nan) is mod(math.nan) is False


def test_an_unknown_back_end_is_a_config_error():
    with pytest.raises(ConfigError, match="backend: 'fast' unknown; allowed: threshold, model"):
        make_decider(load_config(None).classifiers["walk_to_sit"], "fast")


def test_the_nearest_cut_is_the_one_min_picks():
    """Detector reports a transition's cut with nearest_end on ends built once per rule; it must pick what
    min(ends, key=|v - x|) picks, as ClassifierConfig.nearest_threshold always did."""
    import math

    from transition_detector.config import load_config, nearest_end

    for cfg in load_config(None).classifiers.values():
        ends = cfg.cut_ends()
        assert ends == tuple(v for iv in cfg.intervals for v in iv if math.isfinite(v))
        for x in (-1e9, -50.0, -0.0, 0.0, 0.003, 7.5, 13.8, 44.65, 1e9, math.inf, -math.inf, math.nan):
            a, b = nearest_end(ends, x), min(ends, key=lambda v: abs(v - x))
            assert a == b or (a != a and b != b), (cfg, x, a, b)
            assert cfg.nearest_threshold(x) == a or a != a
    assert nearest_end((), 1.0) != nearest_end((), 1.0)  # NaN with no finite end
    assert nearest_end((1.0, 3.0), 2.0) == 1.0  # the first of equals, as min() picks
