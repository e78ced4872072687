"""The wait-set loop (transition_detector.nodes.waitset) on real rclpy entities, in one process.

A publisher node and the loop's node live in two contexts of this process (so DDS carries the messages);
the loop's node has a raw subscription in a TakenByLoop group, a timer and a service; a client in the other
context calls the service while the loop runs.
"""
import threading
import time

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.signals import SignalHandlerOptions  # noqa: E402

from std_msgs.msg import UInt8  # noqa: E402
from lifecycle_msgs.srv import GetState  # noqa: E402

from msg_bridge.qos import EVENTS  # noqa: E402
from transition_detector.nodes import waitset  # noqa: E402

pytestmark = [pytest.mark.timeout(60),
              pytest.mark.skipif(not waitset.AVAILABLE, reason="this rclpy has no wait set to use")]


@pytest.fixture()
def two_contexts():
    from rosutil import ros_env

    ros_env(40)
    ctxs = [rclpy.Context(), rclpy.Context()]
    for c in ctxs:
        rclpy.init(context=c, signal_handler_options=SignalHandlerOptions.NO)
    try:
        yield ctxs
    finally:
        for c in ctxs:
            rclpy.try_shutdown(context=c)


def test_the_loop_takes_raw_messages_services_timers_and_rebuilds(two_contexts):
    ctx_pub, ctx_loop = two_contexts
    pub_node = rclpy.create_node("ws_pub", context=ctx_pub)
    loop_node = rclpy.create_node("ws_loop", context=ctx_loop)
    got, got2, ticks, calls = [], [], [], []
    group = waitset.TakenByLoop()
    sub = loop_node.create_subscription(UInt8, "/ws_test/a", got.append, EVENTS, raw=True, callback_group=group)

    def answer(req, resp):
        calls.append(1)
        resp.current_state.label = "answered"
        return resp

    loop_node.create_service(GetState, "/ws_test/trigger", answer)
    ex = SingleThreadedExecutor(context=ctx_loop)
    ex.add_node(loop_node)
    order = []  # per call of after_wake: the messages taken so far
    loop = waitset.WaitSetLoop(loop_node, ex, after_wake=lambda: order.append(len(got) + len(got2)))
    # an executor never runs a TakenByLoop subscription
    assert not ex.can_execute(sub)

    pub = pub_node.create_publisher(UInt8, "/ws_test/a", EVENTS)
    pub2 = pub_node.create_publisher(UInt8, "/ws_test/b", EVENTS)
    client = pub_node.create_client(GetState, "/ws_test/trigger")
    answers = []
    state = {"phase": 0, "t": time.monotonic()}

    def tick():  # runs in the loop's housekeeping: drives the test
        ticks.append(1)
        if state["phase"] == 0 and len(got) >= 20:
            # swap the taken subscription: the loop must rebuild its wait set and take the new one
            loop_node.destroy_subscription(sub)
            loop_node.create_subscription(UInt8, "/ws_test/b", got2.append, EVENTS, raw=True, callback_group=group)
            state["phase"] = 1
        elif state["phase"] == 1 and len(got2) >= 20 and answers:
            loop.stop()
        if time.monotonic() - state["t"] > 40:
            loop.stop()

    loop_node.create_timer(0.05, tick)

    th = threading.Thread(target=_feed, args=(ctx_pub, pub_node, (pub, pub2), client, loop, state, answers),
                          daemon=True)
    th.start()
    try:
        loop.run()
    finally:
        state["phase"] = 2
        loop._stop = True  # the feeder stops too
        th.join(timeout=10)
    assert len(got) >= 20 and len(got2) >= 20, (len(got), len(got2))
    assert all(isinstance(m, bytes) for m in got + got2)  # raw: the CDR bytes
    assert UInt8(data=got[5][4]).data == got[5][4]  # header, then the byte
    assert answers == ["answered"] and calls == [1]      # the service answered between samples
    assert ticks and loop.serviced >= len(ticks)   # the timer ran through the executor
    assert loop.rebuilds == 1
    assert loop.wakes >= 40 and loop.checks > 0
    # after_wake: once per wake, after that wake's callbacks (the last call saw every message taken)
    assert loop.wakes == len(order) and order == sorted(order) and order[-1] == len(got) + len(got2)


def test_ready_check_sees_a_due_timer(two_contexts):
    _, ctx = two_contexts
    node = rclpy.create_node("ws_check", context=ctx, start_parameter_services=False)
    fired = []
    node.create_timer(0.01, lambda: fired.append(1))
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    loop = waitset.WaitSetLoop(node, ex)
    with loop.ready_check() as ready:
        time.sleep(0.03)
        assert ready()
        assert loop.service() and fired
        assert not ready()  # called: not due again for 10 ms


def _feed(ctx, node, pubs, client, loop, state: dict, answers: list) -> None:
    """The other context: publish on the topic of the phase, call the service once, until the loop stops."""
    pex = SingleThreadedExecutor(context=ctx)
    pex.add_node(node)
    end = time.monotonic() + 40
    i = 0
    while time.monotonic() < end and not loop._stop:
        pubs[0 if state["phase"] == 0 else 1].publish(UInt8(data=i % 256))
        i += 1
        if not answers and client.service_is_ready() and not state.get("asked"):
            state["asked"] = True
            fut = client.call_async(GetState.Request())
            fut.add_done_callback(lambda f: answers.append(f.result().current_state.label))
        pex.spin_once(timeout_sec=0.005)
