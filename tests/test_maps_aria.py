"""ARIA .map parsing (difnav_cli/maps/aria.py): exact numbers from a handwritten map, errors, fuzzing."""

from __future__ import annotations

import math
import random
from pathlib import Path

import numpy as np
import pytest

from difnav_cli.config.diagnostics import ConfigError
from difnav_cli.maps.aria import parse_aria_map, read_map_file, rotated_rect

DATA = Path(__file__).resolve().parent / "data" / "maps"


def test_small_map_exact_numbers_mm_to_m():
    m = read_map_file(DATA / "small.map")
    assert m.header == "2D-Map"
    assert m.min_pos == (-1.0, -1.0) and m.max_pos == (5.0, 3.0)
    assert m.lines.shape == (5, 4)
    assert m.lines[4].tolist() == [2.0, 3.0, 2.0, 1.0]
    assert m.points.tolist() == [[2.5, 2.5], [2.51, 2.5], [-0.5, 2.5]]
    names = [g.name for g in m.goals]
    assert names == ["Far Corner", "desk"]  # the LAST quoted string, spaces kept; not "internal name"
    far, desk = m.goals
    assert (far.x, far.y, far.heading) == (3.5, 1.5, None)  # a plain Goal has no heading
    assert (desk.x, desk.y) == (1.0, 2.0) and desk.heading == pytest.approx(math.radians(-45.5), abs=1e-15)
    kinds = [(h.kind, h.name) for h in m.homes]
    assert kinds == [("DockPioneer", "dock1"), ("RobotHome", "Home")]
    assert m.homes[0].heading == pytest.approx(math.pi, abs=1e-15)
    assert m.home.kind == "RobotHome" and m.home.heading == pytest.approx(math.pi / 2, abs=1e-15)
    assert [r.corners for r in m.forbidden_lines] == [((2.0, -1.0), (2.0, 0.2))]
    # corners given as 4800 -200 4000 -800: normalised to the lower-left first
    assert m.forbidden_areas[0].corners == ((4.0, -0.8), (4.8, -0.8), (4.8, -0.2), (4.0, -0.2))
    assert m.boxes[0].corners == ((0.5, 1.2), (0.8, 1.2), (0.8, 1.5), (0.5, 1.5))
    assert m.warnings == ()


def test_home_is_the_first_dock_without_a_robot_home():
    m = parse_aria_map('2D-Map\nCairn: Dock 1000 -2000 -91.9 "" ICON "Dock"\nCairn: Dock 0 0 0 "" ICON "second"\n')
    assert m.home.name == "Dock" and (m.home.x, m.home.y) == (1.0, -2.0)
    assert m.home.heading == pytest.approx(-91.9 * math.pi / 180)


def test_rotation_of_a_forbidden_area_is_about_the_origin():
    # ARIA's ArMapObject::getRegionVertices rotates the from/to corners about the map origin (0, 0).
    m = parse_aria_map('2D-Map\nCairn: ForbiddenArea 0 0 90 "" ICON "" 1000 0 2000 500\n')
    got = np.array(m.forbidden_areas[0].corners)
    want = np.array([(0.0, 1.0), (0.0, 2.0), (-0.5, 2.0), (-0.5, 1.0)])  # (x, y) -> (-y, x)
    assert np.allclose(got, want, atol=1e-12)
    assert np.allclose(rotated_rect(1, 0, 2, 0.5, 180.0), [(-1, 0), (-2, 0), (-2, -0.5), (-1, -0.5)], atol=1e-12)


def test_ex_headers_other_sensor_sections_and_unknown_records_are_tolerated():
    text = ("2D-Map-Ex4\nSources: sonar\nMapInfo: GoalType Name=Goal\nCairn: Label 1 2 0 \"\" ICON \"x\"\n"
            "Cairn: Goal 1000 2000 0 \"a b\" ICON \"x y z\"\nLINES\n0 0 1000 0\nSONAR_DATA\n5 5\nblah blah\n"
            "DATA\n10 20\n")
    m = parse_aria_map(text)
    assert m.header == "2D-Map-Ex4"
    assert m.goals[0].name == "x y z"
    assert m.lines.tolist() == [[0.0, 0.0, 1.0, 0.0]] and m.points.tolist() == [[0.01, 0.02]]


def _codes(text):
    with pytest.raises(ConfigError) as exc:
        parse_aria_map(text, "t.map")
    return [(d.line, d.column, d.code) for d in exc.value.diagnostics]


def test_errors_carry_line_and_column():
    assert _codes("2D-Mop\nLINES\n") == [(1, 1, "E301")]
    assert _codes("") == [(1, 1, "E301")]
    assert _codes("2D-Map\nLINES\n0 0 10 0\n0 0 1x 0\n") == [(4, 5, "E302")]
    assert _codes("2D-Map\nDATA\n1 2 3\n") == [(3, 1, "E302")]
    assert _codes("2D-Map\nDATA\nnan 2\n") == [(3, 1, "E302")]
    assert _codes("2D-Map\nMinPos: 0\n") == [(2, 1, "E302")]
    assert _codes('2D-Map\nCairn: Goal 1 y 0 "" ICON "g"\n') == [(2, 15, "E302")]
    assert _codes("2D-Map\nCairn: Goal 1\n") == [(2, 8, "E303")]
    assert _codes("2D-Map\nNumLines: -3\n") == [(2, 11, "E302")]


def test_counts_that_disagree_are_warnings():
    m = parse_aria_map("2D-Map\nNumLines: 3\nNumPoints: 1\nLINES\n0 0 1 1\nDATA\n1 1\n", "t.map")
    assert [(d.line, d.code, d.severity) for d in m.warnings] == [(2, "W304", "warning")]
    assert "NumLines: 3 but the LINES section has 1" in m.warnings[0].message


def _amroffice_like() -> str:
    """A small map with every record kind AMROffice.map has (the shipped file may not be copied here)."""
    rng = random.Random(7)
    lines = ["2D-Map", "MinPos: -3000 -2000", "MaxPos: 4000 3000", "NumPoints: 40", "LineMinPos: -3000 -2000",
             "LineMaxPos: 4000 3000", "NumLines: 6",
             'MapInfo: DockType "Name=Dock" "Label=Dock" "Color0=0xffff00"',
             'MapInfo: SectorType Name=Sim.BoxObstacle "Label=Sim.BoxObstacle" Shape=Plain',
             'Cairn: ForbiddenLine -2000 3000 0 "" ICON "" -2000 3000 1000 3000',
             'Cairn: Dock -2000 -1000 -91.9 "" ICON "Dock" ',
             'Cairn: Goal 2000 1000 0 "" ICON "Far Away" ',
             'Cairn: Goal 0 2000 0 "" ICON "room1" ',
             'Cairn: ForbiddenArea 0 0 10 "" ICON "" 2500 -1500 3500 -500',
             'Cairn: Sim.BoxObstacle 0 0 0 "" ICON "" 500 500 900 900',
             "LINES", "-3000 -2000 4000 -2000", "4000 -2000 4000 3000", "4000 3000 -3000 3000",
             "-3000 3000 -3000 -2000", "1000 -2000 1000 500", "-1000 3000 -1000 1200", "DATA"]
    lines += [f"{rng.randint(-2900, 3900)} {rng.randint(-1900, 2900)}" for _ in range(40)]
    return "\n".join(lines) + "\n"


def test_fuzzed_maps_never_raise_anything_but_diagnostics():
    from difnav_cli.maps.world import map_world

    base = _amroffice_like()
    map_world(parse_aria_map(base, "base.map"))  # the unedited map is valid
    rng = random.Random(2024)
    alphabet = '0123456789 -.:"eE\nCairn:LINESDATAGoal\t,x'
    outcomes = {"ok": 0, "diagnostics": 0}
    for _ in range(400):
        text = list(base)
        for _ in range(rng.randint(1, 6)):
            op = rng.random()
            i = rng.randrange(len(text))
            if op < 0.35:
                del text[i:i + rng.randint(1, 12)]
            elif op < 0.7:
                text[i:i] = rng.choice(alphabet) * rng.randint(1, 3)
            elif op < 0.85:
                text[i:i] = rng.choice(["999999999999", "1e400", "-0", "nan", "inf", '"', "Cairn: Goal"])
            else:
                j = rng.randrange(len(text))
                text[i], text[j] = text[j], text[i]
        try:
            map_world(parse_aria_map("".join(text), "fuzz.map"))
            outcomes["ok"] += 1
        except ConfigError as exc:
            assert exc.diagnostics and all(d.line >= 1 for d in exc.diagnostics)
            outcomes["diagnostics"] += 1
    assert outcomes["ok"] > 0 and outcomes["diagnostics"] > 0  # both paths were exercised


def test_binary_and_missing_files(tmp_path):
    from difnav_cli.errors import DifnavError

    b = tmp_path / "b.map"
    b.write_bytes(b"2D-Map\n\x00\x01")
    with pytest.raises(ConfigError) as exc:
        read_map_file(b)
    assert exc.value.diagnostics[0].code == "E010"
    with pytest.raises(DifnavError):
        read_map_file(tmp_path / "none.map")
    latin = tmp_path / "l.map"
    latin.write_bytes('2D-Map\nCairn: Goal 0 0 0 "" ICON "Büro"\n'.encode("latin-1"))
    assert read_map_file(latin).goals[0].name == "Büro"


def test_fuzzed_maps_through_the_cli_end_in_one_line_diagnostics(tmp_path):
    from typer.testing import CliRunner

    from difnav_cli.cli.app import app

    runner = CliRunner()
    base = _amroffice_like()
    rng = random.Random(99)
    codes = set()
    for k in range(40):
        text = list(base)
        for _ in range(rng.randint(1, 4)):
            i = rng.randrange(len(text))
            if rng.random() < 0.5:
                del text[i:i + rng.randint(1, 30)]
            else:
                text[i:i] = rng.choice(["x", "9" * 12, '"', "\n", "Cairn: Dock 1 2", "-"])
        path = tmp_path / f"f{k}.map"
        path.write_text("".join(text))
        for args in (["worlds", "show", str(path)], ["worlds", "check", str(path)],
                     ["sim", "--world", str(path), "--goal", "room1", "--no-live", "--fast", "--max-time", "0.2"]):
            res = runner.invoke(app, args)
            assert res.exception is None or isinstance(res.exception, SystemExit), (args, res.output)
            assert "Traceback" not in res.output
            codes.add(res.exit_code)
    assert 0 in codes and 1 in codes  # both valid and invalid edits were met
