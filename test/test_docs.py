"""The README documents every detector parameter, with its default."""

import re
from pathlib import Path

from transition_detector.config import PARAMETERS

README = Path(__file__).resolve().parents[1] / "README.md"


def _rows() -> dict[str, str]:
    return dict(re.findall(r"^\| ([a-z_0-9]+) \| ([^|]+) \|", README.read_text(encoding="utf-8"), re.M))


def test_every_detector_parameter_is_in_the_readme_table_with_its_default():
    rows = _rows()
    missing = [k for k in PARAMETERS if k not in rows]
    assert not missing, f"README 'Detector parameters' lacks {missing}"
    for k, spec in PARAMETERS.items():
        shown = float(rows[k].strip().replace("−", "-"))
        assert shown == spec.default, f"README says {k} = {shown}, the code {spec.default}"


def test_the_config_dataclass_has_exactly_the_declared_parameters_in_order():
    from dataclasses import fields

    from transition_detector.config import FLAGS, EventConfig

    assert [f.name for f in fields(EventConfig)] == list(PARAMETERS)
    assert FLAGS and all(PARAMETERS[k].unit == "flag" and PARAMETERS[k].lo == 0 and PARAMETERS[k].hi == 1
                         for k in FLAGS)
    # flags read true/false as well as 0/1; a bool is still no number elsewhere
    assert EventConfig.from_mapping({"one_step_rule": False}).one_step_rule == 0.0
    import pytest

    from transition_detector import ConfigError

    with pytest.raises(ConfigError, match="sit_boundary_deg"):
        EventConfig.from_mapping({"sit_boundary_deg": True})


def test_every_launch_argument_is_in_the_readme():
    launch = (README.parent / "launch" / "exo.launch.py").read_text(encoding="utf-8")
    args = re.findall(r'DeclareLaunchArgument\("([a-z_]+)"', launch)
    text = README.read_text(encoding="utf-8")
    assert args and all(f"| `{a}` |" in text for a in args), [a for a in args if f"| `{a}` |" not in text]


def test_the_choices_are_enums_with_one_home():
    from transition_detector.classifiers import BACKENDS, Backend
    from transition_detector.config import ALGORITHMS, Algorithm
    from transition_detector.drivers import Driver
    from transition_detector.modes import FEATURE_DEFINITIONS, FEATURES_AT, Feature

    assert ALGORITHMS == tuple(a.value for a in Algorithm) and BACKENDS == tuple(b.value for b in Backend)
    assert {f.value for f in Feature} == set(FEATURE_DEFINITIONS) == {f for fs in FEATURES_AT.values() for f in fs}
    assert Feature.ICF2 == "icf2" and Backend.MODEL == "model" and {d.value for d in Driver} >= {"sim", "replay"}
