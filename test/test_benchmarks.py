"""
The comparison benchmark's own pieces: grid optimum, scenes, polyline timing, peer adapters.

Fast (coarse grids, short budgets); no test asserts a time. Peers whose package is missing
are skipped.
"""

import dataclasses
import json
import math

import numpy as np
from numpy.testing import assert_allclose
import pytest
from trajga_ros.cli import bench, bench_results
from trajga_ros.io.paths import config_path
from trajga_ros.planning import PlanningProblem
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
import yaml

from benchmarks import compare, grid, model, optima, peers, polyline, report, scenes
from benchmarks.independent_check import path_violations

grid_optimum = grid.grid_optimum
path_cost, polyline_is_safe = model.path_cost, model.polyline_is_safe
task_from_problem, verify_path = model.task_from_problem, model.verify_path
merge_collinear, polyline_duration = polyline.merge_collinear, polyline.polyline_duration
segment_duration = polyline.segment_duration
paper_tasks, random_tasks = scenes.paper_tasks, scenes.random_tasks

#: The C-space optima of the shared reading notes (deg), measured there independently of this
#: grid: a cross-check of the grid, not the values the benchmark reports (config/optima.yaml).
NOTES_T_OPT = {'paper_one_obstacle_neg': 108.39, 'paper_four_obstacles': 104.89,
               'paper_near_start': 131.14}


@pytest.fixture(scope='module')
def paper():
    return {task.name: task for task in paper_tasks()}


def _free_task(obstacles=(), limits=((0.0, math.pi), (0.0, math.pi)), mu=0.5):
    problem = PlanningProblem(TwoLinkArm(joint_limits=np.array(limits)),
                              Scene(np.array(obstacles, dtype=float).reshape(-1, 2)),
                              np.array([1.7, 0.8]), np.array([-1.8, 0.2]), mu=mu)
    return task_from_problem('hand', 'test', problem)


# --- the grid optimum ----------------------------------------------------------------------

@pytest.mark.parametrize('mu', [0.3, 0.5])
def test_grid_without_obstacles_is_the_weighted_l1_distance(mu):
    # Any monotone staircase has the L1 length of the straight motion: exact, whatever the grid.
    task = _free_task(mu=mu)
    result = grid_optimum(task, 2.0)
    expected = np.abs(task.q_goal - task.q_start) @ [mu, 1 - mu]
    assert result.solvable
    assert result.cost == pytest.approx(expected, abs=1e-9)
    assert_allclose(result.path[[0, -1]], [task.q_start, task.q_goal])


@pytest.mark.parametrize('name', sorted(NOTES_T_OPT))
def test_coarse_grid_reproduces_the_paper_notes_optimum(paper, name):
    # Tolerance: the grid path is certified collision-free, so it cannot beat the continuous
    # optimum; PAPER_NOTES' values sit within 0.2 deg of our 0.25-deg grid, hence the 0.5 deg
    # below. Above, a staircase keeps a cell's distance from every obstacle curve it skirts,
    # which costs about a cell per contact: observed +0.2 / +0.7 / +1.7 deg at 0.25 / 0.5 / 1
    # deg cells, linear in the cell size; 2 cells is the bound.
    cell = 0.5
    result = grid_optimum(paper[name], cell)
    assert result.solvable
    assert NOTES_T_OPT[name] - 0.5 <= result.cost_deg <= NOTES_T_OPT[name] + 2 * cell
    assert verify_path(paper[name], result.path) == (True, '')
    # Certified again piece by piece at the grid's own cell size (its edges' length).
    assert polyline_is_safe(paper[name].problem, result.path, max_piece=math.radians(cell))


def test_grid_reports_the_strict_case_unsolvable(paper):
    result = grid_optimum(paper['paper_near_start_strict'], 1.0)
    assert not result.solvable and math.isinf(result.cost) and len(result.path) == 0


def test_grid_reports_a_swept_point_unsolvable():
    # A point 0.5 m from the base at a polar angle between the two joint-1 angles: link 1 must
    # pass over it (joint 1 cannot go round: its range is less than a turn).
    task = _free_task()
    alpha = 0.5 * (task.q_start[0] + task.q_goal[0])
    blocked = _free_task(obstacles=[[0.5 * math.cos(alpha), 0.5 * math.sin(alpha)]])
    assert grid_optimum(task, 2.0).solvable
    assert not grid_optimum(blocked, 2.0).solvable


# --- the cached optima of trajga bench (config/optima.yaml) ---------------------------------

@pytest.fixture(scope='module')
def optima_file():
    return yaml.safe_load(config_path('optima.yaml').read_text(encoding='utf-8'))


def test_optima_file_matches_the_grid_at_its_resolution(optima_file):
    # The file states its resolution and, per case, a hash of the inputs of its value: both
    # re-checked here, and every value recomputed (a few seconds at 0.25 deg).
    resolution = optima_file['resolution_deg']
    assert resolution == grid.FINE_RESOLUTION_DEG
    assert set(optima_file['cases']) == set(bench_results.ALL_CASES)
    for task in paper_tasks(bench_results.ALL_CASES):
        entry = optima_file['cases'][task.name]
        assert entry['inputs'] == grid.cache_key(task, resolution), task.name
        result = grid_optimum(task, resolution)
        if task.name in bench_results.MUST_FAIL_CASES:
            assert not result.solvable and entry['cost_rad'] is None, task.name
            continue
        assert result.solvable, task.name
        assert entry['cost_rad'] == pytest.approx(result.cost, abs=1e-9), task.name
        assert entry['cost_deg'] == pytest.approx(result.cost_deg, abs=1e-4), task.name
        # An upper bound: the grid's own path, which the independent checker accepts.
        assert verify_path(task, result.path) == (True, ''), task.name
    assert optima.differences(optima.compute(resolution), resolution,
                              config_path('optima.yaml').read_text(encoding='utf-8')) == []


def test_trajga_bench_reads_what_the_file_holds(optima_file):
    loaded = bench.load_optima()
    assert loaded.resolution_deg == optima_file['resolution_deg']
    assert loaded.cost_deg == {name: entry['cost_deg']
                               for name, entry in optima_file['cases'].items()}


def test_optima_check_finds_a_stale_file(optima_file):
    entries = {name: dict(entry) for name, entry in optima_file['cases'].items()}
    resolution = optima_file['resolution_deg']
    text = optima.render(entries, resolution)
    assert optima.differences(entries, resolution, text) == []
    four, near = entries['paper_four_obstacles'], entries['paper_near_start']
    stale = {**entries, 'paper_four_obstacles': {**four, 'inputs': '0' * 16}}
    assert optima.differences(entries, resolution, optima.render(stale, resolution)) == [
        f'paper_four_obstacles: inputs {"0" * 16}, now {four["inputs"]}']
    cheaper = {**entries, 'paper_near_start': {**near, 'cost_rad': near['cost_rad'] - 1e-6}}
    assert len(optima.differences(entries, resolution, optima.render(cheaper, resolution))) == 1
    assert optima.differences(entries, 1.0, text) == ['resolution 0.25 deg, expected 1.0 deg']
    assert optima.differences(entries, resolution, '')[0].startswith('not an optima file')


# --- the scenes ----------------------------------------------------------------------------

def test_random_scenes_are_seeded_valid_and_include_unsolvable_ones():
    def proven(task):
        return grid_optimum(task, 3.0).solvable

    first, _ = random_tasks(5, 7, proven)
    second, _ = random_tasks(5, 7, proven)
    assert [t.description for t in first] == [t.description for t in second]
    assert [t.unsolvable_by_construction for t in first] == [False] * 4 + [True]
    for task in first:
        obstacles = task.problem.scene.obstacles
        assert 1 <= len(obstacles) <= 8
        assert np.all(np.hypot(*obstacles.T) < task.problem.arm.outer_radius)
        assert task.problem.arm.within_limits(task.q_start)
        assert task.problem.arm.within_limits(task.q_goal)
    assert not grid_optimum(first[-1], 3.0).solvable


# --- the verdict ---------------------------------------------------------------------------

def test_verdict_refuses_the_straight_motion_through_the_obstacle(paper):
    # PAPER_NOTES: case 1's straight joint motion passes through the obstacle.
    task = paper['paper_one_obstacle_neg']
    straight = np.stack([task.q_start, task.q_goal])
    assert not polyline_is_safe(task.problem, straight)
    valid, reason = verify_path(task, straight)
    assert not valid and 'sweeps' in reason
    assert not verify_path(task, straight[::-1])[0]      # wrong ends


# --- polyline timing -----------------------------------------------------------------------

def test_segment_profiles_trapezoidal_and_triangular():
    # 2 rad at 1 rad/s and 2 rad/s^2: 0.5 s up, 1.5 s cruise, 0.5 s down.
    assert segment_duration([2.0, 0.0], 1.0, 2.0) == pytest.approx(2.5)
    # 0.25 rad never reaches 1 rad/s: triangular, 2 sqrt(d / a).
    assert segment_duration([0.25, 0.0], 1.0, 2.0) == pytest.approx(2 * math.sqrt(0.125))
    # The slowest joint rules: joint 2 moves 2 rad while joint 1 moves 1 rad.
    assert segment_duration([1.0, -2.0], 1.0, 2.0) == pytest.approx(2.5)


def test_polyline_stops_at_corners_and_merges_collinear_runs():
    straight = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [2.0, 0.0]])
    assert len(merge_collinear(straight)) == 2
    assert polyline_duration(straight, 1.0, 2.0) == (pytest.approx(2.5), 0)
    corner = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    duration, stops = polyline_duration(corner, 1.0, 2.0)
    assert stops == 1
    # Rest at the corner: two rest-to-rest runs, slower than one run of the same length.
    assert duration == pytest.approx(2 * segment_duration([1.0, 0.0], 1.0, 2.0))
    assert duration > segment_duration([2.0, 0.0], 1.0, 2.0)
    # A kink below the corner angle is no stop.
    bent = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1e-4]])
    assert polyline_duration(bent, 1.0, 2.0)[1] == 0


# --- the peer adapters ---------------------------------------------------------------------

def _check(task, attempts, solvable):
    assert attempts
    for attempt in attempts:
        if attempt.claimed:
            assert solvable, f'{attempt.planner} claimed a path on an unsolvable scene'
            assert verify_path(task, attempt.q_path) == (True, '')
            arm = task.problem.arm
            assert path_violations(attempt.q_path, arm.link_lengths,
                                   task.problem.scene.obstacles,
                                   task.problem.scene.clearance) == (0, 0)
            assert math.isfinite(path_cost(task.problem, attempt.q_path))
        else:
            assert attempt.q_path is None


ADAPTERS = {
    'trajga': (None, lambda task, seed: peers.run_trajga(task, seed, 'default')),
    'rrt_connect': ('ompl', lambda task, seed: peers.run_rrt_connect(task, seed, 0.3)),
    'rrt_star': ('ompl', lambda task, seed: peers.run_rrt_star(task, seed, (0.05, 0.15))),
    'de': (None, lambda task, seed: peers.run_differential_evolution(task, seed)),
    'cma': ('cma', lambda task, seed: peers.run_cma_es(task, seed, max_evaluations=1500)),
    'deap': ('deap', lambda task, seed: peers.run_deap_ga(task, seed, generations=25)),
}


@pytest.mark.parametrize('adapter', sorted(ADAPTERS))
def test_peer_adapters_claim_only_valid_paths(paper, adapter):
    package, run = ADAPTERS[adapter]
    if package:
        pytest.importorskip(package)
    solvable = paper['paper_one_obstacle_neg']
    attempts = run(solvable, 0)
    _check(solvable, attempts, True)
    if adapter not in ('deap', 'rrt_star'):       # too few generations / too short a budget
        assert attempts[-1].claimed
    _check(paper['paper_near_start_strict'], run(paper['paper_near_start_strict'], 0), False)


# --- the report --------------------------------------------------------------------------------

def test_report_writes_the_tables_the_json_and_the_plot(paper, tmp_path):
    pytest.importorskip('matplotlib')
    task = paper['paper_one_obstacle_neg']
    summary = grid.summarise(task, grid_optimum(task, 1.0))
    rows = [compare.grid_row(task, summary)]
    rows += [compare.judge(task, attempt, 0, summary.cost)
             for attempt in peers.run_trajga(task, 0, 'default')]
    settings = {key: list(value) if isinstance(value, tuple) else value
                for key, value in dataclasses.asdict(compare.QUICK).items()}
    meta = {'command': 'test', 'date': 'today', 'machine': report.machine(), 'python': '3.11',
            'packages': report.versions(), 'missing_peers': ['ompl'], 'wall_time_s': 1.0,
            'load_average': [0.0, 0.0], 'settings': settings, 'random_seed': 1,
            'random_rejected': 0, 'scenes': [report.scene_entry(task, summary)]}
    text = report.write(rows, meta, tmp_path)
    assert f'## paper_one_obstacle_neg (T_opt = {summary.cost_deg:.2f} deg)' in text
    assert '| trajga default | 1/1 |' in text and '| grid optimum | 1/1 |' in text
    assert '- not run (package missing): ompl' in text
    assert (tmp_path / 'comparison.md').read_text() == text
    data = json.loads((tmp_path / 'comparison.json').read_text())
    assert data['columns'] == list(report.COLUMNS) and len(data['rows']) == 2
    assert (tmp_path / 'comparison.png').read_bytes()[:4] == b'\x89PNG'
