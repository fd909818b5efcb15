#!/usr/bin/env python3
"""The somalab wire protocol (docs/protocol.md) in Python, standard library only.

A robot (or a simulator, or a test rig) talks to `somalab serve`:

    from somalab_bridge import Robot
    with Robot(("127.0.0.1", 9870), sensors=["x0", "x1"], motors=["y0", "y1"],
               ranges=[(-2, 2), (-2, 2)], control_hz=100.0) as robot:
        for k in range(6000):
            y = robot.step(read_sensors())      # one sensor packet, one motor packet
            apply(y)

and anyone can change a parameter of the running brain:

    set_param(("127.0.0.1", 9870), "brain.kappa=0.3")

From the shell: `python3 somalab_bridge.py param 127.0.0.1:9870 brain.kappa=0.3`, or
`python3 somalab_bridge.py demo 127.0.0.1:9870 6000` for two damped servo-oscillators (the
`oscillators` body of somalab) in lock-step.
"""

import os
import random
import socket
import struct
import sys
import time
import zlib

MAGIC = b"SOMA"
VERSION = 1
HELLO, SENSORS, MOTORS, PARAM, HEARTBEAT, BYE, ACK = range(1, 8)
FLAG_F64, FLAG_LOCKSTEP = 1, 2
_HEADER = struct.Struct("<4sBBBBIIdH6x")  # 32 bytes, little-endian (docs/protocol.md §2)


class ProtocolError(ValueError):
    """A datagram that is no valid packet; `kind` names the check it failed."""

    def __init__(self, kind, message):
        super().__init__(message)
        self.kind = kind


def encode(kind, session, seq, time_s, values=None, payload=b"", flags=FLAG_F64):
    """One packet: `values` (numbers, as f64 or f32 after `flags`) or `payload` bytes."""
    if values is not None:
        fmt = "<%d%s" % (len(values), "d" if flags & FLAG_F64 else "f")
        payload = struct.pack(fmt, *values)
        count = len(values)
    else:
        count = len(payload)
    if count > 0xFFFF:
        raise ValueError("%d items do not fit one packet" % count)
    head = _HEADER.pack(MAGIC, VERSION, kind, flags, 0, session, seq, time_s, count)
    body = head + payload
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


def decode(data):
    """(kind, flags, session, seq, time, payload) of a datagram; values are decoded by
    `values()`. Raises ProtocolError for anything malformed."""
    if len(data) < _HEADER.size + 4:
        raise ProtocolError("short", "%d bytes" % len(data))
    magic, version, kind, flags, _, session, seq, time_s, count = _HEADER.unpack_from(data)
    if magic != MAGIC:
        raise ProtocolError("magic", "wrong magic")
    if version != VERSION:
        raise ProtocolError("version", "version %d" % version)
    if not HELLO <= kind <= ACK:
        raise ProtocolError("kind", "kind %d" % kind)
    size = count * (8 if flags & FLAG_F64 else 4) if kind in (SENSORS, MOTORS) else count
    if len(data) != _HEADER.size + size + 4:
        raise ProtocolError("length", "%d bytes, header says %d" % (len(data), _HEADER.size + size + 4))
    (crc,) = struct.unpack_from("<I", data, _HEADER.size + size)
    if zlib.crc32(data[: _HEADER.size + size]) & 0xFFFFFFFF != crc:
        raise ProtocolError("checksum", "checksum mismatch")
    return kind, flags, session, seq, time_s, data[_HEADER.size : _HEADER.size + size]


def values(flags, payload):
    """The numbers of a sensors or motors payload."""
    w, c = (8, "d") if flags & FLAG_F64 else (4, "f")
    return list(struct.unpack("<%d%s" % (len(payload) // w, c), payload))


def hello_payload(sensors, motors, ranges, control_hz, probes=()):
    """The payload of a robot's hello (docs/protocol.md §4)."""
    head = struct.pack("<HHHHd", len(sensors), len(motors), len(probes), 0, control_hz)
    rng = b"".join(struct.pack("<dd", lo, hi) for lo, hi in ranges)
    names = "\n".join(list(sensors) + list(motors) + list(probes)).encode()
    return head + rng + names


def _session():
    return random.SystemRandom().randrange(1, 2**32)


class Robot:
    """A robot in lock-step with `somalab serve`: each `step` sends the sensors and waits for
    the motor commands of the same tick, resending after `retry_s`."""

    def __init__(self, addr, sensors, motors, ranges, control_hz, retry_s=0.05, give_up_s=10.0):
        self.addr = addr
        self.n_motors = len(motors)
        self.dt = 1.0 / control_hz
        self.retry_s = retry_s
        self.give_up_s = give_up_s
        self.session = _session()
        self.seq = 0
        self.retries = 0
        self.malformed = 0
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect(addr)
        self._hello = encode(HELLO, self.session, 0, 0.0,
                             payload=hello_payload(sensors, motors, ranges, control_hz),
                             flags=FLAG_F64 | FLAG_LOCKSTEP)
        self.welcome = self._ask(self._hello, 0)

    def _receive(self, timeout):
        self.sock.settimeout(timeout)
        try:
            data = self.sock.recv(70000)
        except (socket.timeout, ConnectionRefusedError):
            return None
        try:
            return decode(data)
        except ProtocolError:
            self.malformed += 1
            return None

    def _ask(self, packet, seq):
        """Sends `packet` until an ack of `seq` comes; returns its text."""
        start = time.monotonic()
        while time.monotonic() - start < self.give_up_s:
            self.sock.send(packet)
            p = self._receive(0.2)
            if p and p[0] == ACK and p[3] == seq:
                text = p[5].decode()
                if text.startswith("error"):
                    raise RuntimeError("the brain refused: " + text)
                return text
        raise TimeoutError("no brain answered at %s:%d" % self.addr)

    def step(self, sensors):
        """One tick: sends `sensors`, returns the brain's commands (clamped to [-1, 1])."""
        packet = encode(SENSORS, self.session, self.seq, self.seq * self.dt, values=sensors)
        self.sock.send(packet)
        start = time.monotonic()
        while True:
            p = self._receive(self.retry_s)
            if p is None:
                if time.monotonic() - start > self.give_up_s:
                    raise TimeoutError("no answer to tick %d" % self.seq)
                self.retries += 1
                self.sock.send(packet)
                continue
            kind, flags, _, seq, _, payload = p
            if kind == HELLO:  # the brain restarted and asks who we are
                self.sock.send(self._hello)
            elif kind == MOTORS and seq == self.seq:
                y = values(flags, payload)
                if len(y) == self.n_motors:
                    self.seq += 1
                    return [max(-1.0, min(1.0, v)) for v in y]

    def close(self):
        """Says bye (the brain then writes its run directory) and closes the socket."""
        packet = encode(BYE, self.session, self.seq, self.seq * self.dt)
        for _ in range(5):
            self.sock.send(packet)
            p = self._receive(0.1)
            if p and p[0] == ACK:
                break
        self.sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def set_param(addr, assignment, timeout_s=1.5):
    """Changes a parameter of a running brain (`brain.kappa=0.3`, `learning=off`); returns the
    brain's answer, raises RuntimeError when it refuses."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.connect(addr)
    sock.settimeout(0.3)
    packet = encode(PARAM, _session(), 1, 0.0, payload=assignment.encode())
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            sock.send(packet)
            try:
                p = decode(sock.recv(70000))
            except (socket.timeout, ConnectionRefusedError, ProtocolError):
                continue
            if p[0] == ACK and p[3] == 1:
                text = p[5].decode()
                if text.startswith("error"):
                    raise RuntimeError(text)
                return text
        raise TimeoutError("no brain answered at %s:%d" % addr)
    finally:
        sock.close()


def demo(addr, ticks):
    """Two damped servo-oscillators q'' = w^2 (y - q) - gamma q', w = 2 pi rad/s, gamma = 2/s,
    kicked at the start, at 100 Hz: the `oscillators` body of somalab."""
    w2, gamma, dt, sub = (2 * 3.141592653589793) ** 2, 2.0, 0.01, 10
    h = dt / sub
    q, qd, kick = [0.0, 0.0], [0.0, 0.0], [14.0, -9.0]
    noise = random.Random(7)
    sum_y2 = 0.0
    with Robot(addr, ["x0", "x1"], ["y0", "y1"], [(-2, 2), (-2, 2)], 100.0) as robot:
        for k in range(ticks):
            y = robot.step([qi + 1e-4 * noise.gauss(0, 1) for qi in q])
            sum_y2 += sum(v * v for v in y)
            for s in range(sub):
                t = k * dt + s * h
                a = [w2 * (y[i] - q[i]) - gamma * qd[i] + (kick[i] if t < 0.1 else 0.0)
                     for i in range(2)]
                for i in range(2):
                    qd[i] += h * a[i]
                    q[i] += h * qd[i]
        print("ticks %d retries %d malformed %d motor_mean_square %.6f"
              % (ticks, robot.retries, robot.malformed, sum_y2 / (2 * max(ticks, 1))))


def _addr(text):
    host, _, port = text.rpartition(":")
    return host, int(port)


def main(argv):
    if len(argv) >= 3 and argv[0] == "param":
        try:
            print(set_param(_addr(argv[1]), argv[2]))
        except RuntimeError as e:
            print(e, file=sys.stderr)
            return 2
        except TimeoutError as e:
            print(e, file=sys.stderr)
            return 1
        return 0
    if len(argv) >= 2 and argv[0] == "demo":
        demo(_addr(argv[1]), int(argv[2]) if len(argv) > 2 else 6000)
        return 0
    print(__doc__.strip().splitlines()[0], file=sys.stderr)
    print("usage: somalab_bridge.py param HOST:PORT KEY=VALUE | demo HOST:PORT [TICKS]", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
