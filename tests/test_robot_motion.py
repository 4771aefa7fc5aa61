"""The emulator's firmware motion control (MOVE, HEAD, DHEAD, ROTATE, SETV/SETA/SETRV/SETRA and the mode
switching rules), driven through the real codec with explicit times: every expected pose comes from the
closed-form trapezoid below, never from the emulator."""

from __future__ import annotations

import math

import pytest

from difnav_cli.robot import p2os
from difnav_cli.robot.emulator import EmulatorCore, FreeBody

T = 0.1                      # SIP period (s)
DIST, ANGLE = 0.84, 360.0 / 4096  # p2dx: mm per position unit, deg per heading unit


def trapezoid(D: float, vmax: float, a: float, d: float, t: float) -> float:
    """Position at time t (s) of a rest-to-rest move of |D| at most vmax, accelerating at a and braking
    at d (any consistent units), signed like D."""
    s, D = math.copysign(1.0, D), abs(D)
    vp = min(vmax, math.sqrt(2.0 * D * a * d / (a + d)))
    t1, t3 = vp / a, vp / d
    s1, s3 = vp * vp / (2 * a), vp * vp / (2 * d)
    t2 = (D - s1 - s3) / vp
    if t <= t1:
        x = 0.5 * a * t * t
    elif t <= t1 + t2:
        x = s1 + vp * (t - t1)
    elif t <= t1 + t2 + t3:
        u = t1 + t2 + t3 - t
        x = D - 0.5 * d * u * u
    else:
        x = D
    return s * x


def duration(D: float, vmax: float, a: float, d: float) -> float:
    D = abs(D)
    vp = min(vmax, math.sqrt(2.0 * D * a * d / (a + d)))
    return vp / a + vp / d + (D - vp * vp / (2 * a) - vp * vp / (2 * d)) / vp


class Robot:
    """An opened, enabled emulator core (firmware ramps on) and a client-side view of its SIPs."""

    def __init__(self, **kw):
        kw.setdefault("ramp_velocity", True)
        self.core = EmulatorCore(FreeBody(), **kw)
        self.t = 0.0
        self.dec = p2os.Decoder()
        self.odo = p2os.OdometryUnwrap(DIST)
        for pkt in (p2os.sync0(), p2os.sync1(), p2os.sync2(), p2os.open_(), p2os.enable(True)):
            self.core.receive(pkt, 0.0)
        self.sip: p2os.Sip | None = None
        self.x = self.y = self.th = 0.0   # mm, mm, deg (unwrapped)

    def send(self, cmd: int, arg=None) -> bytes:
        return self.core.receive(p2os.command(cmd, arg), self.t)

    def step(self, n: int = 1) -> p2os.Sip:
        for _ in range(n):
            self.core.receive(p2os.pulse(), self.t)   # keep the watchdog fed, as a client does
            self.t = round(self.t + T, 9)
            (pkt,) = self.dec.feed(self.core.tick(self.t))
            self.sip = p2os.decode_sip(pkt)
            prev = self.th
            self.x, self.y, th = self.odo.update(self.sip.xpos, self.sip.ypos, self.sip.thpos)
            d = math.degrees(th) - prev
            self.th = prev + (d + 180.0) % 360.0 - 180.0
        return self.sip

    def run_until_stopped(self, limit: float = 20.0) -> list[p2os.Sip]:
        out = []
        while self.t < limit:
            out.append(self.step())
            if not out[-1].moving and len(out) > 1:
                return out
        raise AssertionError("still moving")


def test_move_follows_the_trapezoid_and_stops_exactly_at_the_distance():
    r = Robot()
    r.send(p2os.MOVE, 300)
    assert not r.core.move_done
    # Defaults (the CONFIG packet): SETV 400 mm/s, accel = decel = 300 mm/s^2: a triangle, peak 300 mm/s.
    total = duration(300, 400, 300, 300)
    assert total == pytest.approx(2.0)
    for k in range(1, 20):
        s = r.step()
        assert r.x == pytest.approx(trapezoid(300, 400, 300, 300, k * T), abs=1.0), k
        assert s.moving and abs(r.y) < 1 and r.th == 0.0
    s = r.step()                                    # t = 2.0: arrived
    assert r.x == pytest.approx(300, abs=DIST) and not s.moving and s.lvel == s.rvel == 0
    assert r.core.move_done
    for _ in range(5):                              # and stays there, done
        assert not r.step().moving and r.x == pytest.approx(300, abs=DIST)


def test_setv_seta_shape_the_move_backwards_with_a_cruise():
    r = Robot()
    for cmd, arg in ((p2os.SETV, 200), (p2os.SETA, 500), (p2os.SETA, -250)):
        r.send(cmd, arg)
    cfg = p2os.decode_config(r.dec.feed(r.send(p2os.CONFIG, 1))[0])
    assert (cfg.extra["transvel_max"], cfg.extra["trans_accel"], cfg.extra["trans_decel"]) == (200, 500, 250)
    r.send(p2os.MOVE, -500)
    total = duration(-500, 200, 500, 250)           # 0.4 s up, 1.9 s at 200 mm/s, 0.8 s down
    assert total == pytest.approx(3.1)
    for k in range(1, 31):
        r.step()
        assert r.x == pytest.approx(trapezoid(-500, 200, 500, 250, k * T), abs=1.0), k
        assert r.sip.moving and -201 <= r.sip.lvel <= 0
    assert not r.step().moving and r.x == pytest.approx(-500, abs=DIST)


def test_seta_sets_the_velocity_ramp_too():
    r = Robot(ramp_velocity=False)                  # the body's own dynamics ... until SETA arrives
    r.send(p2os.VEL, 200)
    r.step()
    assert r.sip.lvel == 200
    r.send(p2os.VEL, 0)
    r.step()
    r.send(p2os.SETA, 100)
    r.send(p2os.VEL, 200)
    r.step()                                        # 100 mm/s^2 for 0.1 s
    assert r.sip.lvel == pytest.approx(10, abs=1)


def test_setv_and_setrv_are_clamped_to_the_top_speeds():
    r = Robot()
    r.send(p2os.SETV, 5000)
    r.send(p2os.SETRV, 1000)
    cfg = p2os.decode_config(r.dec.feed(r.send(p2os.CONFIG, 1))[0])
    assert (cfg.extra["transvel_max"], cfg.extra["rotvel_max"]) == (cfg.transvel_top, cfg.rotvel_top) == (1200, 300)


def test_dhead_turns_relative_to_the_heading_it_finds_and_head_goes_the_short_way():
    r = Robot()
    r.send(p2os.DHEAD, -90)
    # SETRV 100 deg/s, SETRA 100 deg/s^2: a triangle, peak sqrt(100 * 90) = 94.9 deg/s, 1.897 s
    total = duration(-90, 100, 100, 100)
    assert 1.8 < total < 1.9
    s = r.step()
    assert s.control * ANGLE == pytest.approx(-90, abs=ANGLE)    # the heading servo's setpoint
    for k in range(2, 19):
        r.step()
        assert r.th == pytest.approx(trapezoid(-90, 100, 100, 100, k * T), abs=0.2), k
        assert r.sip.moving and r.sip.rvel < r.sip.lvel           # turning clockwise
    r.step(2)
    assert not r.sip.moving and r.th == pytest.approx(-90, abs=ANGLE) and r.core.heading_done
    assert abs(r.x) < 1 and abs(r.y) < 1
    # DHEAD is relative to where it arrives: another -90 ends at -180.
    r.send(p2os.DHEAD, -90)
    r.run_until_stopped()
    assert r.th == pytest.approx(-180, abs=ANGLE)
    # HEAD 170 from -180 (= 180) is 10 deg the short way, clockwise: to 170 = -190 unwrapped.
    r.send(p2os.HEAD, 170)
    r.step()
    assert r.sip.rvel < r.sip.lvel
    r.run_until_stopped()
    assert r.th == pytest.approx(-190, abs=ANGLE)
    # HEAD 0 from 170: 170 deg clockwise, not 190 counter-clockwise.
    r.send(p2os.HEAD, 0)
    r.run_until_stopped()
    assert r.th == pytest.approx(-360, abs=ANGLE)


def test_dhead_beyond_half_a_turn_turns_the_full_angle():
    r = Robot()
    r.send(p2os.DHEAD, 270)
    r.run_until_stopped()
    # 270 deg counter-clockwise (not 90 clockwise): vmax 100 reached, 1 s up, 1.7 s cruise, 1 s down.
    assert r.th == pytest.approx(270, abs=ANGLE)
    assert r.t == pytest.approx(duration(270, 100, 100, 100) + T, abs=T + 1e-9)


def test_head_to_where_it_already_is_stays_done():
    r = Robot()
    r.send(p2os.HEAD, 0)
    for _ in range(5):
        s = r.step()
        assert not s.moving and r.th == 0.0 and s.control == 0
    assert r.core.heading_done


@pytest.mark.parametrize("ramp", [True, False])
def test_rotate_is_rvel(ramp):
    r = Robot(ramp_velocity=ramp)
    r.send(p2os.ROTATE, 20)
    r.step(30)
    # 3 s at 20 deg/s; with the firmware ramp (100 deg/s^2) the first 0.2 s lose 20^2 / (2 * 100) = 2 deg.
    assert r.th == pytest.approx(58.0 if ramp else 60.0, abs=0.1)
    assert r.sip.moving and (r.sip.rvel - r.sip.lvel) / 2 * 0.0056 == pytest.approx(math.radians(20), abs=0.004)
    r.send(p2os.RVEL, 0)
    r.run_until_stopped()
    assert r.th == pytest.approx(60.0, abs=0.1)               # the ramp down gives the 2 deg back


def test_vel_cancels_a_move_and_brakes_at_the_deceleration_limit():
    r = Robot()
    r.send(p2os.MOVE, 2000)
    r.step(10)                                   # 1 s accelerating at 300 mm/s^2: 150 mm, 300 mm/s
    assert r.x == pytest.approx(150, abs=1)
    r.send(p2os.VEL, 0)
    assert r.core.move_done
    r.run_until_stopped()
    assert r.x == pytest.approx(150 + 300 ** 2 / (2 * 300), abs=1)   # + v^2 / (2 decel)


def test_move_from_speed_starts_from_that_speed_and_lands_on_the_distance():
    r = Robot()
    r.send(p2os.VEL, 300)
    r.step(10)                                    # at 300 mm/s after 1 s (150 mm)
    x0 = r.x
    r.send(p2os.MOVE, 400)
    r.step()
    assert r.sip.lvel >= 299                      # no drop to zero: the profile starts at 300 mm/s
    r.run_until_stopped()
    assert r.x - x0 == pytest.approx(400, abs=DIST + 0.5)


def test_rvel_cancels_a_head_and_a_move_keeps_turning():
    r = Robot()
    r.send(p2os.HEAD, 90)
    r.step(5)
    r.send(p2os.RVEL, 0)
    assert r.core.heading_done and r.core.move_done
    r.run_until_stopped()
    th = r.th
    assert 10 < th < 60                          # stopped short of 90: the HEAD is gone
    # A MOVE leaves the rotation alone: RVEL 10 keeps turning while it drives.
    r.send(p2os.RVEL, 10)
    r.send(p2os.MOVE, 300)
    r.step(25)
    assert r.core.move_done and r.sip.moving       # still turning at 10 deg/s
    assert math.hypot(r.x, r.y) == pytest.approx(300, abs=5)  # an arc of 300 mm: chord a little less


def test_head_during_vel_keeps_driving():
    r = Robot()
    r.send(p2os.VEL, 200)
    r.send(p2os.HEAD, 45)
    r.step(30)
    assert r.th == pytest.approx(45, abs=ANGLE) and r.sip.lvel + r.sip.rvel == pytest.approx(400, abs=2)


def test_stop_brakes_a_move_estop_and_enable_0_halt_it():
    for kill, coast in ((p2os.STOP, 300 ** 2 / (2 * 300)), (p2os.ESTOP, 0.0), (p2os.ENABLE, 0.0)):
        r = Robot()
        r.send(p2os.MOVE, 2000)
        r.step(10)
        r.core.receive(p2os.enable(False) if kill == p2os.ENABLE else p2os.command(kill), r.t)
        assert r.core.move_done and r.core.v_cmd == 0.0
        r.run_until_stopped()
        assert r.x == pytest.approx(150 + coast, abs=1), kill


def test_motion_commands_need_the_motors_enabled():
    r = Robot()
    r.send(p2os.ENABLE, 0)
    for cmd, arg in ((p2os.MOVE, 300), (p2os.HEAD, 90), (p2os.DHEAD, 30), (p2os.ROTATE, 20)):
        r.send(cmd, arg)
    r.step(5)
    assert (r.x, r.th) == (0.0, 0.0) and not r.sip.moving


def test_a_new_session_starts_at_rest_with_the_default_settings():
    r = Robot()
    r.send(p2os.SETV, 100)
    r.send(p2os.MOVE, 1000)
    r.step(5)
    r.send(p2os.CLOSE)
    assert r.core.move_done and not r.core.is_open
    for pkt in (p2os.sync0(), p2os.sync1(), p2os.sync2(), p2os.open_(), p2os.enable(True)):
        r.core.receive(pkt, r.t)
    cfg = p2os.decode_config(r.dec.feed(r.send(p2os.CONFIG, 1))[0])
    assert cfg.extra["transvel_max"] == 400
    x = r.x
    r.step(5)
    assert r.x == pytest.approx(x, abs=DIST) and not r.sip.moving


def test_defaults_ack_and_unknown_commands_are_reported_once():
    r = Robot()
    for _ in range(2):
        r.send(62, 1)        # BATTERYINFO, sent by ARIA on connect
        r.send(92, 1)        # SOUNDTOG
        r.send(123, 7)       # no such command
    events = [e for _, e in r.core.events]
    assert sum("BATTERYINFO" in e for e in events) == 1 and sum("SOUNDTOG" in e for e in events) == 1
    unknown = [e for e in events if "unknown" in e]
    assert len(unknown) == 1 and "123" in unknown[0]
    assert [c.name for c in r.core.commands[-3:]] == ["BATTERYINFO", "SOUNDTOG", "CMD123"]
    # A motion command with a string where its number should be: reported as such, not as unknown.
    r.send(p2os.MOVE, "300")
    r.step()
    assert not r.sip.moving and r.core.move_done
    assert any("MOVE (8): expected an integer" in e for _, e in r.core.events)


def test_sips_keep_a_fixed_grid_and_missed_deadlines_are_sent_late():
    core = EmulatorCore(FreeBody())
    for pkt in (p2os.sync0(), p2os.sync1(), p2os.sync2(), p2os.open_(), p2os.enable(True), p2os.vel(200)):
        core.receive(pkt, 0.0)
    assert core.tick(0.13)                       # 30 ms late ...
    assert core.tick(0.19) == b""                # ... the next is still due at 0.2, not 0.23
    assert core.tick(0.2)
    core.receive(p2os.pulse(), 0.2)
    burst = p2os.Decoder().feed(core.tick(0.55))  # 0.3, 0.4 and 0.5 missed: all three, late
    xs = [p2os.decode_sip(p).xpos * DIST for p in burst]
    assert xs == pytest.approx([60, 80, 100], abs=DIST)   # one period (20 mm at 200 mm/s) each
    assert core.tick(0.59) == b"" and core.tick(0.6)
