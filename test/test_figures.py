"""Tests of the paper's figures (trajga_ros.viz): files, sizes, titles, recorded generations."""

from __future__ import annotations

import dataclasses
from pathlib import Path
import sys

import numpy as np
import pytest
from support.figures import expected_size, png_size
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import GAConfig, PRESETS
from trajga_ros.io.scenario import load_scenario, Scenario
from trajga_ros.planning import plan, PlanResult
from trajga_ros.viz import figures
from trajga_ros.viz.convergence import snapshot_generations
from trajga_ros.viz.mpl import PlottingUnavailable
from trajga_ros.viz.trajectory import trajectory_figure
from trajga_ros.viz.world import world_figure

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / 'config' / 'scenarios'
MATPLOTLIB_MODULES = ('matplotlib', 'matplotlib.backends.backend_agg', 'matplotlib.figure',
                      'matplotlib.patches')


def planned(case: str, **ga: int) -> tuple[Scenario, PlanResult]:
    scenario = load_scenario(SCENARIOS / f'{case}.yaml')
    config = scenario.ga_config('default', seed=0, **ga)
    return scenario, plan(scenario.problem, config,
                          snapshot_generations=snapshot_generations(config))


@pytest.fixture(scope='module')
def feasible() -> tuple[Scenario, PlanResult]:
    scenario, result = planned('paper_one_obstacle_neg', generations=30)
    assert result.outcome is Outcome.SUCCEEDED, result.reason
    return scenario, result


@pytest.fixture(scope='module')
def infeasible() -> tuple[Scenario, PlanResult]:
    scenario, result = planned('paper_near_start_strict', generations=10)
    assert result.outcome is Outcome.NO_VALID_PATH, result.reason
    return scenario, result


def test_write_figures_of_a_feasible_plan(feasible: tuple, tmp_path: Path) -> None:
    pytest.importorskip('matplotlib')
    written = figures.write_figures(*feasible, tmp_path / 'new')
    assert tuple(written) == figures.FIGURE_KINDS
    for kind, path in written.items():
        assert path == tmp_path / 'new' / f'paper_one_obstacle_neg_{kind}.png'
        assert png_size(path) == expected_size(kind)


def test_write_figures_of_an_infeasible_plan_has_no_trajectory(infeasible: tuple,
                                                                tmp_path: Path) -> None:
    pytest.importorskip('matplotlib')
    written = figures.write_figures(*infeasible, tmp_path)
    assert tuple(written) == ('world', 'joint_space', 'convergence')
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in
                                                                 written.values())
    with pytest.raises(ValueError, match='no_valid_path'):
        trajectory_figure(*infeasible)


def test_titles_give_the_cost_or_the_reason(feasible: tuple, infeasible: tuple) -> None:
    pytest.importorskip('matplotlib')
    title = world_figure(*feasible).get_suptitle()
    assert title.startswith('paper_one_obstacle_neg: T = ') and '(seed 0)' in title
    failed = ' '.join(world_figure(*infeasible).get_suptitle().split())
    assert failed.startswith('paper_near_start_strict: no path (no_valid_path, seed 0): no '
                             'collision-free path')


def test_figure_file_names_are_safe(feasible: tuple) -> None:
    scenario, result = feasible
    odd = dataclasses.replace(scenario, name='../a b/c')
    paths = figures.figure_paths(odd, result, 'out')
    assert [path.name for path in paths.values()] == [
        f'a_b_c_{kind}.png' for kind in figures.FIGURE_KINDS]
    assert all(path.parent == Path('out') for path in paths.values())


def test_plot_shows_the_same_plan_as_trajga_plan() -> None:
    scenario = load_scenario(SCENARIOS / 'paper_four_obstacles.yaml')
    config = scenario.ga_config('default', seed=3)
    plain = plan(scenario.problem, config)
    generations = snapshot_generations(config)
    recorded = plan(scenario.problem, config, snapshot_generations=generations)
    assert recorded.cost == plain.cost
    np.testing.assert_array_equal(recorded.joint_path, plain.joint_path)
    assert set(recorded.snapshots) <= set(generations)
    assert 5 in recorded.snapshots


def test_snapshot_generations_are_the_papers_clipped_to_the_run() -> None:
    assert snapshot_generations(PRESETS['paper']) == (1, 5, 100, 500)
    assert snapshot_generations(GAConfig(generations=100)) == (1, 5, 100)
    assert snapshot_generations(GAConfig(generations=20)) == (1, 5, 20)
    assert snapshot_generations(GAConfig(generations=1)) == (1,)


def test_drawing_without_matplotlib_raises(monkeypatch: pytest.MonkeyPatch,
                                           feasible: tuple) -> None:
    for name in MATPLOTLIB_MODULES:
        monkeypatch.setitem(sys.modules, name, None)
    with pytest.raises(PlottingUnavailable, match='pip install matplotlib'):
        world_figure(*feasible)
