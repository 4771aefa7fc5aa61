"""Issue 13: faults that lost data or printed tracebacks. One test (or a few) per numbered item.

Where a fault needs a signal or a closed pipe, the command runs as a subprocess (``python -m difnav_cli``,
the real entry point). We run as root in CI, and root passes every permission check: "permission
denied" is injected (``os.stat`` raising PermissionError for one path), and an unwritable folder is
/proc (no file can be created there, whoever asks).
"""

from __future__ import annotations

import errno
import json
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from difnav_cli.cli.app import app
from difnav_cli.runlog import read_log
from emulator_helpers import assert_stopped_and_closed, serve

ROOT = Path(__file__).resolve().parents[1]
TINY = str(ROOT / "tests" / "data" / "worlds" / "tiny.yaml")
WALL = str(ROOT / "tests" / "data" / "worlds" / "wall_ahead.yaml")
OFFICE = str(ROOT / "worlds" / "office.yaml")
PAPER = str(ROOT / "rules" / "paper.yaml")
runner = CliRunner()


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "difnav_cli", *args]


def _no_traceback(text: str) -> None:
    assert "Traceback" not in text and "Exception ignored" not in text, text


def _one_error(stderr: str, *needles: str) -> str:
    _no_traceback(stderr)
    errors = [ln for ln in stderr.splitlines() if ln.startswith("difnav: error:")]
    assert len(errors) == 1, stderr
    for n in needles:
        assert n in errors[0], errors[0]
    return errors[0]


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (from /proc)."""
    kids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                kids.append(int(entry))
    return kids


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _wait(pred, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.05)
    return pred()


def _finished(out: Path) -> int:
    try:
        return json.loads(out.read_text())["finished"]
    except (OSError, ValueError, KeyError):
        return 0


def _strict_json(text: str):
    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def _start_compare(out: Path, *extra: str, **kw) -> subprocess.Popen:
    # 400 runs of the tiny world: far longer than it takes to see the first two finish
    return subprocess.Popen(_cli("compare", TINY, "--fusion", "dif,blend", "--seeds", "200", "--jobs", "2",
                                 "--out", str(out), *extra),
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


# -- 1. compare + SIGTERM, and kill -9 --------------------------------------------------------------

@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129)], ids=["SIGTERM", "SIGHUP"])
def test_compare_stopped_by_sigterm_keeps_its_finished_runs_and_its_workers_go(tmp_path, sig, code):
    out = tmp_path / "r.json"
    proc = _start_compare(out)
    try:
        assert _wait(lambda: _finished(out) >= 2 or proc.poll() is not None, 60), "no run finished in 60 s"
        workers = _children(proc.pid)
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, stderr
    _no_traceback(stderr)
    data = _strict_json(out.read_text())
    assert 2 <= data["finished"] == len(data["runs"]) < data["planned"] == 400
    assert f"{data['finished']} of 400 runs (interrupted)" in stdout
    assert workers and _wait(lambda: not any(_alive(p) for p in workers), 5), "orphaned workers"


def test_compare_killed_by_sigkill_keeps_the_runs_finished_before_and_leaves_no_worker(tmp_path):
    out = tmp_path / "r.json"
    proc = _start_compare(out)
    try:
        assert _wait(lambda: _finished(out) >= 2 or proc.poll() is not None, 60), "no run finished in 60 s"
        workers = _children(proc.pid)
        proc.kill()
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    data = _strict_json(out.read_text())  # replaced whole after each run: valid whatever the moment
    assert data["finished"] >= 2 and len(data["runs"]) == data["finished"]
    assert workers and _wait(lambda: not any(_alive(p) for p in workers), 5), "orphaned workers"


# -- 2. a full disk ---------------------------------------------------------------------------------

def test_sim_on_a_full_disk_is_one_line_with_the_summary_and_exit_2():
    res = runner.invoke(app, ["sim", "--world", TINY, "--fast", "--no-live", "--log", "/dev/full"])
    assert res.exit_code == 2, res.output
    assert res.exception is None or isinstance(res.exception, SystemExit), res.exception
    _one_error(res.stderr, "/dev/full", "No space left on device")
    assert "outcome: interrupted" in res.stdout


class _FillingDisk:
    """``open`` for runlog: the file takes ``room`` bytes, then every write fails with ENOSPC (a small
    tmpfs filling mid-run)."""

    def __init__(self, room: int):
        self.room = room

    def __call__(self, path, mode="r", **kw):
        real = open(path, mode, **kw)
        if "w" not in mode:
            return real
        disk = self

        class Full:
            def write(self, text):
                if len(text) > disk.room:
                    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
                disk.room -= len(text)
                return real.write(text)

            def flush(self):
                real.flush()

            def close(self):
                real.close()

        return Full()


def test_sim_when_the_disk_fills_mid_run_keeps_what_was_written(tmp_path, monkeypatch):
    import difnav_cli.runlog as runlog

    monkeypatch.setattr(runlog, "open", _FillingDisk(20_000), raising=False)
    log = tmp_path / "run.jsonl"
    res = runner.invoke(app, ["sim", "--world", TINY, "--fast", "--no-live", "--log", str(log)])
    assert res.exit_code == 2, res.output
    _one_error(res.stderr, "No space left on device", "the run stopped at t =")
    assert "outcome: interrupted" in res.stdout
    rl = read_log(log)
    assert rl.header is not None and rl.steps and rl.summary is None


def test_run_when_the_disk_fills_mid_run_stops_the_robot_and_prints_the_summary(tmp_path, monkeypatch):
    import difnav_cli.runlog as runlog

    monkeypatch.setattr(runlog, "open", _FillingDisk(30_000), raising=False)
    log = tmp_path / "run.jsonl"
    srv = serve("tcp")
    try:
        res = runner.invoke(app, ["run", "--robot", srv.url, "--goal", "50,0", "--no-live", "--log", str(log)])
        assert res.exit_code == 2, res.output
        _one_error(res.stderr, "No space left on device")
        assert "outcome: log_failed" in res.stdout
        assert_stopped_and_closed(srv.core, session_zeroed=False)  # the shutdown sequence stops it
    finally:
        srv.stop()
    assert read_log(log).steps


def test_run_with_a_log_on_a_full_disk_never_starts_the_robot():
    srv = serve("tcp")
    try:
        res = runner.invoke(app, ["run", "--robot", srv.url, "--goal", "5,0", "--no-live", "--log", "/dev/full"])
        assert res.exit_code == 2, res.output
        _one_error(res.stderr, "/dev/full", "not started")
        assert not srv.core.commands  # the port was never opened
    finally:
        srv.stop()


# -- 3. compare --out JSON --------------------------------------------------------------------------

def test_compare_json_of_a_pair_without_success_is_strict_json_with_null(tmp_path):
    out = tmp_path / "r.json"
    res = runner.invoke(app, ["compare", WALL, "--fusion", "dif", "--seeds", "1", "--jobs", "1", "--out", str(out)])
    assert res.exit_code == 0, res.output
    data = _strict_json(out.read_text())
    (row,) = data["summary"]
    assert row["success"] == 0 and row["time_s_mean"] is None and row["time_s_std"] is None


# -- 4. report on logs that are not one run ---------------------------------------------------------

@pytest.fixture(scope="module")
def tiny_log(tmp_path_factory) -> Path:
    log = tmp_path_factory.mktemp("log") / "run.jsonl"
    res = runner.invoke(app, ["sim", "--world", TINY, "--fast", "--no-live", "--log", str(log)])
    assert res.exit_code == 0, res.output
    return log


def _lines(log: Path) -> list[str]:
    return log.read_text().splitlines()


@pytest.mark.parametrize("make, message", [
    (lambda ls: ls + ls, "two logs concatenated"),
    (lambda ls: ls[:-1] + ls[1:], "two logs concatenated"),                        # steps pasted twice
    (lambda ls: ls[:5] + [ls[4]] * 45 + ls[5:], "not after the previous step"),    # a step 45 times
    (lambda ls: [ls[0], ls[1].replace('"t":0.0,', '"t":-5,', 1)] + ls[2:], "expected a time >= 0 s"),
], ids=["concatenated", "steps-twice", "repeated-step", "negative-t"])
def test_report_refuses_a_log_that_is_not_one_run(tmp_path, tiny_log, make, message):
    bad = tmp_path / "bad.jsonl"
    bad.write_text("\n".join(make(_lines(tiny_log))) + "\n")
    res = runner.invoke(app, ["report", str(bad)])
    assert res.exit_code == 1, res.output
    _one_error(res.stderr, message, f"{bad}:")


def test_report_warns_when_the_world_given_is_not_the_logs(tiny_log, tmp_path):
    res = runner.invoke(app, ["report", str(tiny_log), "--world", OFFICE])
    assert res.exit_code == 0, res.output
    assert "difnav: warning: --world" in res.stderr and "tiny.yaml" in res.stderr
    same = runner.invoke(app, ["report", str(tiny_log), "--world", TINY])
    assert same.exit_code == 0 and "warning" not in same.stderr


def test_the_header_names_the_world_so_report_finds_it_from_another_folder(tmp_path, monkeypatch):
    log = tmp_path / "run.jsonl"
    monkeypatch.chdir(ROOT)
    res = runner.invoke(app, ["sim", "--world", "tests/data/worlds/tiny.yaml", "--fast", "--no-live", "--log", str(log)])
    assert res.exit_code == 0, res.output
    monkeypatch.chdir(tmp_path)
    pytest.importorskip("matplotlib")
    rep = runner.invoke(app, ["report", str(log), "--plot", str(tmp_path / "p.png")])
    assert rep.exit_code == 0, rep.output
    assert "warning" not in rep.stderr, rep.stderr  # it used to plot without the world from here


# -- 5. the stale-link warning does not depend on when the read returned ----------------------------

class _SilentLink:
    """A link that never delivers a SIP: the first read finds 0.75 s of silence, the second is lost."""

    robot_id = None
    stats = None

    def __init__(self):
        self.reads = 0
        self.silence = 0.75
        self.sent: list[tuple[float, float]] = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def clock(self):
        return time.monotonic()

    def read_state(self, timeout, lost_after=None):
        from difnav_cli.robot.link import LinkLostError

        self.reads += 1
        if self.reads > 1:
            raise LinkLostError("no SIP for 2.0 s")
        return None

    def send_velocity(self, v, w):
        self.sent.append((v, w))


def test_the_stale_link_warning_names_the_threshold_not_the_measured_silence():
    from difnav_cli.config.rulebase import load_rulebase
    from difnav_cli.cycle import ControlCycle
    from difnav_cli.robot.session import run_session

    warnings: list[str] = []
    link = _SilentLink()
    res = run_session(link=link, cycle=ControlCycle.from_rulebase(load_rulebase(PAPER)), goal=(1.0, 0.0),
                      stale_after=0.5, on_warning=warnings.append)
    assert res.outcome == "link_lost" and link.sent == [(0.0, 0.0)]
    assert warnings == ["no SIP for 0.5 s: commanding zero velocity"]


# -- 6. a closed stdout ---------------------------------------------------------------------------

def test_sim_into_a_closed_pipe_ends_cleanly_with_the_logs_summary(tmp_path):
    log = tmp_path / "run.jsonl"
    # real time with plain lines (one per simulated second): the reader is gone after the first one
    proc = subprocess.Popen(_cli("sim", "--world", TINY, "--log", str(log)), cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        proc.stdout.readline()
        proc.stdout.close()  # `| head -1`
        stderr = proc.stderr.read()
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    _no_traceback(stderr)
    assert read_log(log).summary["outcome"] == "goal"


# -- 7. compare --jobs ------------------------------------------------------------------------------

def test_compare_never_starts_more_workers_than_runs(monkeypatch):
    import difnav_cli.compare as compare
    import difnav_cli.executors as executors

    asked: list[int] = []
    real = executors.ProcessPoolExecutor

    def recording(max_workers, **kw):
        asked.append(max_workers)
        return real(max_workers=max_workers, **kw)

    monkeypatch.setattr(executors, "ProcessPoolExecutor", recording)
    jobs = compare.make_jobs([TINY], ["dif", "blend"], 2, PAPER)
    results, interrupted = compare.run_jobs(jobs, 1000)
    assert asked == [4] and len(results) == 4 and not interrupted
    assert compare.default_workers(1) == 1


# -- 8. Ctrl-C to the whole process group -----------------------------------------------------------

def test_ctrl_c_to_the_process_group_prints_no_worker_noise(tmp_path):
    out = tmp_path / "r.json"
    proc = _start_compare(out, start_new_session=True)
    try:
        assert _wait(lambda: _finished(out) >= 2 or proc.poll() is not None, 60), "no run finished in 60 s"
        workers = _children(proc.pid)
        os.killpg(proc.pid, signal.SIGINT)  # what the terminal does on Ctrl-C
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, stderr
    _no_traceback(stderr)
    assert "(interrupted)" in stdout and _strict_json(out.read_text())["finished"] >= 2
    assert _wait(lambda: not any(_alive(p) for p in workers), 5)


# -- 9. --plot into a folder that cannot be written -------------------------------------------------

@pytest.mark.parametrize("cmd", [["sim", "--world", TINY, "--fast", "--no-live"],
                                 ["compare", TINY, "--fusion", "dif", "--seeds", "1", "--jobs", "1"]])
def test_a_plot_into_an_unwritable_folder_is_refused_before_the_run(cmd):
    res = runner.invoke(app, [*cmd, "--plot", "/proc/difnav-plot.png"])
    assert res.exit_code == 2, res.output
    _one_error(res.stderr, "/proc/difnav-plot.png", "cannot write the plot")
    assert "outcome" not in res.stdout and "runs" not in res.stdout


def test_compare_out_into_an_unwritable_folder_is_refused_before_the_runs():
    res = runner.invoke(app, ["compare", TINY, "--fusion", "dif", "--seeds", "1", "--out", "/proc/r.json"])
    assert res.exit_code == 2 and "cannot write results" in res.stderr and "runs" not in res.stdout


# -- 10. permission denied --------------------------------------------------------------------------

@pytest.fixture
def unreadable(monkeypatch):
    """``os.stat`` (what Path.exists and open's checks use) refuses paths named ``*denied*``: root passes
    real permission checks, so the test injects the refusal."""
    real = os.stat

    def stat(path, *a, **kw):
        if "denied" in os.fspath(path):
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), os.fspath(path))
        return real(path, *a, **kw)

    monkeypatch.setattr(os, "stat", stat)


@pytest.mark.parametrize("cmd, other", [(["rules", "check"], PAPER), (["worlds", "check"], TINY)])
def test_a_permission_denied_file_gets_e000_and_the_others_are_still_checked(unreadable, tmp_path, cmd, other):
    denied = str(tmp_path / "denied" / "x.yaml")
    res = runner.invoke(app, [*cmd, denied, other])
    assert res.exit_code == 2, (res.output, res.exception)
    assert f"{denied}:0:0: error[E000]: cannot read: Permission denied" in res.stdout
    assert f"{other}: ok" in res.stdout


def test_a_directory_named_as_a_file_gets_e000_and_the_others_are_still_checked(tmp_path):
    res = runner.invoke(app, ["rules", "check", str(tmp_path), PAPER])
    assert res.exit_code == 2 and "error[E000]: is a directory" in res.stdout and f"{PAPER}: ok" in res.stdout


# -- 11. rules eval on proposals that overflow ------------------------------------------------------

def test_fusing_proposals_of_1e308_is_a_one_line_usage_error():
    res = runner.invoke(app, ["rules", "eval", PAPER, "--d-min", "1", "--d-l", "1", "--d-r", "1", "--fuse",
                              "--propose", "corridor=1e308,1e308", "--propose", "point_to_point=0,0",
                              "--propose", "obstacle_avoidance=0,0", "--propose", "wall_following=0,0"])
    assert res.exit_code == 2, (res.output, res.exception)
    _one_error(res.stderr, "--propose corridor", "1e308")


# -- 12. --ideal-sonar with noise options -----------------------------------------------------------

def test_the_log_records_the_sonar_noise_that_was_applied(tmp_path):
    log = tmp_path / "run.jsonl"
    res = runner.invoke(app, ["sim", "--world", TINY, "--fast", "--no-live", "--ideal-sonar", "--range-sigma", "0.5",
                              "--log", str(log)])
    assert res.exit_code == 0, res.output
    noise = read_log(log).header["sonar_noise"]
    assert noise["range_sigma"] == 0.0 and noise["dropout"] == 0.0 and noise["specular_deg"] == 90.0
    assert "--range-sigma not applied" in res.stderr


# -- 13. the smaller ones ---------------------------------------------------------------------------

def _rules_with(tmp_path: Path, old: str, new: str) -> str:
    text = Path(PAPER).read_text()
    assert old in text
    p = tmp_path / "rules.yaml"
    p.write_text(text.replace(old, new, 1))
    return str(p)


@pytest.mark.parametrize("cmd", [["sim", "--world", TINY, "--fast", "--no-live", "--rules"], ["rules", "show"],
                                 ["rules", "eval", "--d-min", "1", "--d-l", "1", "--d-r", "1"]])
def test_rule_base_warnings_are_shown_by_the_commands_that_use_it(tmp_path, cmd):
    rules = _rules_with(tmp_path, "v_max: 0.3 ", "v_max: 0.2 ")  # cruise speeds of 0.3 m/s: W112
    args = cmd[:2] + [rules] + cmd[2:] if cmd[0] == "rules" else cmd + [rules]
    res = runner.invoke(app, args)
    assert res.exit_code in (0, 4), res.output
    assert "warning[W112]" in res.stderr, res.stderr


def test_a_hold_of_a_million_samples_is_refused(tmp_path):
    rules = _rules_with(tmp_path, "hold: 2 ", "hold: 1000000 ")
    res = runner.invoke(app, ["rules", "check", rules])
    assert res.exit_code == 1 and "hold" in res.stdout and "100" in res.stdout, res.output


@pytest.mark.parametrize("cmd", [["rules", "check"], ["worlds", "check"], ["report"], ["sim", "--world"]])
def test_a_fifo_without_a_writer_is_refused_not_waited_on(tmp_path, cmd):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    proc = subprocess.run(_cli(*cmd, str(fifo)), cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert "FIFO" in proc.stdout + proc.stderr
    _no_traceback(proc.stderr)


def test_rules_eval_steps_are_bounded():
    res = runner.invoke(app, ["rules", "eval", PAPER, "--d-min", "1", "--d-l", "1", "--d-r", "1", "--fuse",
                              "--pose", "0,0,0", "--goal", "1,0", "--steps", "1000000000"])
    assert res.exit_code == 2 and "--steps" in res.output


@pytest.mark.parametrize("port, message", [("socket://127.0.0.1", "no port is given"),
                                           ("socket://127.0.0.1:http", "a number 1-65535")])
def test_a_socket_url_without_a_port_is_a_clear_error(port, message):
    res = runner.invoke(app, ["run", "--robot", port, "--goal", "1,0", "--no-live"])
    assert res.exit_code == 2
    _one_error(res.stderr, f"'{port}'", message, "HOST:PORT")


def test_an_echo_server_is_reported_as_one(tmp_path):
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    port = srv.getsockname()[1]

    def echo():
        conn, _ = srv.accept()
        with conn:
            while data := conn.recv(4096):
                conn.sendall(data)

    t = threading.Thread(target=echo, daemon=True)
    t.start()
    try:
        res = runner.invoke(app, ["run", "--robot", f"socket://127.0.0.1:{port}", "--goal", "1,0", "--no-live"])
    finally:
        srv.close()
    assert res.exit_code == 2, res.output
    _one_error(res.stderr, "echo server")


def test_the_link_table_shows_no_nan_when_no_sip_came(tmp_path):
    from difnav_cli.robot.emulator import Faults

    srv = serve("tcp", faults=Faults(silent_after=0.0))
    try:
        res = runner.invoke(app, ["run", "--robot", srv.url, "--goal", "1,0", "--no-live"])
    finally:
        srv.stop()
    assert res.exit_code == 5, res.output
    assert "latency" in res.stdout and "nan" not in res.stdout


def test_a_large_world_says_what_it_prepares_before_its_first_step(monkeypatch):
    from difnav_cli.cli import sim_cmd

    monkeypatch.setattr(sim_cmd, "ANNOUNCE_CELLS", 100)  # tiny is ~4,000 cells; the real bar is 1 M
    res = runner.invoke(app, ["sim", "--world", TINY, "--fast", "--no-live"])
    assert res.exit_code == 0 and "preparing a" in res.stderr and "M cells" in res.stderr
    monkeypatch.undo()
    assert "preparing" not in runner.invoke(app, ["sim", "--world", TINY, "--fast", "--no-live"]).stderr


def test_compare_out_lists_runs_in_world_strategy_seed_order():
    from difnav_cli.compare import make_jobs, run_jobs

    # the office episode is ~10x longer than the tiny one: with two workers the tiny one finishes first
    jobs = make_jobs([OFFICE, TINY], ["dif"], 1, PAPER)
    results, _ = run_jobs(jobs, 2)
    assert [(r.world, r.fusion, r.seed) for r in results] == [(j.world, j.fusion, j.seed) for j in jobs]


# -- found by the fault suite: values that pass every bound and overflow at the first cycle ---------

@pytest.mark.parametrize("old, new", [("k_th: 1.0 ", "k_th: 1e308 "), ("radius: 0.25 ", "radius: 1e308 "),
                                      ("w_max: 1.0 ", "w_max: 1e-308 ")])
def test_a_rule_base_value_of_1e308_or_1e_minus_308_is_refused(tmp_path, old, new):
    rules = _rules_with(tmp_path, old, new)
    res = runner.invoke(app, ["rules", "check", rules])
    assert res.exit_code == 1 and "error[E006]" in res.stdout and "not a plausible value" in res.stdout, res.output
