"""``evaluate FILE`` row by row (``recording.iter_csv``, ``bagio.BagStream``, ``evaluation.evaluate_rows``)
against the whole-recording path (``read_csv`` / ``read_bag`` + ``bag_to_recording``, ``replay``, ``score``):
the very same JSON, on a CSV written by ``simulate``, on the golden bag, on bags written by this package with
late and out-of-order messages, on damaged bags; the same error for a bad CSV row; a bag whose order a stream
cannot vouch for is read whole."""
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from transition_detector.bagio import BagStream, BagWriter, NotStreamable, bag_to_recording, read_bag
from transition_detector.errors import RecordingError
from transition_detector.pipeline import evaluate, evaluation_items
from transition_detector.reporting import unused_warning

pytestmark = pytest.mark.timeout(300)

GOLDEN = Path(__file__).resolve().parents[1] / "bags" / "demo"


def _both(paths, **kw):
    """``evaluate`` streamed and read whole: (streamed run, whole run), their JSON texts compared (with each
    bag's ``unused``: what it held that could not be used, by reason)."""
    from transition_detector.bagio import is_bag
    from transition_detector.pipeline import UNUSED_COUNTS
    from transition_detector.reporting import evaluation_lines, unused_warning

    items, n, src = evaluation_items([str(p) for p in paths])
    streamed = evaluate(items, n, src, stream=True, jobs=1, **kw)
    whole = evaluate(items, n, src, stream=False, jobs=1, **kw)
    assert whole.streamed == []
    for run in (streamed, whole):
        for p, e in zip(paths, run.per_recording):
            assert ("unused" in e) == is_bag(Path(p))
            assert "unused" not in e or list(e["unused"]) == [*UNUSED_COUNTS, "problems"]
    assert json.dumps(streamed.to_dict()) == json.dumps(whole.to_dict())
    assert evaluation_lines(streamed) == evaluation_lines(whole)
    assert unused_warning(streamed) == unused_warning(whole)
    assert streamed.returncode == whole.returncode
    return streamed, whole


@pytest.fixture(scope="module")
def sim_csv(tmp_path_factory):
    from transition_detector.cli import main

    p = tmp_path_factory.mktemp("csv") / "course.csv"
    assert main(["simulate", str(p), "--random-course", "--seed", "4", "--rate", "500"]) == 0
    return p


@pytest.mark.parametrize("kw", [{}, {"compare_backends": True, "window": (0.3, 0.4)}])
def test_a_simulated_csv_streams_to_the_very_same_scores(sim_csv, kw):
    streamed, whole = _both([sim_csv], **kw)
    assert streamed.streamed == ["course"]
    d = streamed.to_dict()
    assert d["total"]["labelled"] > 0 and d["steady_state_s"] > 0
    if kw:
        assert d["backends_identical"] and d["window_s"] == {"before": 0.3, "after": 0.4}


def test_the_cli_streams_a_csv_and_writes_what_the_whole_recording_gives(sim_csv, tmp_path):
    from transition_detector.cli import main

    js = tmp_path / "s.json"
    assert main(["evaluate", str(sim_csv), "--json", str(js), "--quiet"]) == 0
    items, n, src = evaluation_items([str(sim_csv)])
    assert json.loads(js.read_text()) == json.loads(json.dumps(evaluate(items, n, src, stream=False).to_dict()))


def test_a_bad_csv_row_is_the_same_error_streamed_or_read_whole(sim_csv, tmp_path):
    lines = sim_csv.read_text().splitlines(keepends=True)
    bad = tmp_path / "bad.csv"
    lines[len(lines) // 2] = lines[len(lines) // 2].replace(",", ",x", 1)
    bad.write_text("".join(lines))
    errors = []
    for stream in (True, False):
        items, n, src = evaluation_items([str(bad)])
        with pytest.raises(RecordingError) as e:
            evaluate(items, n, src, stream=stream, jobs=1)
        errors.append(str(e.value))
    assert errors[0] == errors[1] and f"line {len(lines) // 2 + 1}, column 2" in errors[0]


def test_the_golden_bag_streams_with_its_live_output_and_both_back_ends(tmp_path):
    streamed, whole = _both([GOLDEN], compare_backends=True)
    assert streamed.streamed == ["demo"]
    d = streamed.to_dict()
    assert d["live_identical_to_replay"] and d["backends_identical"] and d["total"]["detected"] == 8
    unused = d["per_recording"][0]["unused"]
    assert not any(unused.values()), unused  # every message read and used: nothing to warn about
    assert unused_warning(streamed) is None
    # several files on worker processes, streamed, give what one process gives reading them whole
    shutil.copytree(GOLDEN, tmp_path / "demo2")
    items, n, src = evaluation_items([str(GOLDEN), str(tmp_path / "demo2")])
    two = evaluate(items, n, src, jobs=2)
    assert two.streamed == ["demo", "demo2"]
    assert json.dumps(two.to_dict()) == json.dumps(evaluate(items, n, src, jobs=1, stream=False).to_dict())


def _damaged_copies(tmp_path):
    src = next((GOLDEN / "part_0000").glob("*.mcap"))
    data = src.read_bytes()
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "cut.mcap").write_bytes(data[: len(data) * 2 // 3])
    flipped = tmp_path / "flipped"
    flipped.mkdir()
    b = bytearray(data)
    for k in (len(b) // 3, len(b) // 2):
        b[k] ^= 0xFF
    (flipped / "flipped.mcap").write_bytes(bytes(b))
    return cut / "cut.mcap", flipped / "flipped.mcap"


def test_damaged_bags_stream_with_the_same_counts_of_what_was_lost(tmp_path):
    for bag in _damaged_copies(tmp_path):
        want = bag_to_recording(read_bag(bag)).meta
        want.pop("stamps_ns")
        stream = BagStream(bag)
        for _ in stream:
            pass
        assert stream.meta == want
        assert want["truncated"] or want["skipped"]
        streamed, whole = _both([bag])
        assert streamed.streamed == [bag.name]
        unused = streamed.per_recording[0]["unused"]
        assert (unused["files_cut_short"], unused["regions_skipped"]) == (len(want["truncated"]),
                                                                          len(want["skipped"]))
        assert unused["samples_without_fresh_load"] + unused["samples_repeated_stamp"] == want["skipped_stale_load"]
        assert unused["problems"] and f"{bag.name}: " in unused_warning(streamed)


def _bag(root: Path, late_load_s: float = 0.05, late_live_s: float = 0.002, swap: str = "same_log") -> Path:
    """A labelled course written by ``BagWriter`` the way the recorder writes it (messages in receive order),
    with the node's live transitions; a few loads arrive ``late_load_s`` late, a live transition
    ``late_live_s`` after its sample, and a few pairs of joint samples in each other's place: received
    together (``swap="same_log"``) or the earlier one a sample late (``"late"``)."""
    from rosbags.typesys import Stores, get_typestore

    from msg_bridge.contract import JOINT_NAMES, JOINT_TOPIC, LOAD_TOPICS, RAD_PER_DEG, TRANSITION_TOPIC, TRUTH_TOPIC
    from transition_detector import Detector
    from transition_detector.evaluation import replay
    from transition_detector.synth import Subject, simulate

    rec = simulate("stand:2,walk:5,stairs_up:6,walk:4,sit:4,walk:3", Subject(name="b", rate_hz=200.0), seed=5)
    rec.t_s = rec.t_s + 1000.0
    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    ns_all = [int(round(t * 1e9)) for t in rec.t_s.tolist()]
    msgs = []  # (receive ns, order, topic, message, type)
    prev = None
    for i, (ns, thl, thr, ll, lr, m) in enumerate(zip(ns_all, rec.thigh_left_deg.tolist(), rec.thigh_right_deg.tolist(),
                                                      rec.load_left_n.tolist(), rec.load_right_n.tolist(),
                                                      rec.mode.tolist())):
        h = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
                                     frame_id="")
        if m != prev:
            from transition_detector.modes import Mode

            msgs.append((ns - 1000, 0, TRUTH_TOPIC, T["std_msgs/msg/String"](data=Mode(m).label),
                         "std_msgs/msg/String"))
            prev = m
        for k, (topic, load) in enumerate(zip(LOAD_TOPICS, (ll, lr))):
            V = T["geometry_msgs/msg/Vector3"]
            w = T["geometry_msgs/msg/WrenchStamped"](header=h, wrench=T["geometry_msgs/msg/Wrench"](
                force=V(x=0.0, y=0.0, z=load), torque=V(x=0.0, y=0.0, z=0.0)))
            late = int(late_load_s * 1e9) if (k == 1 and i % 97 == 50) else 0
            msgs.append((ns + 100_000 + late, 1 + k, topic, w, "geometry_msgs/msg/WrenchStamped"))
        js = T["sensor_msgs/msg/JointState"](header=h, name=list(JOINT_NAMES),
                                             position=np.array([thl * RAD_PER_DEG, thr * RAD_PER_DEG]),
                                             velocity=np.zeros(2), effort=np.zeros(0))
        first = i % 400 == 200 and i + 1 < len(ns_all)
        log = ns_all[i + 1] + (200_000 if swap == "same_log" else 300_000) if first else ns + 200_000
        msgs.append((log, 9 if first else 3, JOINT_TOPIC, js, "sensor_msgs/msg/JointState"))
    for tr in replay(rec, Detector.from_yaml()).transitions:
        ns = int(round(tr.t_s * 1e9))
        ev = T["lifecycle_msgs/msg/TransitionEvent"](
            timestamp=ns, transition=T["lifecycle_msgs/msg/Transition"](id=0, label=tr.name),
            start_state=T["lifecycle_msgs/msg/State"](id=0, label=""), goal_state=T["lifecycle_msgs/msg/State"](
                id=0, label=""))
        msgs.append((ns + int(late_live_s * 1e9), 4, TRANSITION_TOPIC, ev, "lifecycle_msgs/msg/TransitionEvent"))
    msgs.sort(key=lambda x: (x[0], x[1]))
    types = {x[2]: x[4] for x in msgs}
    root.mkdir()
    bw = BagWriter(root, {t: (tn, None) for t, tn in types.items()})
    for k, (log, _, topic, msg, tn) in enumerate(msgs):
        bw.write(topic, store.serialize_cdr(msg, tn), log)
        if k % 500 == 499:
            bw.flush()
    bw.close()
    return root


def test_late_and_swapped_messages_within_the_hold_stream_to_the_same_scores(tmp_path):
    bag = _bag(tmp_path / "late")
    b = read_bag(bag)
    assert (np.diff(b.joint_ns) < 0).any() and b.live_transitions  # the joint stamps are not in file order
    streamed, _ = _both([bag], compare_backends=True)
    assert streamed.streamed == ["late"]
    d = streamed.to_dict()
    assert d["live_identical_to_replay"] and d["total"]["labelled"] == 4


@pytest.mark.parametrize("kw,why", [({"late_load_s": 3.0}, "load stamped"),
                                    ({"late_live_s": 3.0}, "live transition"),
                                    ({"swap": "late"}, "out of stamp order")])
def test_a_bag_whose_order_the_stream_cannot_vouch_for_is_read_whole(tmp_path, kw, why):
    bag = _bag(tmp_path / "slow", **kw)
    with pytest.raises(NotStreamable, match=why):
        for _ in BagStream(bag):
            pass
    streamed, _ = _both([bag])
    assert streamed.streamed == []  # read whole: the same JSON all the same
    assert streamed.to_dict()["total"]["labelled"] == 4


def test_a_long_hold_would_have_streamed_the_late_load(tmp_path):
    bag = _bag(tmp_path / "slow", late_load_s=3.0)
    rows = list(BagStream(bag, hold_s=5.0))
    rec = bag_to_recording(read_bag(bag))
    assert len(rows) == len(rec)
    np.testing.assert_array_equal([r[4] for r in rows], rec.load_right_n)
    assert [r[5] for r in rows] == rec.mode.tolist()


def test_what_a_bag_cannot_use_is_counted_by_reason_on_both_paths(tmp_path):
    """A joint state without the hip joints, an unknown label, a repeated stamp and 0.3 s without loads: each
    counted under its reason in ``unused``, streamed and read whole alike, and named in the warning."""
    from rosbags.typesys import Stores, get_typestore

    from msg_bridge.contract import JOINT_NAMES, JOINT_TOPIC, LOAD_TOPICS, RAD_PER_DEG, TRUTH_TOPIC

    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    root = tmp_path / "odd"
    root.mkdir()
    types = {JOINT_TOPIC: "sensor_msgs/msg/JointState", TRUTH_TOPIC: "std_msgs/msg/String",
             **{t: "geometry_msgs/msg/WrenchStamped" for t in LOAD_TOPICS}}
    bw = BagWriter(root, {t: (tn, None) for t, tn in types.items()})

    def put(topic, msg, log_ns):
        bw.write(topic, store.serialize_cdr(msg, types[topic]), log_ns)

    t0, step = 1000 * 10**9, 5_000_000
    put(TRUTH_TOPIC, T["std_msgs/msg/String"](data="walk"), t0 - 1000)
    for i in range(600):  # 3 s at 200 Hz, standing
        ns = t0 + i * step
        h = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
                                     frame_id="")
        if i == 300:
            put(TRUTH_TOPIC, T["std_msgs/msg/String"](data="flying"), ns)
        if not 200 <= i < 260:  # the samples after the last load's 0.1 s (load_max_age_s) have none: 40 of them
            V = T["geometry_msgs/msg/Vector3"]
            for topic in LOAD_TOPICS:
                put(topic, T["geometry_msgs/msg/WrenchStamped"](header=h, wrench=T["geometry_msgs/msg/Wrench"](
                    force=V(x=0.0, y=0.0, z=400.0), torque=V(x=0.0, y=0.0, z=0.0))), ns + 1000)
        js = T["sensor_msgs/msg/JointState"](header=h, name=["a", "b"] if i == 100 else list(JOINT_NAMES),
                                             position=np.array([5.0 * RAD_PER_DEG, 4.0 * RAD_PER_DEG]),
                                             velocity=np.zeros(0), effort=np.zeros(0))
        for _ in range(2 if i == 400 else 1):  # sample 400 twice: the repeat is dropped
            put(JOINT_TOPIC, js, ns + 2000)
    bw.close()
    streamed, _ = _both([root])
    assert streamed.streamed == ["odd"]
    u = streamed.per_recording[0]["unused"]
    assert {k: v for k, v in u.items() if v} == {"joint_states_without_hip_joints": 1, "unknown_labels": 1,
                                                 "samples_repeated_stamp": 1, "samples_without_fresh_load": 40}
    assert streamed.per_recording[0]["samples"] == 600 - 1 - 40
    assert unused_warning(streamed).endswith(
        "odd: 1 joint state without the hip joints, 1 unknown ground-truth label, 1 joint sample with a repeated "
        "stamp, 40 joint samples without a fresh load")
