"""Helpers for tests that start ROS nodes: loopback only, a domain per run."""
import contextlib
import os
import subprocess
import sys
import time

ENV_KEYS = ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID", "AMENT_PREFIX_PATH")


def ros_env(offset: int = 0) -> dict:
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(100 + (os.getpid() + offset) % 100)
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["PYTHONUNBUFFERED"] = "1"
    os.environ.update({k: env[k] for k in ENV_KEYS})
    return env


def start(module: str, env: dict, *params: str, log=None) -> subprocess.Popen:
    args = [sys.executable, "-m", f"transition_detector.nodes.{module}"]
    if params:
        args += ["--ros-args"] + [x for p in params for x in ("-p", p)]
    return subprocess.Popen(args, env=env, stdout=log or subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def stop(proc: subprocess.Popen, sig=None) -> str:
    import signal

    if proc.poll() is None:
        proc.send_signal(sig or signal.SIGINT)
    try:
        out, _ = proc.communicate(timeout=15)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate(timeout=5)
    return out or ""


def wait(executor, cond, budget: float = 15.0) -> bool:
    end = time.monotonic() + budget
    while time.monotonic() < end:
        if cond():
            return True
        executor.spin_once(timeout_sec=0.05)
    return cond()


def warm_up(executor, pj, pl, pr, diags: list, budget: float = 30.0, until_ns: int = 600_000_000) -> int:
    """Publish harmless samples (unloaded feet, still thighs: no event, nothing
    learnt) until the detector's /diagnostics show it received one: matching is
    not symmetric, and best-effort samples sent before the reader side has
    matched are lost.  Stamps run from 0.1 s, below ``until_ns``; the next real
    sample should come more than ``max_gap_s`` later, which restarts the events.
    Returns the last stamp used."""
    import msg_bridge as mb

    ns = 100_000_000
    end = time.monotonic() + budget
    while time.monotonic() < end and ns < until_ns:
        pl.publish(mb.load_to_wrench(ns, 0.0))
        pr.publish(mb.load_to_wrench(ns, 0.0))
        pj.publish(mb.thighs_to_joint_state(ns, 5.0, 5.0))
        executor.spin_once(timeout_sec=0.01)
        for d in diags:
            for s in d.status:
                if s.name == "transition_detector: detector":
                    v = {kv.key: kv.value for kv in s.values}
                    if int(v.get("samples_total", "0")) > 0:
                        return ns
        ns += 1_000_000
    raise AssertionError("the detector never reported a received sample")


@contextlib.contextmanager
def probe(name: str):
    """A node of the test's own in a private rclpy context, with a single-threaded executor."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node(name, context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        yield node, ex
    finally:
        rclpy.try_shutdown(context=ctx)
