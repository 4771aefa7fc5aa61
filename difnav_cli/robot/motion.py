"""The Pioneer firmware's motion controller, as the emulator runs it (pure maths, no I/O).

Two independent axes, translation (m) and rotation (rad), each in one of two modes:

- velocity mode (VEL, RVEL, ROTATE, VEL2, STOP): hold a target speed, reached at the axis's
  acceleration (speeding up) or deceleration (slowing down or reversing) limit;
- position mode (MOVE on translation; HEAD, DHEAD on rotation): a trapezoidal profile that speeds up at
  the acceleration limit to at most the axis's maximum speed (SETV, SETRV) and brakes at the
  deceleration limit so that it comes to rest exactly at the commanded distance or heading. The
  profile is closed-loop: every substep it takes the progress the body really made, so a body that
  lags or stalls is not overrun.

A velocity command on an axis ends a position command on that axis and vice versa; the other axis
is left alone (a MOVE keeps turning at the last RVEL; a HEAD keeps driving at the last VEL). The
firmware's reference is the Pioneer operations manual and the ARCOS/P2OS emulation of AMRISim
(MOVE is relative to where the robot is when it arrives; DHEAD is relative to the heading when it
arrives and turns the full angle, even beyond 180 deg; HEAD turns the short way).

Rates are SI here: m/s, m/s^2, rad/s, rad/s^2. A limit of 0 (acceleration) means instantaneous.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

VELOCITY = "velocity"
POSITION = "position"

#: Position moves end when this close (m, rad) and at rest: far below the SIP's resolution.
_DONE_EPS = 1e-9


def braking_speed(remaining: float, v: float, decel: float, h: float) -> float:
    """The highest speed (>= 0) to reach after a substep of h s, starting at v, that can still stop
    within ``remaining`` (>= 0) at ``decel``: v1 with v1^2 / (2 decel) <= remaining - (v + v1) h / 2."""
    if decel <= 0.0:
        return math.inf if remaining > 0 else 0.0
    disc = decel * decel * h * h / 4.0 + 2.0 * decel * remaining - decel * v * h
    return max(0.0, -decel * h / 2.0 + math.sqrt(disc)) if disc > 0.0 else 0.0


def _toward(v: float, target: float, accel: float, decel: float, h: float) -> float:
    """v moved toward target within one substep: at ``accel`` while |v| grows in its direction, at
    ``decel`` while it shrinks or reverses (0 = at once)."""
    if target == v:
        return target
    rate = accel if target * v >= 0.0 and abs(target) > abs(v) else decel
    if rate <= 0.0 or abs(target - v) <= rate * h:
        return target
    return v + math.copysign(rate * h, target - v)


@dataclass
class Axis:
    """One axis of the drive: its limits (SI), mode and state.

    ``v`` is the current profile speed; in velocity mode ``target`` is the speed to hold; in position
    mode ``remaining`` is the signed distance (or angle) still to go. ``ramp`` False makes velocity
    mode hand its target through unchanged (the body's own dynamics then shape it).
    """

    v_max: float
    accel: float
    decel: float
    ramp: bool = True
    mode: str = VELOCITY
    v: float = 0.0
    target: float = 0.0
    remaining: float = 0.0

    @property
    def done(self) -> bool:
        """No position command in progress (velocity mode, or a position move that has arrived)."""
        return self.mode != POSITION or (abs(self.remaining) <= _DONE_EPS and self.v == 0.0)

    def set_velocity(self, target: float) -> None:
        self.mode = VELOCITY
        self.target = target
        self.remaining = 0.0

    def set_position(self, distance: float) -> None:
        """Start a move of ``distance`` from here (signed), from the current speed."""
        self.mode = POSITION
        self.remaining = distance
        self.target = 0.0

    def halt(self) -> None:
        """Stop at once (motors off, new session): no profile, no command."""
        self.mode, self.v, self.target, self.remaining = VELOCITY, 0.0, 0.0, 0.0

    @property
    def passthrough(self) -> bool:
        """Velocity mode without a firmware ramp: the body gets the target as it is."""
        return self.mode == VELOCITY and not self.ramp

    def command(self, h: float) -> float:
        """Advance the profile by one substep of h s; return the mean speed over it (what the body is
        to travel at, so that a body that follows exactly covers the profile's exact distance)."""
        v0 = self.v
        if self.mode == VELOCITY:
            v1 = self.target if not self.ramp else _toward(v0, self.target, self.accel, self.decel, h)
            self.v = v1
            return v1 if not self.ramp else 0.5 * (v0 + v1)
        rem = self.remaining
        if abs(rem) <= _DONE_EPS and v0 == 0.0:
            return 0.0
        s = 1.0 if rem >= 0.0 else -1.0
        u, r = v0 * s, abs(rem)                        # in the frame where the goal lies ahead
        u1 = min(self.v_max, braking_speed(r, max(u, 0.0), self.decel, h))
        u1 = _toward(u, u1, self.accel, self.decel, h)
        travel = 0.5 * (u + u1) * h
        if travel >= r and (u1 == 0.0 or self.decel <= 0.0):
            # The braking curve ends inside this substep: arrive exactly and rest. (Too fast to stop,
            # u1 > 0: the robot overshoots, and the profile brings it back.)
            self.v = 0.0
            return s * r / h
        self.v = s * u1
        return s * travel / h

    def advance(self, progress: float) -> None:
        """The body really moved ``progress`` (signed m or rad) during the last substep."""
        if self.mode == POSITION:
            self.remaining -= progress
            if abs(self.remaining) <= 1e-7 and self.v == 0.0:
                self.remaining = 0.0


@dataclass(frozen=True)
class DriveLimits:
    """The firmware's motion settings in robot units, as the CONFIG packet reports them.

    ``*_top`` are the hard limits (SETV, SETA, SETRV and SETRA are clamped to them); the others are
    the defaults until a client sets them: mm/s, mm/s^2, deg/s, deg/s^2.
    """

    trans_vel_max: int = 400
    trans_accel: int = 300
    trans_decel: int = 300
    rot_vel_max: int = 100
    rot_accel: int = 100
    rot_decel: int = 100
    trans_vel_top: int = 1200
    trans_accel_top: int = 1000
    rot_vel_top: int = 300
    rot_accel_top: int = 300


class Drive:
    """Both axes with the firmware's settings and its command rules (SI state, robot-unit commands)."""

    def __init__(self, limits: DriveLimits = DriveLimits(), *, ramp_velocity: bool = True):
        self.limits = limits
        self.ramp_velocity = ramp_velocity
        self.trans = Axis(0.0, 0.0, 0.0)
        self.rot = Axis(0.0, 0.0, 0.0)
        self.reset()

    def reset(self) -> None:
        """Back to the CONFIG defaults, at rest (a new session)."""
        lim = self.limits
        self.trans = Axis(lim.trans_vel_max * 1e-3, lim.trans_accel * 1e-3, lim.trans_decel * 1e-3,
                          ramp=self.ramp_velocity)
        self.rot = Axis(math.radians(lim.rot_vel_max), math.radians(lim.rot_accel),
                        math.radians(lim.rot_decel), ramp=self.ramp_velocity)

    # -- settings (robot units, as the commands carry them) ----------------------------------------
    def set_trans_vel_max(self, mm_s: int) -> None:
        self.trans.v_max = min(abs(mm_s), self.limits.trans_vel_top) * 1e-3

    def set_rot_vel_max(self, deg_s: int) -> None:
        self.rot.v_max = math.radians(min(abs(deg_s), self.limits.rot_vel_top))

    def set_trans_accel(self, mm_s2: int) -> None:
        """SETA: positive sets the acceleration, negative the deceleration. From now on VEL ramps too."""
        a = min(abs(mm_s2), self.limits.trans_accel_top) * 1e-3
        if mm_s2 < 0:
            self.trans.decel = a
        else:
            self.trans.accel = a
        self.trans.ramp = True

    def set_rot_accel(self, deg_s2: int) -> None:
        """SETRA: positive sets the acceleration, negative the deceleration. From now on RVEL ramps too."""
        a = math.radians(min(abs(deg_s2), self.limits.rot_accel_top))
        if deg_s2 < 0:
            self.rot.decel = a
        else:
            self.rot.accel = a
        self.rot.ramp = True

    def current_limits(self) -> dict[str, int]:
        """The settings now in force, in the CONFIG packet's units and field names."""
        t, r = self.trans, self.rot
        return {"transvel_max": round(t.v_max * 1e3), "trans_accel": round(t.accel * 1e3),
                "trans_decel": round(t.decel * 1e3), "rotvel_max": round(math.degrees(r.v_max)),
                "rot_accel": round(math.degrees(r.accel)), "rot_decel": round(math.degrees(r.decel))}

    # -- motion commands ---------------------------------------------------------------------------
    def vel(self, v: float) -> None:
        """VEL (m/s): translation to velocity mode; clamped to the top speed."""
        top = self.limits.trans_vel_top * 1e-3
        self.trans.set_velocity(max(-top, min(top, v)))

    def rvel(self, w: float) -> None:
        """RVEL or ROTATE (rad/s): rotation to velocity mode; clamped to the top speed."""
        top = math.radians(self.limits.rot_vel_top)
        self.rot.set_velocity(max(-top, min(top, w)))

    def move(self, distance: float) -> None:
        """MOVE (m, signed): translation to position mode, relative to here."""
        self.trans.set_position(distance)

    def turn(self, angle: float) -> None:
        """HEAD or DHEAD, as the signed angle (rad) still to turn from here."""
        self.rot.set_position(angle)

    def stop(self) -> None:
        """STOP: both axes to velocity mode, braking to rest at their deceleration limits."""
        self.trans.set_velocity(0.0)
        self.rot.set_velocity(0.0)

    def halt(self) -> None:
        """Drives off at once (ENABLE 0, watchdog, ESTOP, end of session)."""
        self.trans.halt()
        self.rot.halt()

    @property
    def passthrough(self) -> bool:
        """Both axes hand their targets to the body unchanged: one whole-period step suffices."""
        return self.trans.passthrough and self.rot.passthrough

    @property
    def setpoint(self) -> tuple[float, float]:
        """(v m/s, w rad/s) the drive is heading for: the target in velocity mode, else the profile speed."""
        t, r = self.trans, self.rot
        return (t.target if t.mode == VELOCITY else t.v, r.target if r.mode == VELOCITY else r.v)
