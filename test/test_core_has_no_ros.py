"""The core must import and run with rclpy and message packages unimportable."""
import subprocess
import sys

CODE = r"""
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        root = name.split('.')[0]
        if root in ('rclpy', 'std_msgs', 'sensor_msgs', 'geometry_msgs', 'lifecycle_msgs', 'diagnostic_msgs',
                    'rosbags', 'mcap', 'msg_bridge'):
            raise ImportError('blocked for this test: ' + name)
sys.meta_path.insert(0, Block())
import transition_detector
from transition_detector import Detector, cli, evaluation, training, synth, recording, camargo, plotting, sources
det = Detector.from_yaml()
rec = synth.simulate(rate_hz=100.0)
rep = evaluation.replay(rec, det)
assert len(rep.transitions) == 8, rep.transitions
bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'std_msgs', 'sensor_msgs', 'msg_bridge')]
assert not bad, bad
print('ok')
"""


def test_core_imports_and_runs_without_ros():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
