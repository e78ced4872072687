"""transition_detector.bagio: what the recorder writes, replay reads back, sample for sample (no ROS)."""
import numpy as np

from transition_detector.bagio import BagWriter, bag_to_recording, read_bag
from transition_detector.synth import Subject, simulate


def _cdr(rec):
    """The recording's samples as the bridge publishes them, serialised with rosbags (no rclpy)."""
    from rosbags.typesys import Stores, get_typestore

    from msg_bridge.contract import JOINT_NAMES, JOINT_TOPIC, LOAD_TOPICS, RAD_PER_DEG

    ts = get_typestore(Stores.ROS2_JAZZY)
    T = ts.types
    out = []
    for i, (t, thl, thr, ll, lr) in enumerate(rec.rows()):
        ns = int(round(t * 1e9))
        h = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9),
                                     frame_id="")
        js = T["sensor_msgs/msg/JointState"](header=h, name=list(JOINT_NAMES),
                                             position=np.array([thl * RAD_PER_DEG, thr * RAD_PER_DEG]),
                                             velocity=np.zeros(2), effort=np.zeros(0))
        out.append((JOINT_TOPIC, ts.serialize_cdr(js, "sensor_msgs/msg/JointState"), ns))
        for topic, load in zip(LOAD_TOPICS, (ll, lr)):
            V = T["geometry_msgs/msg/Vector3"]
            w = T["geometry_msgs/msg/WrenchStamped"](header=h, wrench=T["geometry_msgs/msg/Wrench"](
                force=V(x=0.0, y=0.0, z=load), torque=V(x=0.0, y=0.0, z=0.0)))
            out.append((topic, ts.serialize_cdr(w, "geometry_msgs/msg/WrenchStamped"), ns))
    return out


def test_a_written_bag_reads_back_sample_for_sample(tmp_path):
    from msg_bridge.contract import JOINT_TOPIC, LOAD_TOPICS

    rec = simulate("stand:1,walk:3,stand:1", Subject(name="b", rate_hz=200.0), seed=2)
    topics = {JOINT_TOPIC: ("sensor_msgs/msg/JointState", None),
              **{t: ("geometry_msgs/msg/WrenchStamped", None) for t in LOAD_TOPICS}}
    root = tmp_path / "bag"
    root.mkdir()
    bw = BagWriter(root, topics)
    for topic, data, ns in _cdr(rec):
        bw.write(topic, data, ns)
    bw.close()
    bag = read_bag(root)
    assert not bag.truncated and not bag.skipped
    back = bag_to_recording(bag)
    assert len(back) == len(rec)
    np.testing.assert_allclose(back.thigh_left_deg, rec.thigh_left_deg, atol=1e-9)
    np.testing.assert_allclose(back.thigh_right_deg, rec.thigh_right_deg, atol=1e-9)
    np.testing.assert_array_equal(back.load_left_n, rec.load_left_n)
    np.testing.assert_array_equal(back.load_right_n, rec.load_right_n)
