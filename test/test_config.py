"""transition_detector.config: the frozen, validated configuration and its errors."""
import math

import pytest
import yaml

from transition_detector import ConfigError, Detector, load_config
from transition_detector.config import PARAMETERS, EventConfig


def test_config_errors_name_key_and_range(tmp_path):
    with pytest.raises(ConfigError, match=r"detector.velocity_tau_s: 5.0 is outside the allowed range \[0.001, 0.2\]"):
        Detector.from_yaml(velocity_tau_s=5.0)
    with pytest.raises(ConfigError, match="contact_off_n"):
        Detector.from_yaml(contact_off_n=100.0, contact_on_n=50.0)
    p = tmp_path / "t.yaml"
    p.write_text("detector: {bogus: 1}\nclassifiers: {}\n")
    with pytest.raises(ConfigError, match="detector.bogus: unknown key"):
        load_config(p)
    p.write_text("classifiers:\n  walk_to_sit: {intervals: [[1, 0]]}\n")
    with pytest.raises(ConfigError, match=r"classifiers.walk_to_sit.intervals\[0\]: need lo < hi"):
        load_config(p)
    with pytest.raises(ConfigError, match="backend"):
        Detector.from_yaml(backend="fast")


def test_the_packaged_file_gives_every_parameter_in_range():
    cfg = load_config(None)
    for k, spec in PARAMETERS.items():
        v = getattr(cfg.events, k)
        assert spec.lo <= v <= spec.hi, k
    assert cfg.events.descent_icf2_exit == 0.0  # the level-step exit is the default (docs/DESIGN.md)


def test_overrides_win_over_the_file_and_are_validated():
    cfg = load_config(None, overrides={"sit_boundary_deg": 40, "one_step_rule": False})
    assert cfg.events.sit_boundary_deg == 40.0 and cfg.events.one_step_rule == 0.0
    with pytest.raises(ConfigError, match="sit_boundary_deg"):
        load_config(None, overrides={"sit_boundary_deg": math.nan})
    with pytest.raises(ConfigError, match="posture_mode"):
        EventConfig(posture_mode=0.5)


def test_a_config_is_frozen():
    cfg = load_config(None)
    with pytest.raises(Exception):
        cfg.events.sit_boundary_deg = 50.0  # type: ignore[misc]


def test_a_missing_classifier_is_named(tmp_path):
    data = yaml.safe_load(open(load_config(None).source))
    del data["classifiers"]["walk_to_sit"]
    p = tmp_path / "t.yaml"
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="classifiers.walk_to_sit: missing"):
        load_config(p)
