"""``transition-detector bag-info``: the golden bag, a bag with known stamp gaps, damaged and missing bags."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from transition_detector.baginfo import bag_info, format_bag_info
from transition_detector.bagio import BagWriter, read_bag
from transition_detector.cli import main

pytestmark = pytest.mark.timeout(120)

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "bags" / "demo"
JOINT, LEFT = "/ewalk/joint_states", "/ewalk/insole/left"


def test_the_golden_bag(capsys):
    info = bag_info(GOLDEN)
    assert not info.problems and not info.notes
    contents = read_bag(GOLDEN)  # the replay reader's counts are bag-info's
    topics = {t.name: t for t in info.topics}
    for name, n in contents.topics.items():
        assert topics[name].count == n == topics[name].listed, name
    assert info.messages == sum(contents.topics.values())
    j = topics[JOINT]
    assert j.type_name == "sensor_msgs/msg/JointState" and j.stamped
    assert j.period_ns == 5_000_000 and j.rate_hz == pytest.approx(200.0, rel=1e-3)  # the demo runs at 200 Hz
    steps = np.diff(contents.joint_ns)
    assert j.largest_gap_ns == steps.max() and j.gaps == np.count_nonzero(steps > 2 * j.period_ns)
    assert topics["/locomotion/transition"].type_name == "lifecycle_msgs/msg/TransitionEvent"
    assert topics["/locomotion/transition"].period_ns is None  # no header: no gap figures
    assert info.start_ns < info.end_ns and info.storage == "mcap"
    # the command: ros2 bag info's fields, one row per topic, exit 0
    assert main(["bag-info", str(GOLDEN)]) == 0
    out = capsys.readouterr().out
    for field in ("Files:", "Bag size:", "Storage id:", "Duration:", "Start:", "End:", "Messages:"):
        assert field in out
    row = next(line for line in out.splitlines() if line.strip().startswith(JOINT))
    assert row.split()[1:4] == ["sensor_msgs/msg/JointState", str(j.count), "200.0"], row


def _gappy_bag(root: Path) -> list[int]:
    """200 Hz joint states with samples 50-51 and 120-124 missing, and one stamp repeated."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    w = BagWriter(root, {JOINT: ("sensor_msgs/msg/JointState", None), LEFT: ("geometry_msgs/msg/WrenchStamped", None)})
    kept = [i for i in range(300) if not 50 <= i <= 51 and not 120 <= i <= 124]
    kept.insert(200, kept[199])  # a stamp that does not increase
    for k, i in enumerate(kept):
        ns = 2_000_000_000 + i * 5_000_000
        h = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
                                     frame_id="")
        js = T["sensor_msgs/msg/JointState"](header=h, name=["left_hip", "right_hip"], position=np.zeros(2),
                                             velocity=np.zeros(0), effort=np.zeros(0))
        w.write(JOINT, store.serialize_cdr(js, "sensor_msgs/msg/JointState"), ns + k)
    w.close()
    return kept


def test_stamp_gaps_are_counted(tmp_path):
    kept = _gappy_bag(tmp_path / "rec")
    info = bag_info(tmp_path / "rec")
    j = {t.name: t for t in info.topics}[JOINT]
    assert j.count == len(kept) == 294
    assert j.period_ns == 5_000_000
    assert j.largest_gap_ns == 6 * 5_000_000  # 5 samples missing
    assert j.gaps == 2 and j.not_increasing == 1
    assert {t.name: t for t in info.topics}[LEFT].count == 0  # declared, never written
    text = format_bag_info(info)
    assert "30.000" in text and not info.problems


def test_a_truncated_copy_is_described_as_far_as_it_reads_and_exits_2(tmp_path):
    bag = tmp_path / "cut"
    shutil.copytree(GOLDEN, bag)
    f = bag / "part_0000" / "part_0000.mcap"
    os.truncate(f, f.stat().st_size // 2)
    info = bag_info(bag)
    topics = {t.name: t for t in info.topics}
    assert 0 < topics[JOINT].count < topics[JOINT].listed
    assert any("cut short" in p for p in info.problems)
    assert any("fewer messages than metadata.yaml lists" in p for p in info.problems)
    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "bag-info", str(bag)],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "DAMAGED" in r.stdout and JOINT in r.stdout
    assert r.stderr.startswith(f"transition-detector bag-info: error: {bag} is damaged: ")
    assert "Traceback" not in r.stderr


def test_missing_and_corrupt_bags_are_one_line_errors(tmp_path, capsys):
    assert main(["bag-info", str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"transition-detector bag-info: error: {tmp_path / 'nothing'}: no such bag"
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"this is not an mcap file" * 10)
    assert main(["bag-info", str(junk)]) == 2
    err = capsys.readouterr().err
    assert "not an MCAP file" in err and len(err.strip().splitlines()) == 1
    (tmp_path / "empty").mkdir()
    assert main(["bag-info", str(tmp_path / "empty")]) == 2
    assert "not a bag" in capsys.readouterr().err
