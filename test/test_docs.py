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
