"""The README a new user reads: the venv line before the set-up commands, the office plot it shows is
in the repository, completion is explained, and .ci/run runs exactly its test command."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_the_venv_line_comes_before_the_set_up_commands():
    venv = README.index("python3 -m venv .venv")
    assert venv < README.index("pip install -e '.[plot]'") and venv < README.index("pip install -q -e '.[test]'")


def test_every_image_the_readme_shows_is_in_the_repository():
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", README)
    assert "docs/office.png" in images
    assert all((ROOT / image).is_file() for image in images)


def test_shell_completion_is_one_line():
    assert "difnav --install-completion" in README


def test_ci_runs_the_readme_test_command():
    command = "pip install -q -e '.[test]' && python -m pytest"
    assert command in README and command in (ROOT / ".ci" / "run").read_text(encoding="utf-8")
