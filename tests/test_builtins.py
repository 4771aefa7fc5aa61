"""Built-in rule bases and worlds by name: an existing path wins, else the built-in, else did-you-mean;
``worlds list`` / ``rules list``; ``rules check`` with no file; the package data a wheel carries."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from difnav_cli.builtins import builtin_dir, list_builtins, resolve, resolve_rules, resolve_world
from difnav_cli.cli.app import app
from difnav_cli.errors import DifnavError

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


@pytest.mark.parametrize("name", ["office", "office.yaml"])
def test_a_world_name_finds_the_built_in(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no worlds/ here: only the built-in can answer
    assert resolve_world(name).resolve() == (ROOT / "worlds" / "office.yaml").resolve()


@pytest.mark.parametrize("name", ["paper", "paper.yaml", None])
def test_a_rule_base_name_and_the_default_find_paper(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resolve_rules(name).resolve() == (ROOT / "rules" / "paper.yaml").resolve()


@pytest.mark.parametrize("name", ["office", "office.yaml", "AMROffice.map", "x.unknown-suffix"])
def test_an_existing_path_wins_whatever_its_suffix(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / name).write_text("mine")
    assert resolve_world(name) == Path(name)


def test_a_path_into_a_folder_is_never_taken_for_a_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(DifnavError) as e:
        resolve_world("elsewhere/office.yaml")
    assert "elsewhere/office.yaml: no such file" in str(e.value)


def test_unknown_names_get_a_close_suggestion_only():
    with pytest.raises(DifnavError) as e:
        resolve_world("ofice")
    assert e.value.exit_code == 2 and "did you mean 'office'?" in str(e.value)
    with pytest.raises(DifnavError) as e:
        resolve("rules", "kalman")
    assert "did you mean" not in str(e.value) and "paper, spec" in str(e.value)


def test_every_shipped_file_is_listed_with_its_description():
    worlds = {b.name: b for b in list_builtins("worlds")}
    assert sorted(worlds) == sorted(p.stem for pattern in ("*.yaml", "*.map") for p in (ROOT / "worlds").glob(pattern))
    assert worlds["floor"].description.startswith("ARIA map, 24 x 14 m: 8 named goals (Office 1, Office 2,")
    assert worlds["office"].description.startswith("Replica of the paper's office experiment")
    rules = {b.name: b.description for b in list_builtins("rules")}
    assert sorted(rules) == ["navigate", "paper", "spec"] and all(rules.values())


def test_list_commands_print_one_line_per_built_in():
    r = runner.invoke(app, ["worlds", "list"], env={"COLUMNS": "80"})
    assert r.exit_code == 0
    lines = r.stdout.splitlines()
    assert len(lines) == 1 + len(list_builtins("worlds")) and all(len(line) <= 80 for line in lines)
    assert any(line.split()[0] == "office" for line in lines[1:])
    r = runner.invoke(app, ["rules", "list"])
    assert r.exit_code == 0 and [line.split()[0] for line in r.stdout.splitlines()[1:]] == ["navigate", "paper", "spec"]


def test_rules_check_without_a_file_checks_the_default_and_says_so(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["rules", "check"])
    paper = resolve_rules(None)
    assert r.exit_code == 0, r.output
    assert r.stdout.strip() == f"{paper}: ok" and str(paper) in r.stderr


def test_sim_by_name_from_another_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = runner.invoke(app, ["sim", "--world", "short", "--fast", "--no-live", "--rules", "paper"])
    assert r.exit_code == 0, r.output


def test_the_built_package_carries_the_rules_and_worlds_and_reads_them(tmp_path):
    # build_py is the step of a wheel build that lays out the package (a full wheel build, run by
    # .ci/run, needs the package index): every file of the two folders must land in difnav_cli/data/
    lib = tmp_path / "lib"
    res = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib", str(lib)], cwd=ROOT,
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    for kind in ("rules", "worlds"):
        for p in (ROOT / kind).rglob("*"):
            if p.is_file():
                assert (lib / "difnav_cli" / "data" / kind / p.relative_to(ROOT / kind)).is_file(), p
    # the built package, run from another folder, finds its own copies and checks the default rule base
    code = ("import sys; from difnav_cli.builtins import resolve_world; from difnav_cli.cli.app import main; "
            "print(resolve_world('office')); sys.argv = ['difnav', 'rules', 'check']; main()")
    env = {"PYTHONPATH": str(lib), "PATH": "/usr/bin:/bin"}
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    first, second = run.stdout.splitlines()[:2]
    assert first == str(lib / "difnav_cli" / "data" / "worlds" / "office.yaml")
    assert second == f"{lib / 'difnav_cli' / 'data' / 'rules' / 'paper.yaml'}: ok"


def test_the_checkout_reads_its_own_folders():
    # an editable install (the test set-up) has no difnav_cli/data: the checkout's folders are the built-ins
    assert builtin_dir("rules").resolve() == (ROOT / "rules").resolve()
    assert builtin_dir("worlds").resolve() == (ROOT / "worlds").resolve()
