"""A scripted P2OS client over a plain TCP socket (the real codec, nothing else): the acceptance motions
of issue 14, run against `difnav emulate` and, where one is available, against AMRISim.

Timing is read from the SIPs, not the wall clock: every SIP stands for one period of the robot's
motion, so "3 s of ROTATE" is 30 SIPs after the first one that shows the turn.
"""

from __future__ import annotations

import math
import socket
import time
from dataclasses import dataclass

from difnav_cli.robot import p2os

ANGLE = 360.0 / 4096


@dataclass
class Seen:
    """One SIP as the client saw it: pose (mm, mm, deg unwrapped since the first SIP) and flags."""

    x: float
    y: float
    th: float
    moving: bool
    turning: bool
    control: float   # heading setpoint, deg (-180..180)


class ScriptedClient:
    def __init__(self, host: str, port: int, dist_conv: float = 0.84, timeout: float = 10.0):
        self.sock = socket.create_connection((host, port), timeout=timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.dec = p2os.Decoder()
        self.odo = p2os.OdometryUnwrap(dist_conv)
        self.timeout = timeout
        self._pending: list[p2os.Packet] = []
        self._th: float | None = None
        self.last: Seen | None = None
        self.ident: p2os.RobotId | None = None

    # -- packets ----------------------------------------------------------------------------------
    def send(self, *packets: bytes) -> None:
        self.sock.sendall(b"".join(packets))

    def _next_packet(self) -> p2os.Packet:
        end = time.monotonic() + self.timeout
        while not self._pending:
            if time.monotonic() > end:
                raise TimeoutError("no packet from the robot")
            data = self.sock.recv(4096)
            if not data:
                raise ConnectionError("the robot closed the connection")
            self._pending += self.dec.feed(data)
        return self._pending.pop(0)

    def connect(self) -> p2os.RobotId:
        for pkt, want in ((p2os.sync0(), 0), (p2os.sync1(), 1), (p2os.sync2(), 2)):
            self.send(pkt)
            while True:
                got = self._next_packet()
                if got.type == want:
                    break
        self.ident = p2os.decode_sync2_reply(got)
        self.send(p2os.open_(), p2os.enable(True), p2os.sonar(True))
        self.sip()
        return self.ident

    def sip(self) -> Seen:
        """The next SIP (keeps the watchdog fed with a PULSE)."""
        while True:
            pkt = self._next_packet()
            if pkt.type in p2os.SIP_TYPES:
                break
        s = p2os.decode_sip(pkt)
        x, y, th = self.odo.update(s.xpos, s.ypos, s.thpos)
        deg = math.degrees(th)
        if self._th is None:
            self._th = deg
        else:
            self._th += (deg - self._th + 180.0) % 360.0 - 180.0
        ctl = ((s.control * ANGLE) + 180.0) % 360.0 - 180.0
        self.last = Seen(x, y, self._th, s.moving, s.lvel != s.rvel, ctl)
        self.send(p2os.pulse())
        return self.last

    def sips(self, n: int) -> list[Seen]:
        return [self.sip() for _ in range(n)]

    def until_stopped(self, limit: int = 100, settle: int = 3) -> list[Seen]:
        """SIPs until the robot has moved and then reads stopped ``settle`` times in a row."""
        seen: list[Seen] = []
        still = 0
        for _ in range(limit):
            s = self.sip()
            seen.append(s)
            still = still + 1 if not s.moving else 0
            if still >= settle and any(p.moving for p in seen):
                return seen
        raise AssertionError(f"did not come to rest within {limit} SIPs")

    def close(self) -> None:
        try:
            self.send(p2os.stop(), p2os.vel(0), p2os.rvel(0), p2os.enable(False), p2os.close())
        finally:
            self.sock.close()


@dataclass
class Result:
    """What the acceptance script saw (mm, deg), for the assertions and the report."""

    after_move: Seen
    move_sips: list[Seen]
    head0_sips: list[Seen]
    after_dhead: Seen
    dhead_sips: list[Seen]
    rotate_onset: Seen
    rotate_3s: Seen
    after_rotate: Seen


def acceptance(c: ScriptedClient) -> Result:
    """MOVE 300, HEAD 0, DHEAD -90, ROTATE 20 for 3 s (then RVEL 0), each after the last has ended."""
    c.sips(3)
    c.send(p2os.command(p2os.MOVE, 300))
    move = c.until_stopped()
    c.send(p2os.command(p2os.HEAD, 0))
    head0 = c.sips(10)
    c.send(p2os.command(p2os.DHEAD, -90))
    dhead = c.until_stopped()
    before = c.last
    c.send(p2os.command(p2os.ROTATE, 20))
    for _ in range(20):
        onset = c.sip()
        if abs(onset.th - before.th) > 0.2:
            break
    else:
        raise AssertionError("ROTATE 20 did not start turning")
    # The onset SIP carries the first period of the turn: 29 more make 3 s.
    at3 = c.sips(29)[-1]
    c.send(p2os.rvel(0))
    c.until_stopped(settle=3)
    return Result(move[-1], move, head0, dhead[-1], dhead, onset, at3, c.last)
