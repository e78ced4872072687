"""The eWalk's hip motors: MyActuator (Gyems) RMD X8 Pro on CAN, with python-can.

Protocol (MyActuator "Servo Motor Control Protocol", driver V3, CAN 1 Mbit/s,
standard 11-bit identifiers, 8 data bytes, little endian):

* request to motor ``n`` (1-32) on ``0x140 + n``, reply on ``0x240 + n``;
* ``0x92`` read multi-turn angle: reply ``DATA[4:8]`` = int32 output-shaft
  angle, 0.01 deg/LSB;
* ``0x9C`` read motor status 2: reply ``DATA[1]`` int8 temperature (deg C),
  ``DATA[2:4]`` int16 torque current (0.01 A), ``DATA[4:6]`` int16
  output-shaft speed (1 dps/LSB), ``DATA[6:8]`` int16 angle (1 deg/LSB).

The joint angle is ``direction * angle / gear_ratio - zero_deg``: ``gear_ratio``
is any transmission between the motor's output shaft and the hip (1 on the
eWalk's direct drive), ``direction`` +1/-1 makes flexion positive on each side,
``zero_deg`` is the homing zero (the joint angle reading with the thigh
vertical).  :class:`RmdConfig` holds and checks these; :class:`RmdSource` is the
``can`` driver (it opens the bus and polls both motors); :class:`SimulatedRmd`
answers the same frames on python-can's ``virtual`` bus for tests and demos.
"""

from __future__ import annotations

import math
import struct
import threading
import time
from dataclasses import dataclass
from typing import Callable, Sequence

from .base import DeviceSource, DriverConfigError, DriverError, JointReading, Sample, pair, positive, shown

__all__ = [
    "CMD_READ_ANGLE", "CMD_READ_STATUS2", "request", "parse_angle", "parse_status2",
    "RmdConfig", "RmdHips", "RmdSource", "SimulatedRmd", "angle_reply", "status2_reply",
]

CMD_READ_ANGLE = 0x92
CMD_READ_STATUS2 = 0x9C
REQUEST_BASE = 0x140
REPLY_BASE = 0x240


def request(cmd: int) -> bytes:
    return bytes([cmd, 0, 0, 0, 0, 0, 0, 0])


def parse_angle(data: bytes) -> float:
    """Multi-turn output-shaft angle in degrees from a ``0x92`` reply."""
    if len(data) != 8 or data[0] != CMD_READ_ANGLE:
        raise ValueError(f"not a 0x92 reply: {bytes(data).hex()}")
    return struct.unpack_from("<i", data, 4)[0] * 0.01


def parse_status2(data: bytes) -> tuple[int, float, float]:
    """``(temperature degC, torque current A, speed deg/s)`` from a ``0x9C`` reply."""
    if len(data) != 8 or data[0] != CMD_READ_STATUS2:
        raise ValueError(f"not a 0x9C reply: {bytes(data).hex()}")
    temp, iq, speed, _deg = struct.unpack_from("<bhhh", data, 1)
    return temp, iq * 0.01, float(speed)


def angle_reply(angle_deg: float) -> bytes:
    return bytes([CMD_READ_ANGLE, 0, 0, 0]) + struct.pack("<i", int(round(angle_deg * 100)))


def status2_reply(speed_dps: float, angle_deg: float, temp_c: int = 35, iq_a: float = 0.0) -> bytes:
    clamp = lambda v: max(-32768, min(32767, int(round(v))))  # noqa: E731
    return bytes([CMD_READ_STATUS2]) + struct.pack("<bhhh", temp_c, clamp(iq_a * 100), clamp(speed_dps),
                                                   clamp(angle_deg))


def _motor_settings(ids, gear_ratio, direction, zero_deg, timeout_s) -> tuple:
    """The motor settings checked and normalised: ``(ids, gear_ratio, direction, zero_deg, timeout_s)``."""
    try:
        good = pair("can_ids", ids, int)
    except DriverConfigError:
        good = None
    if good is None or not all(1 <= i <= 32 for i in good) or good[0] == good[1]:
        raise DriverConfigError(f"can_ids: {shown(ids)}; need two different motor ids in 1..32 (left, right)")
    try:
        d = pair("direction", direction)
    except DriverConfigError:
        d = None
    if d is None or any(x not in (1.0, -1.0) for x in d):
        raise DriverConfigError(f"direction: {shown(direction)}; need two values (left, right), each 1 or -1")
    return (good, positive("gear_ratio", gear_ratio), d, pair("zero_deg", zero_deg),
            positive("can_timeout_s", timeout_s))


@dataclass(frozen=True)
class RmdConfig:
    """The ``can`` driver's settings (the bridge's ``can_*``, ``gear_ratio``, ``direction``, ``zero_deg``).

    Checked when built: two different ids in 1..32, ``direction`` +1/-1 per side,
    ``gear_ratio`` and ``timeout_s`` > 0, an ``interface`` python-can knows and a
    ``channel``; :class:`DriverConfigError` names the parameter otherwise.
    """

    interface: str = "socketcan"
    channel: str = "can0"
    ids: tuple[int, int] = (1, 2)
    gear_ratio: float = 1.0
    direction: tuple[float, float] = (1.0, 1.0)
    zero_deg: tuple[float, float] = (0.0, 0.0)
    timeout_s: float = 0.004

    def __post_init__(self) -> None:
        for k, v in zip(("ids", "gear_ratio", "direction", "zero_deg", "timeout_s"),
                        _motor_settings(self.ids, self.gear_ratio, self.direction, self.zero_deg, self.timeout_s)):
            object.__setattr__(self, k, v)
        try:
            from can.interfaces import VALID_INTERFACES
        except ImportError:
            raise DriverConfigError("can_interface: python-can is not installed (pip install python-can)") from None
        if self.interface not in VALID_INTERFACES:
            raise DriverConfigError(f"can_interface: {self.interface!r} unknown to python-can; allowed: "
                                    f"{', '.join(sorted(VALID_INTERFACES))}")
        if not isinstance(self.channel, str) or not self.channel:
            raise DriverConfigError(f"can_channel: {self.channel!r}; need a channel name (can0, ...)")


class RmdHips:
    """Poll both hip motors once per call of :meth:`read`.

    ``bus`` is a python-can ``BusABC`` (``can.Bus(interface="socketcan",
    channel="can0")`` on the exoskeleton computer).  A motor that does not
    answer within ``timeout_s`` raises :class:`DriverError` naming its id; the
    caller decides how often to retry.
    """

    def __init__(self, bus, ids: Sequence[int] = (1, 2), gear_ratio: float = 1.0,
                 direction: Sequence[float] = (1.0, 1.0), zero_deg: Sequence[float] = (0.0, 0.0),
                 timeout_s: float = 0.005, read_speed: bool = True) -> None:
        ids, gear_ratio, direction, zero_deg, timeout_s = _motor_settings(ids, gear_ratio, direction, zero_deg,
                                                                          timeout_s)
        self.bus = bus
        self.ids = ids
        self.gear_ratio = gear_ratio
        self.direction = direction
        self.zero_deg = zero_deg
        self.timeout_s = timeout_s
        self.read_speed = read_speed
        self.errors = 0

    def _ask(self, motor: int, cmd: int) -> bytes:
        import can

        try:
            self.bus.send(can.Message(arbitration_id=REQUEST_BASE + motor, data=request(cmd), is_extended_id=False))
        except can.CanError as err:
            self.errors += 1
            raise DriverError(f"CAN send to motor {motor} failed: {err}") from err
        want = REPLY_BASE + motor
        remaining = self.timeout_s
        end = time.monotonic() + remaining
        while remaining > 0:
            msg = self.bus.recv(timeout=remaining)
            if msg is not None and msg.arbitration_id == want and len(msg.data) == 8 and msg.data[0] == cmd:
                return bytes(msg.data)
            remaining = end - time.monotonic()
        self.errors += 1
        raise DriverError(f"motor {motor} (reply id 0x{want:03x}) did not answer 0x{cmd:02X} within "
                          f"{self.timeout_s * 1000:.1f} ms")

    def read(self) -> JointReading:
        out = []
        for side, motor in enumerate(self.ids):
            ang = parse_angle(self._ask(motor, CMD_READ_ANGLE))
            spd = parse_status2(self._ask(motor, CMD_READ_STATUS2))[2] if self.read_speed else math.nan
            d = self.direction[side]
            out.append((d * ang / self.gear_ratio - self.zero_deg[side], d * spd / self.gear_ratio))
        return JointReading(out[0][0], out[1][0], out[0][1], out[1][1])


class RmdSource(DeviceSource):
    """The ``can`` driver: open the bus of an :class:`RmdConfig`, poll both motors per sample.

    ``open()`` raises :class:`DriverError` when the bus cannot be opened or a
    motor does not answer its first request (it names which); no loads.
    """

    name = "CAN motors"

    def connect(self) -> RmdHips:
        import can

        c = self.config
        try:
            bus = can.Bus(interface=c.interface, channel=c.channel)
        except (can.CanError, OSError, ValueError) as err:
            raise DriverError(f"cannot open CAN {c.interface}:{c.channel}: {err}") from err
        hips = RmdHips(bus, c.ids, c.gear_ratio, c.direction, c.zero_deg, timeout_s=c.timeout_s)
        try:
            hips.read()  # both motors answer, or we say which does not
        except DriverError:
            bus.shutdown()
            raise
        return hips

    def poll(self, device: RmdHips, stamp_ns: int) -> Sample:
        j = device.read()
        return Sample(stamp_ns, j.left_deg, j.right_deg, j.left_dps, j.right_dps, None, None)

    def disconnect(self, device: RmdHips) -> None:
        try:
            device.bus.shutdown()
        except Exception:  # noqa: BLE001 - closing a dead bus must not mask the first error
            pass


class SimulatedRmd:
    """Two RMD motors answering ``0x92``/``0x9C`` on a python-can bus.

    ``angles(t_monotonic) -> (left_deg, right_deg)`` gives the output-shaft
    angles; ``silent`` makes a motor stop answering (a dead sensor).
    """

    def __init__(self, channel: str, angles: Callable[[], tuple[float, float]], ids: Sequence[int] = (1, 2),
                 interface: str = "virtual") -> None:
        import can

        self.bus = can.Bus(interface=interface, channel=channel, receive_own_messages=False)
        self.angles = angles
        self.ids = tuple(ids)
        self.silent: set[int] = set()
        self.answered = 0
        self._last = {i: (None, 0.0) for i in self.ids}
        self._speed = dict.fromkeys(self.ids, 0.0)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="simulated-rmd", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        import can

        while not self._stop.is_set():
            msg = self.bus.recv(timeout=0.05)
            if msg is None or not (REQUEST_BASE < msg.arbitration_id <= REQUEST_BASE + 32):
                continue
            motor = msg.arbitration_id - REQUEST_BASE
            if motor not in self.ids or motor in self.silent:
                continue
            now = time.monotonic()
            ang = self.angles()[self.ids.index(motor)]
            if msg.data[0] == CMD_READ_ANGLE:
                prev_t, prev_a = self._last[motor]
                if prev_t is not None and now > prev_t:
                    self._speed[motor] = (ang - prev_a) / (now - prev_t)
                self._last[motor] = (now, ang)
                data = angle_reply(ang)
            elif msg.data[0] == CMD_READ_STATUS2:
                data = status2_reply(self._speed[motor], ang)
            else:
                continue
            self.bus.send(can.Message(arbitration_id=REPLY_BASE + motor, data=data, is_extended_id=False))
            self.answered += 1

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
        self.bus.shutdown()
