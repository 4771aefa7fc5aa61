"""What the plots show: the legend beside the world, not over it; what the colours mean; start and
goal marked (a live run's goal too); labelled axes; overlapping paths told apart."""

from __future__ import annotations

import pytest

pytest.importorskip("matplotlib")

import difnav_cli.plot as plot  # noqa: E402
from difnav_cli.config.rulebase import load_rulebase  # noqa: E402
from difnav_cli.sim.runner import Simulation  # noqa: E402
from difnav_cli.sim.world import load_world  # noqa: E402

TINY = "tests/data/worlds/tiny.yaml"


@pytest.fixture
def figures(monkeypatch):
    caught = []
    monkeypatch.setattr(plot, "_save", lambda plt, fig, path: caught.append(fig))
    return caught


@pytest.fixture(scope="module")
def run_steps():
    sim = Simulation.create(load_world(TINY), load_rulebase("rules/paper.yaml"), seed=0)
    while not sim.done:
        sim.step()
    return [(s.t, s.pose, s.record) for s in sim.result().samples]


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _legend_outside(fig, ax) -> bool:
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    return not _overlap(ax.get_legend().get_window_extent(renderer), ax.get_window_extent(renderer))


def test_the_run_plot_keeps_its_legends_off_the_world_and_explains_the_colours(figures, run_steps, tmp_path):
    plot.plot_run(tmp_path / "run.png", load_world(TINY), run_steps)
    ax, axr = figures[0].axes
    assert _legend_outside(figures[0], ax) and _legend_outside(figures[0], axr)
    assert "largest share of w" in ax.get_legend().get_title().get_text()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"obstacle", "start", "goal"} <= set(labels)


def test_a_live_run_plot_marks_its_goal(figures, run_steps, tmp_path):
    plot.plot_run(tmp_path / "live.png", None, run_steps, goal=(1.5, 0.0))
    goal = [ln for ln in figures[0].axes[0].get_lines() if ln.get_label() == "goal"]
    assert len(goal) == 1 and list(goal[0].get_xdata()) == [1.5] and list(goal[0].get_ydata()) == [0.0]


def test_the_compare_plot_labels_its_axes_and_keeps_overlapping_paths_apart(figures, tmp_path):
    same = [(0.0, 0.0), (0.5, 0.0), (1.5, 0.0)]  # three strategies that drove the same path
    plot.plot_paths(tmp_path / "cmp.png", load_world(TINY), {"dif": same, "blend": same, "priority": same})
    ax = figures[0].axes[0]
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
    assert _legend_outside(figures[0], ax)
    lines = {ln.get_label(): ln for ln in ax.get_lines() if ln.get_label() in ("dif", "blend", "priority")}
    assert len({ln.get_linestyle() for ln in lines.values()}) == 3  # each its own dash pattern
    widths = sorted(ln.get_linewidth() for ln in lines.values())
    assert widths[0] < widths[1] < widths[2]  # and the ones underneath wider: every colour shows
