import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
CAMARGO = DATA / "camargo_gt21"

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "58")


@pytest.fixture(scope="session")
def demo_recording():
    from transition_detector.synth import Subject, simulate

    return simulate(subject=Subject(name="demo", rate_hz=200.0), seed=7)


def camargo_trials():
    if not (CAMARGO / "ik").is_dir():
        return []
    return sorted((CAMARGO / "ik").glob("*.mat"))
