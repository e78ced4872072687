"""``label``: the observer's ground truth, one key per mode.

Keys: ``s`` sit, ``w`` walk, ``a`` stair ascent, ``d`` stair descent, ``q``
quit.  A key press publishes the mode on ``/ground_truth/mode``
(std_msgs/String, reliable + transient-local, depth 1) at once; the recorder
logs it with its receive time, and the bag replay applies the label from the
next sensor sample on.  The terminal line shows the current label beside the
detector's ``/locomotion/mode``.  Without a terminal (a pipe), keys are read
line by line.
"""

from __future__ import annotations

import os
import select
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from std_msgs.msg import String

from transition_detector.modes import Mode
from transition_detector.nodes.common import LATCHED, MODE_TOPIC, TRUTH_TOPIC

KEYS = {"s": Mode.SIT, "w": Mode.WALK, "a": Mode.STAIR_ASCENT, "d": Mode.STAIR_DESCENT}


class Labeler(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__("label", **kwargs)
        self.pub = self.create_publisher(String, TRUTH_TOPIC, LATCHED)
        self.label: Mode | None = None
        self.detected = "?"
        self.create_subscription(String, MODE_TOPIC, self._on_mode, LATCHED)

    def _on_mode(self, msg: String) -> None:
        self.detected = msg.data

    def key(self, ch: str) -> bool:
        """Handle one key; False to quit."""
        ch = ch.lower()
        if ch == "q":
            return False
        if ch in KEYS:
            self.label = KEYS[ch]
            self.pub.publish(String(data=self.label.label))
        return True

    def status(self) -> str:
        lab = self.label.label if self.label is not None else "-"
        return f"label {lab:<14} detector {self.detected:<14} [s]it [w]alk [a]scent [d]escent [q]uit"


def main(args=None) -> int:
    from transition_detector.nodes.node_help import print_help, wants_help

    if wants_help(args):  # its topics and keys (it has no parameter), without starting DDS traffic
        return print_help("label", Labeler, args)
    rclpy.init(args=args)
    node = Labeler()
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    fd = sys.stdin.fileno()
    tty = os.isatty(fd)
    old = None
    if tty:
        import termios
        import tty as ttymod

        old = termios.tcgetattr(fd)
        ttymod.setcbreak(fd)
    try:
        last = ""
        running = True
        while running and rclpy.ok():
            ex.spin_once(timeout_sec=0.02)
            r, _, _ = select.select([fd], [], [], 0.0)
            if r:
                data = os.read(fd, 64).decode(errors="ignore")
                if not data:  # end of input
                    break
                for ch in data:
                    if not node.key(ch):
                        running = False
                        break
            line = node.status()
            if line != last:
                sys.stdout.write(("\r" if tty else "") + line + ("" if tty else "\n"))
                sys.stdout.flush()
                last = line
        time.sleep(0.2)  # let the last label go out (reliable)
        ex.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if old is not None:
            import termios

            termios.tcsetattr(fd, termios.TCSADRAIN, old)
            sys.stdout.write("\n")
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
