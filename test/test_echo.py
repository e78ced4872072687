"""``transition-detector echo TOPIC`` across processes: sim bridge and detector publish, echo prints lines."""
import re
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("rclpy")

from rosutil import probe, ros_env, start, stop  # noqa: E402

pytestmark = pytest.mark.timeout(180)

COURSE = "stand:2,walk:4,stairs_up:6,walk:3"
STAMP = r"stamp (\d+\.\d{6}) s"
#: topic -> (--count, the pattern every line must match)
ECHOES = {
    "/ewalk/joint_states": (20, rf"^{STAMP}  left_hip (-?\d+\.\d\d) deg \([+-]\d+\.\d deg/s\)  "
                                rf"right_hip (-?\d+\.\d\d) deg \([+-]\d+\.\d deg/s\)$"),
    "/ewalk/insole/left": (5, rf"^{STAMP}  load (-?\d+\.\d) N \[left_insole\]$"),
    "/ground_truth/mode": (1, r"^mode (sit|walk|stair_ascent|stair_descent)$"),
    "/locomotion/transition": (1, r"^walk -> stair_ascent  \(walk_to_stair_ascent\) at sample stamp "
                                  r"(\d+\.\d{6}) s$"),
    "/diagnostics": (2, r"^(OK|WARN|ERROR|STALE) transition_detector: \w+: "),
}


def _echo(env, topic, count, timeout=90):
    return subprocess.Popen([sys.executable, "-m", "transition_detector.cli", "echo", topic, "--count", str(count),
                             "--timeout", str(timeout)], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def test_echo_prints_the_live_topics_in_units():
    env = ros_env(7)
    det = start("detector_node", env)
    echoes = {t: _echo(env, t, n) for t, (n, _) in ECHOES.items()}
    try:
        time.sleep(1.0)  # the echo processes start (and subscribe) while the bridge waits for two subscribers
        bridge = subprocess.run([sys.executable, "-m", "transition_detector.nodes.sensor_bridge", "--ros-args",
                                 "-p", f"course:='{COURSE}'", "-p", "speed:=2.0", "-p", "wait_for_subscribers:=2",
                                 "-p", "start_delay_s:=2.0"], env=env, capture_output=True, text=True, timeout=120)
        assert bridge.returncode == 0, bridge.stdout + bridge.stderr
        outs = {t: p.communicate(timeout=60) for t, p in echoes.items()}
    finally:
        for p in echoes.values():
            stop(p)
        det_out = stop(det)
    for topic, (n, pattern) in ECHOES.items():
        out, err = outs[topic]
        assert echoes[topic].returncode == 0, (topic, out, err, det_out)
        lines = out.splitlines()
        assert len(lines) == n and all(re.match(pattern, x) for x in lines), (topic, lines)
        assert f"echo: {topic} (" in err and "loopback only" in err
    joints = [re.match(ECHOES["/ewalk/joint_states"][1], x).groups()
              for x in outs["/ewalk/joint_states"][0].splitlines()]
    stamps = [float(g[0]) for g in joints]
    assert all(0.004 < b - a < 0.006 for a, b in zip(stamps, stamps[1:]))  # 200 Hz, consecutive samples
    assert all(-5 < float(g[1]) < 40 and -5 < float(g[2]) < 40 for g in joints)  # degrees, not radians
    loads = [float(re.match(ECHOES["/ewalk/insole/left"][1], x).group(2))
             for x in outs["/ewalk/insole/left"][0].splitlines()]
    assert all(200 < v < 1200 for v in loads)  # standing: the body's weight share, in newtons
    tr_stamp = float(re.match(ECHOES["/locomotion/transition"][1], outs["/locomotion/transition"][0]).group(1))
    assert stamps[0] + 2.0 < tr_stamp < stamps[0] + 30.0  # a sample of the course, seconds after its start


def test_echo_of_another_topic_finds_its_type_and_a_silent_topic_times_out():
    from std_msgs.msg import Float32

    env = ros_env(8)
    p = _echo(env, "echo_test/value", 1, timeout=60)  # no leading slash, a type echo knows nothing of
    try:
        with probe("echo_feeder") as (node, ex):
            pub = node.create_publisher(Float32, "/echo_test/value", 10)
            end = time.monotonic() + 60
            while p.poll() is None and time.monotonic() < end:
                pub.publish(Float32(data=1.5))
                ex.spin_once(timeout_sec=0.05)
        out, err = p.communicate(timeout=10)
    finally:
        stop(p)
    assert p.returncode == 0, err
    assert out.splitlines() == ["data 1.5"] and "std_msgs/msg/Float32" in err
    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "echo", "/locomotion/mode", "--timeout",
                        "1.5"], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and r.stdout == "" and "0 message(s) on /locomotion/mode within 1.5 s" in r.stderr
    # no --count, no --timeout: until Ctrl-C (or SIGTERM), then exit 0
    for sig in (signal.SIGINT, signal.SIGTERM):
        p = subprocess.Popen([sys.executable, "-m", "transition_detector.cli", "echo", "/locomotion/mode"], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            assert p.stderr.readline().startswith("echo: /locomotion/mode (std_msgs/msg/String)")
            p.send_signal(sig)
            assert p.wait(timeout=15) == 0, p.communicate()
        finally:
            stop(p)
    bad = dict(env, ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET")
    r = subprocess.run([sys.executable, "-m", "transition_detector.cli", "echo", "/locomotion/mode", "--timeout",
                        "1"], env=bad, capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "must be LOCALHOST" in r.stderr
