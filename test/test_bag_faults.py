"""Damaged bags: cut at any offset, bit flips anywhere, files left by kill -9.

Seeded random fuzzing (hypothesis is not a dependency of this package).  The
property checked for every damaged copy: ``read_bag`` returns or raises
``RecordingError`` (never anything else), every sample it returns is one that
was written (no corrupt value passes), and if samples are missing the loss is
reported (``truncated`` or ``skipped``)."""
import io
import random
import shutil

import numpy as np
import pytest

from transition_detector.bagio import BagWriter, bag_to_recording, read_bag
from transition_detector.errors import RecordingError

pytestmark = pytest.mark.timeout(120)

JOINT, LEFT, RIGHT = "/ewalk/joint_states", "/ewalk/insole/left", "/ewalk/insole/right"
N = 300          # samples
FLUSH_EVERY = 30  # samples per chunk


def _messages():
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    T = store.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]
    V3 = T["geometry_msgs/msg/Vector3"]
    out = []
    for i in range(N):
        ns = 1_000_000_000 + i * 5_000_000
        h = Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="")
        js = T["sensor_msgs/msg/JointState"](header=h, name=["left_hip", "right_hip"],
                                              position=np.array([0.001 * i, -0.001 * i]), velocity=np.zeros(0),
                                              effort=np.zeros(0))
        out.append((JOINT, store.serialize_cdr(js, "sensor_msgs/msg/JointState"), ns))
        for topic in (LEFT, RIGHT):
            w = T["geometry_msgs/msg/WrenchStamped"](header=h, wrench=T["geometry_msgs/msg/Wrench"](
                force=V3(x=0.0, y=0.0, z=300.0 + i), torque=V3(x=0.0, y=0.0, z=0.0)))
            out.append((topic, store.serialize_cdr(w, "geometry_msgs/msg/WrenchStamped"), ns))
    return out


TOPICS = {JOINT: ("sensor_msgs/msg/JointState", None), LEFT: ("geometry_msgs/msg/WrenchStamped", None),
          RIGHT: ("geometry_msgs/msg/WrenchStamped", None)}


def _write(root, close=True, compression="zstd"):
    bw = BagWriter(root, TOPICS, compression=compression)
    for k, (topic, data, ns) in enumerate(_messages()):
        bw.write(topic, data, ns)
        if (k + 1) % (3 * FLUSH_EVERY) == 0:
            bw.flush()
    if close:
        bw.close()
    return bw


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    root = tmp_path_factory.mktemp("bag") / "rec"
    root.mkdir()
    _write(root)
    f = root / "part_0000" / "part_0000.mcap"
    full = read_bag(root)
    samples = dict(zip(full.joint_ns.tolist(), map(tuple, full.thigh_deg.tolist())))
    assert len(samples) == N and not full.truncated and not full.skipped
    return f.read_bytes(), samples


def _check(path, samples):
    """read_bag's promise on a damaged file; returns (samples read, what was reported)."""
    try:
        b = read_bag(path)
    except RecordingError as err:
        assert "\n" not in str(err)
        return 0, ["error"]
    got = dict(zip(b.joint_ns.tolist(), map(tuple, b.thigh_deg.tolist())))
    for ns, th in got.items():
        assert samples.get(ns) == th, (ns, th)  # nothing corrupt passes the CRCs
    reported = b.truncated + b.skipped + list(b.bad_messages)
    if len(got) < len(samples):
        assert reported, "samples lost without a report"
    if b.truncated or b.skipped:
        try:
            rec_meta = bag_to_recording(b).meta if len(got) else {}
        except RecordingError as err:  # e.g. every message of one insole lost: one line, not a traceback
            assert "\n" not in str(err)
            rec_meta = {}
        assert not rec_meta or rec_meta["skipped"] == b.skipped
    return len(got), reported


def test_a_cut_at_any_offset_reads_every_chunk_before_it(bag, tmp_path):
    data, samples = bag
    f = tmp_path / "cut.mcap"
    rng = random.Random(1)
    offsets = sorted(set(range(len(data) - 64, len(data))) | {rng.randrange(9, len(data)) for _ in range(150)})
    # a chunk holds FLUSH_EVERY samples: a cut loses at most the chunk it falls in
    full_read = {}
    for cut in offsets:
        f.write_bytes(data[:cut])
        n, reported = _check(f, samples)
        full_read[cut] = n
        assert "cut.mcap" in " ".join(reported) or n == N
    ordered = [full_read[c] for c in offsets]
    assert ordered == sorted(ordered)  # more file, never fewer samples
    assert all(n == N for c, n in full_read.items() if c >= len(data) - 64)  # the summary is not data
    for cut, n in full_read.items():
        assert n >= N * cut / len(data) - 2 * FLUSH_EVERY, (cut, n)


def test_bit_flips_never_raise_and_never_pass_corrupt_samples(bag, tmp_path):
    data, samples = bag
    f = tmp_path / "flip.mcap"
    rng = random.Random(2)
    lost_chunks = []
    for _ in range(200):
        buf = bytearray(data)
        pos = rng.randrange(len(buf))
        buf[pos] ^= 1 << rng.randrange(8)
        f.write_bytes(bytes(buf))
        n, _ = _check(f, samples)
        lost_chunks.append((N - n) / FLUSH_EVERY)
    # one flipped bit costs at most the chunk it hits (or the file's magic: a one-line error)
    assert sum(x <= 1 for x in lost_chunks) >= 195, sorted(lost_chunks)[-10:]


def test_overwritten_runs_and_a_bag_without_crcs_never_raise(bag, tmp_path):
    data, samples = bag
    f = tmp_path / "junk.mcap"
    rng = random.Random(3)
    for _ in range(40):  # a run of garbage bytes somewhere
        buf = bytearray(data)
        pos, n = rng.randrange(8, len(buf)), rng.randrange(1, 400)
        buf[pos:pos + n] = bytes(rng.randrange(256) for _ in range(len(buf[pos:pos + n])))
        f.write_bytes(bytes(buf))
        _check(f, samples)
    # rosbags' own writer leaves the CRCs 0 (the golden bag): a flip reaches the decoder
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    plain = tmp_path / "plain"
    store = get_typestore(Stores.ROS2_JAZZY)
    with Writer(plain, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {t: w.add_connection(t, tn, typestore=store) for t, (tn, _) in TOPICS.items()}
        for topic, raw, ns in _messages():
            w.write(conns[topic], ns, raw)
    pdata = next(plain.glob("*.mcap")).read_bytes()
    for _ in range(60):
        buf = bytearray(pdata)
        buf[rng.randrange(len(buf))] ^= 1 << rng.randrange(8)
        f.write_bytes(bytes(buf))
        try:
            read_bag(f)
        except RecordingError:
            pass


def test_not_an_mcap_file_is_a_one_line_error(tmp_path):
    f = tmp_path / "x.mcap"
    f.write_bytes(b"PK\x03\x04 this is a zip file" * 10)
    with pytest.raises(RecordingError, match="not an MCAP file"):
        read_bag(f)
    f.write_bytes(b"")
    b = read_bag(f)
    assert b.truncated == ["x.mcap"] and len(b.joint_ns) == 0


def test_the_recorders_files_carry_chunk_crcs(bag):
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    data, _ = bag
    chunks = [r for r in StreamReader(io.BytesIO(data), emit_chunks=True).records if isinstance(r, Chunk)]
    assert len(chunks) >= N // FLUSH_EVERY and all(c.uncompressed_crc != 0 for c in chunks)


def test_a_file_left_between_flushes_reads_with_the_standard_mcap_reader(tmp_path):
    """What kill -9 leaves (the writer is never closed): the mcap package's own
    reader, in log-time order, sees every flushed message."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    root = tmp_path / "rec"
    root.mkdir()
    bw = _write(root, close=False)
    f = root / "part_0000" / "part_0000.mcap"
    snap = tmp_path / "killed.mcap"
    shutil.copy(f, snap)  # the bytes on disk as a kill -9 now would leave them
    bw.close()
    with open(snap, "rb") as fh:
        r = make_reader(fh, decoder_factories=[DecoderFactory()], validate_crcs=True)
        got = [m.decoded_message.header.stamp for m in r.iter_decoded_messages(topics=[JOINT])]
    assert len(got) == N  # N is a multiple of FLUSH_EVERY: everything was flushed
    b = read_bag(snap)
    assert len(b.joint_ns) == N and not b.truncated and not b.skipped
    # and the closed file is a normal rosbag2 bag for rosbags too
    from rosbags.highlevel import AnyReader

    with AnyReader([root / "part_0000"]) as ar:
        assert {c.topic: c.msgcount for c in ar.connections}[JOINT] == N


@pytest.mark.parametrize("edits", [[(0.9375, 10), (0.0078125, 0)], [(0.9375, 0), (0.0078125, 0)]])
def test_a_damaged_schema_is_counted_not_raised(bag, tmp_path, edits):
    """Two byte edits hypothesis found: one in the schema of the summary (the loads then decode without
    ``header.stamp``), one in the header; the bag reads with its losses reported or fails in one line."""
    data, samples = bag
    b = bytearray(data)
    for where, value in edits:
        b[int(where * len(b))] = value
    f = tmp_path / "damaged.mcap"
    f.write_bytes(bytes(b))
    _check(f, samples)
