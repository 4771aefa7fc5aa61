"""Benchmark: the interval between SIPs from `difnav emulate`, as a client receives them, under load.

Starts `difnav emulate` (its own process, loopback TCP; `--world` optional), optionally N busy
processes (`python -c 'while True: pass'`, killed at the end), connects a plain-socket client that
handshakes, opens, enables the motors, drives at VEL 200 / RVEL 10 and sends PULSE every 0.3 s,
and timestamps every SIP it reads (time.monotonic) for --seconds. Printed, in ms: the interval's
p50, p95, min, max, and the count of intervals over 150 ms, as the client read them (what ARIA sees:
the client's own wake-up delays included) and as the emulator wrote them (its summary line), and,
for scale, those of a bare Python loop sleeping to the same deadlines at the same time (the floor the
scheduler sets for any normal-priority process then: the load of other users counts too).

Target (issue 14): p95 <= 110 ms with two busy processes on the machine.

    python benchmarks/bench_emulator_sip.py [--seconds 30] [--burners 2] [--world worlds/office.yaml]
"""

from __future__ import annotations

import argparse
import select
import socket
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from difnav_cli.robot import p2os  # noqa: E402


def pct(xs: list[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, int(round(q * (len(s) - 1))))]


#: A bare Python loop sleeping (select) to the same 100 ms deadlines: the floor the OS scheduler sets
#: for any normal-priority process on the machine at that moment; prints its send-time intervals (ms).
FLOOR = """
import select, sys, time
T, n = 0.1, int(float(sys.argv[1]) / 0.1)
t0 = time.monotonic(); out = []
for k in range(1, n + 1):
    d = t0 + k * T - time.monotonic()
    if d > 0:
        select.select([], [], [], d)
    out.append(time.monotonic())
print(" ".join(f"{1000 * (b - a):.3f}" for a, b in zip(out, out[1:])))
"""


def start_emulator(world: str | None) -> tuple[subprocess.Popen, str, int]:
    cmd = [sys.executable, "-m", "difnav_cli", "emulate", "--listen", "tcp://127.0.0.1:0"]
    if world:
        cmd += ["--world", world]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    for line in proc.stdout:  # type: ignore[union-attr]
        if line.startswith("port: socket://"):
            host, port = line.split("socket://", 1)[1].strip().rsplit(":", 1)
            return proc, host, int(port)
    raise SystemExit(f"emulator did not start (exit {proc.wait()})")


def handshake(sock: socket.socket, dec: p2os.Decoder) -> None:
    for pkt, want in ((p2os.sync0(), 0), (p2os.sync1(), 1), (p2os.sync2(), 2)):
        sock.sendall(pkt)
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            got = [p for p in dec.feed(sock.recv(4096)) if p.type == want]
            if got:
                break
        else:
            raise SystemExit(f"no SYNC{want} reply")
    sock.sendall(p2os.open_() + p2os.enable(True) + p2os.vel(200) + p2os.rvel(10))


def measure(host: str, port: int, seconds: float) -> list[float]:
    sock = socket.create_connection((host, port))
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    dec = p2os.Decoder()
    handshake(sock, dec)
    arrivals: list[float] = []
    end = time.monotonic() + seconds
    next_pulse = time.monotonic() + 0.3
    k = 0
    while time.monotonic() < end:
        r, _, _ = select.select([sock], [], [], 0.05)
        if r:
            data = sock.recv(4096)
            t = time.monotonic()
            if not data:
                break
            arrivals += [t for p in dec.feed(data) if p.type in p2os.SIP_TYPES]
        if time.monotonic() >= next_pulse:
            k += 1
            # Keep it moving (a robot in a big circle) so every SIP carries real work.
            sock.sendall(p2os.vel(200 if k % 20 < 10 else -200) + p2os.rvel(10))
            next_pulse += 0.3
    sock.sendall(p2os.stop() + p2os.enable(False) + p2os.close())
    sock.close()
    return arrivals


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=30.0)
    ap.add_argument("--burners", type=int, default=2)
    ap.add_argument("--world", default=None)
    args = ap.parse_args()
    proc, host, port = start_emulator(args.world)
    burners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(args.burners)]
    floor = subprocess.Popen([sys.executable, "-c", FLOOR, str(args.seconds)], stdout=subprocess.PIPE, text=True)
    try:
        time.sleep(0.5)
        arrivals = measure(host, port, args.seconds)
        floor_iv = [float(x) for x in floor.communicate(timeout=args.seconds + 10)[0].split()][2:]
    finally:
        for b in burners:
            b.kill()
            b.wait()
        proc.terminate()
        tail = proc.communicate(timeout=10)[0]
    iv = [1000.0 * (b - a) for a, b in zip(arrivals[2:], arrivals[3:])]  # skip the first, settling ones
    print(f"SIP intervals over {args.seconds:.0f} s, {args.burners} busy processes, "
          f"{'world ' + args.world if args.world else 'free space'}: n={len(iv)}")
    print(f"  p50 {pct(iv, 0.5):.1f} ms  p95 {pct(iv, 0.95):.1f} ms  min {min(iv):.1f} ms  max {max(iv):.1f} ms  "
          f">150 ms: {sum(x > 150 for x in iv)}")
    print(f"  target p95 <= 110 ms: ratio {pct(iv, 0.95) / 110.0:.2f}")
    for line in tail.splitlines():
        if "SIP interval" in line:
            print(f"  as sent (the emulator's own clock): {line.split('SIP interval', 1)[1].strip()}")
    print(f"  OS floor (a bare sleeping loop, same deadlines, same time): p50 {pct(floor_iv, 0.5):.1f} ms  "
          f"p95 {pct(floor_iv, 0.95):.1f} ms  min {min(floor_iv):.1f} ms  max {max(floor_iv):.1f} ms")


if __name__ == "__main__":
    main()
