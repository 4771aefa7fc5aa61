"""Issue 14's acceptance, end to end: `difnav emulate` in its own process, a scripted client over TCP
through the real codec. Expected poses are the trapezoid maths (defaults of the CONFIG packet:
SETV 400 mm/s, SETA +-300 mm/s^2, SETRV 100 deg/s, SETRA +-100 deg/s^2); timings are counted in SIPs,
so a loaded machine changes nothing but the wall-clock time the test takes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from difnav_cli.robot import p2os
from p2os_script import ScriptedClient, acceptance


def start(*extra: str) -> tuple[subprocess.Popen, str, int]:
    proc = subprocess.Popen([sys.executable, "-m", "difnav_cli", "emulate", "--listen", "tcp://127.0.0.1:0",
                             "--max-time", "120", *extra], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    for line in proc.stdout:  # type: ignore[union-attr]
        if line.startswith("port: socket://"):
            host, port = line.split("socket://", 1)[1].strip().rsplit(":", 1)
            return proc, host, int(port)
    raise AssertionError(f"difnav emulate did not start: exit {proc.wait()}")


def stop(proc: subprocess.Popen) -> str:
    proc.terminate()
    out = proc.communicate(timeout=10)[0]
    assert proc.returncode == 0, out
    return out


def one_block(flags: list[bool]) -> bool:
    """The moving flag is set once, for one unbroken stretch, and clear after it."""
    s = "".join("1" if f else "0" for f in flags)
    return s.strip("0").count("0") == 0 and "1" in s and s.endswith("0")


def test_move_head_dhead_rotate_as_the_firmware_would(tmp_path):
    log = tmp_path / "commands.log"
    proc, host, port = start("--log-commands", str(log))
    try:
        c = ScriptedClient(host, port)
        assert c.connect() == p2os.RobotId("difnav-emulator", "Pioneer", "p2dx")
        r = acceptance(c)
        # What ARIA also sends on connect: a battery-info request, a sound toggle; and one unknown command.
        c.send(p2os.command(62, 1), p2os.command(92, 1), p2os.command(199, 3), p2os.command(199, 3))
        c.sips(2)
        c.close()
    finally:
        out = stop(proc)

    # MOVE 300: a triangle (peak 300 mm/s, 2.0 s = 20 SIPs), stopping at 300 mm, flag set only meanwhile.
    m = r.after_move
    assert m.x == pytest.approx(300, abs=10) and m.y == pytest.approx(0, abs=10) and m.th == pytest.approx(0, abs=1)
    assert one_block([s.moving for s in r.move_sips])
    moving = [s for s in r.move_sips if s.moving]
    assert 5 <= len(moving) <= 21
    assert all(b.x >= a.x for a, b in zip(moving, moving[1:]))
    # HEAD 0 where the robot already heads 0: nothing moves, the flag stays clear.
    assert not any(s.moving for s in r.head0_sips)
    assert all(abs(s.x - m.x) < 1 and abs(s.th - m.th) < 0.1 for s in r.head0_sips)
    # DHEAD -90: a turn on the spot to -90 (relative to 0), the heading setpoint -90 while it turns.
    d = r.after_dhead
    assert d.th == pytest.approx(-90, abs=1)
    assert d.x == pytest.approx(m.x, abs=10) and d.y == pytest.approx(m.y, abs=10)
    assert one_block([s.moving for s in r.dhead_sips])
    assert all(s.control == pytest.approx(-90, abs=0.2) for s in r.dhead_sips if s.moving)
    # ROTATE 20 for 3 s: 20 deg/s reached at 100 deg/s^2 (0.2 s, 2 deg lost): 60 - 2 = 58 deg.
    assert r.rotate_3s.th - d.th == pytest.approx(58, abs=1)
    assert r.rotate_3s.moving and r.rotate_3s.turning
    # RVEL 0 after the 3 s SIP: 2 deg more braking (one period more if the command came in late).
    assert 59 <= r.after_rotate.th - d.th <= 63 and not r.after_rotate.moving
    assert r.after_rotate.x == pytest.approx(d.x, abs=10)

    text = log.read_text()
    assert text.count("acknowledged BATTERYINFO") == 1 and text.count("acknowledged SOUNDTOG") == 1
    assert text.count("unknown command 199") == 1
    assert "SIP interval p50" in out


def test_help_and_readme_list_what_is_acknowledged_and_emulated():
    from typer.testing import CliRunner

    from difnav_cli.cli.app import app
    from difnav_cli.robot.emulator import NO_OPS, _EXTRA_NAMES

    help_text = " ".join(CliRunner().invoke(app, ["emulate", "--help"], terminal_width=400).output.split())
    readme = " ".join((Path(__file__).parent.parent / "README.md").read_text().split())
    names = [p2os.COMMAND_NAMES.get(n) or _EXTRA_NAMES[n] for n in NO_OPS]
    names += ["MOVE", "HEAD", "DHEAD", "ROTATE", "SETV", "SETA", "SETRV", "SETRA", "VEL2", "ESTOP"]
    for name in names:
        assert name in help_text, name
        assert name in readme, name
