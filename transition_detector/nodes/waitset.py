"""A node's sample path over one rcl wait set with raw takes, the rest through an executor.

rclpy's executors spend 30-130 us of CPU per message around the callback (docs/BENCHMARKS.md); the wait
set of rcl with a raw ``take_message`` is what they call underneath.  rclpy 7.1.6 exposes it only through its
private implementation module (``rclpy.impl.implementation_singleton.rclpy_implementation``: ``WaitSet``,
``Subscription.take_message``), so everything that touches it is here, and :data:`AVAILABLE` says whether
this rclpy has it (the node falls back to the EventsExecutor when it does not).

How :class:`WaitSetLoop` divides the work:

* subscriptions created with ``callback_group=`` a :class:`TakenByLoop` group are never run by an executor
  (the group refuses them); the loop waits on them with rclpy's SIGINT/SIGTERM guard condition, takes each
  ready one once per wake and calls its callback with what ``take_message`` returns (bytes when the
  subscription is ``raw``);
* everything else the node has (timers, lifecycle and parameter services, QoS event handlers) stays with an
  ordinary executor: every ``housekeeping_s`` (50 ms) the loop checks, with a zero-timeout wait on the
  node's services and timers (one wait set, kept), whether any is ready, and only then runs the executor's
  ready callbacks (``wait_for_ready_callbacks(timeout_sec=0)``, as ``spin_once(0)`` does) until none is (at
  most 32 at a time); the QoS event handlers are serviced that way once a second.  The
  wait on the sensor topics never sleeps past the next check, so an idle node still answers its services
  within ``housekeeping_s``;
* ``after_wake`` (optional) is called after each wake's callbacks, before the next wait: the detector node
  publishes there what its steps queued;
* a callback that adds or destroys a taken subscription (a lifecycle cleanup/configure) makes the loop
  rebuild its wait set before it waits again.

SIGINT/SIGTERM: rclpy's signal handler triggers the guard condition, so the wait returns at once; the
Python handler the node installed (``nodes.common.run_node``) then raises ``KeyboardInterrupt`` in the
loop, or the context is no longer ok and :meth:`WaitSetLoop.run` returns.
"""

from __future__ import annotations

import time
from contextlib import ExitStack

from rclpy.callback_groups import CallbackGroup
from rclpy.executors import Executor, ShutdownException, TimeoutException

try:  # the private implementation module of rclpy 7.1.6 (Jazzy)
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
    from rclpy.signals import SignalHandlerGuardCondition

    AVAILABLE = all(hasattr(_rclpy, n) for n in ("WaitSet", "Subscription")) and \
        all(hasattr(_rclpy.WaitSet, n) for n in ("clear_entities", "add_subscription", "add_guard_condition",
                                                 "add_service", "add_timer", "wait", "is_ready")) and \
        hasattr(_rclpy.Subscription, "take_message")
except ImportError:  # pragma: no cover - another rclpy
    _rclpy = SignalHandlerGuardCondition = None
    AVAILABLE = False

__all__ = ["AVAILABLE", "TakenByLoop", "WaitSetLoop", "ReadyCheck"]

_WAITABLES_EVERY_S = 1.0   # QoS event handlers (incompatible QoS, lost messages) are serviced this often
_MAX_CALLBACKS = 32        # executor callbacks run per housekeeping, at most


class TakenByLoop(CallbackGroup):
    """A callback group no executor runs: its subscriptions are taken by a :class:`WaitSetLoop`."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


class WaitSetLoop:
    """Run ``node`` until its context shuts down: the :class:`TakenByLoop` subscriptions from one wait set,
    the rest through ``executor`` (which must have the node added).

    Attributes (counters, updated at each housekeeping check): ``wakes`` (returns from the sensor wait),
    ``checks`` (housekeeping checks), ``serviced`` (executor callbacks run), ``rebuilds`` (wait sets rebuilt
    after the node's subscriptions, services or timers changed).
    """

    def __init__(self, node, executor: Executor, housekeeping_s: float = 0.05, after_wake=None) -> None:
        if not AVAILABLE:
            raise RuntimeError("this rclpy has no WaitSet / take_message in its implementation module")
        self.node = node
        self.executor = executor
        self.context = node.context
        self.housekeeping_ns = int(housekeeping_s * 1e9)
        self.after_wake = after_wake
        self.wakes = self.checks = self.serviced = self.rebuilds = 0
        self._stop = False

    def stop(self) -> None:
        """Make :meth:`run` return after its current wake (call from a callback)."""
        self._stop = True

    def taken_subscriptions(self) -> list:
        return [s for s in self.node.subscriptions if isinstance(s.callback_group, TakenByLoop)]

    def run(self) -> None:
        """Loop until the context shuts down or :meth:`stop`; a signal ends it within one wake."""
        sigint = SignalHandlerGuardCondition(self.context)
        try:
            while self.context.ok() and not self._stop:
                if not self._run_with(self._entities(), sigint):
                    return
                self.rebuilds += 1
        except KeyboardInterrupt:
            self._settle()
            raise
        finally:
            sigint.destroy()

    def _settle(self, budget_s: float = 0.2) -> None:
        """After a signal, wait until rclpy's own signal thread has shut the context down.

        That thread triggers the guard condition (which wakes this loop at once) and only then calls
        ``rcl_shutdown``; a ``try_shutdown`` of the main thread in between fails ("rcl_shutdown already
        called") or crashes.  Waits only while rclpy's handlers are installed, ``budget_s`` at most."""
        if _rclpy.get_current_signal_handlers_options() == _rclpy.SignalHandlerOptions.NO:
            return
        end = time.monotonic() + budget_s
        while self.context.ok() and time.monotonic() < end:
            time.sleep(0.0005)

    def _entities(self) -> tuple:
        """What the loop waits on: the taken subscriptions, and the services and timers it checks."""
        node = self.node
        return self.taken_subscriptions(), list(node.services), list(node.timers)

    def _run_with(self, entities: tuple, sigint) -> bool:
        """Wait on ``entities`` until they change (True: rebuild) or the loop ends (False)."""
        subs, services, timers = entities
        ctx = self.context
        with ExitStack() as stack, ReadyCheck(ctx, services, timers) as others_ready:
            for e in (*subs, sigint):  # held: a destroy waits for the rebuild
                stack.enter_context(e.handle)
            stack.enter_context(ctx.handle)
            ws = _rclpy.WaitSet(len(subs), 1, 0, 0, 0, 0, ctx.handle)
            # destroyed now, not when a traceback that holds this frame is freed after the context is gone
            stack.callback(ws.destroy_when_not_in_use)
            entries = [(s.handle, s.msg_type, s.raw, s.callback) for s in subs]
            return self._wait_loop(ws, entries, sigint.handle, others_ready, entities)

    def _wait_loop(self, ws, entries: list, gc, others_ready, entities: tuple) -> bool:
        """The sample path: wait, take each ready subscription once, call its callback; housekeeping every
        ``housekeeping_s``.  True: the entities changed (rebuild); False: stop."""
        ctx = self.context
        handles = [e[0] for e in entries]
        clear, add_sub, add_gc, wait, is_ready = (ws.clear_entities, ws.add_subscription,
                                                  ws.add_guard_condition, ws.wait, ws.is_ready)
        mono = time.monotonic_ns
        hk = self.housekeeping_ns
        next_check = mono() + hk
        next_waitables = 0
        timeout = hk
        wakes = 0
        after = self.after_wake
        while True:
            clear()
            for h in handles:
                add_sub(h)
            add_gc(gc)
            wait(timeout)
            wakes += 1
            i = 0
            for h, msg_type, raw, callback in entries:
                if is_ready("subscription", i):
                    got = h.take_message(msg_type, raw)
                    if got is not None:
                        callback(got[0])
                i += 1
            if after is not None:
                after()
            now = mono()
            timeout = next_check - now
            if timeout > 0:
                continue
            self.wakes += wakes
            wakes = 0
            next_check = now + hk
            timeout = hk
            if not ctx.ok() or self._stop:
                return False
            self.checks += 1
            waitables = now >= next_waitables
            if waitables:
                next_waitables = now + int(_WAITABLES_EVERY_S * 1e9)
            if (waitables or others_ready()) and self.service():
                if not _same(self._entities(), entities):
                    return True
            if not ctx.ok() or self._stop:
                return False

    def service(self) -> bool:
        """Run the executor's ready callbacks (``_MAX_CALLBACKS`` at most); True if any ran."""
        ran = 0
        ex = self.executor
        while ran < _MAX_CALLBACKS:
            try:
                handler, _entity, _node = ex.wait_for_ready_callbacks(timeout_sec=0)
            except (TimeoutException, ShutdownException):
                break
            handler()
            err = handler.exception()
            if err is not None:
                raise err
            ran += 1
        self.serviced += ran
        return ran > 0

    def ready_check(self) -> "ReadyCheck":
        """The loop's housekeeping check on the node's services and timers as it is now (for measuring it)."""
        _subs, services, timers = self._entities()
        return ReadyCheck(self.context, services, timers)


class ReadyCheck:
    """A context manager: ``with ReadyCheck(ctx, services, timers) as ready: ready()`` is True when any of
    them is ready (a zero-timeout wait on one wait set, kept)."""

    def __init__(self, context, services: list, timers: list) -> None:
        self.context, self.services, self.timers = context, services, timers
        self._stack = ExitStack()

    def __enter__(self):
        st = self._stack.__enter__()
        for e in (*self.services, *self.timers):
            st.enter_context(e.handle)
        st.enter_context(self.context.handle)
        ws = _rclpy.WaitSet(0, 0, len(self.timers), 0, len(self.services), 0, self.context.handle)
        st.callback(ws.destroy_when_not_in_use)
        srv, tmr = [s.handle for s in self.services], [t.handle for t in self.timers]
        return lambda: _any_ready(ws, srv, tmr)

    def __exit__(self, *exc) -> None:
        self._stack.__exit__(*exc)


def _any_ready(ws, services: list, timers: list) -> bool:
    ws.clear_entities()
    for h in services:
        ws.add_service(h)
    for h in timers:
        ws.add_timer(h)
    ws.wait(0)
    is_ready = ws.is_ready
    return any(is_ready("service", i) for i in range(len(services))) or \
        any(is_ready("timer", i) for i in range(len(timers)))


def _same(a: tuple, b: tuple) -> bool:
    return all(len(x) == len(y) and all(p is q for p, q in zip(x, y)) for x, y in zip(a, b))
