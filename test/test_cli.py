"""Tests of the trajga command line: output, exit statuses, plots and the benchmark."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
from pathlib import Path
import subprocess
import sys
from typing import Any

import numpy as np
from numpy.testing import assert_allclose
import pytest
from support.scenes import paper_one_obstacle_data
from trajga_ros.cli import bench, bench_results
from trajga_ros.cli import plan as plan_command
from trajga_ros.cli.main import main
from trajga_ros.cli.plan import ProgressBar
from trajga_ros.core.outcome import Outcome
from trajga_ros.io.exit_codes import EXIT_BROKEN_PIPE, EXIT_INTERNAL_ERROR
from trajga_ros.io.paths import config_path
from trajga_ros.planning import PlanResult
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
import yaml

REPO = Path(__file__).resolve().parents[1]
#: Small GA settings: these tests are about the interface, not about the quality of plans.
FAST_GA = {'population_size': 24, 'generations': 20, 'seed': 1}
FAST = paper_one_obstacle_data('fast_one_obstacle', FAST_GA)
PLAN_KEYS = {'feasible', 'reason', 'cost', 'cost_deg', 'joint_path', 'ee_path',
             'interior_points', 'trajectory', 'generations', 'evaluations', 'plan_time_s',
             'seed', 'outcome', 'unique_evaluations', 'stop_reason', 'timing_time_s',
             'duration_s', 'best_history', 'scenario', 'preset'}


def write_scenario(tmp_path: Path, name: str = 'fast.yaml', **changes: Any) -> Path:
    """Write the fast scenario with some top-level keys changed into ``tmp_path``."""
    data = copy.deepcopy(FAST)
    data.update(changes)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data), encoding='utf-8')
    return path


def _no_constants(name: str) -> None:
    raise AssertionError(f'JSON holds {name}, which is not valid JSON')


def run_json(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict[str, Any]]:
    status = main(['plan', *args, '--json'])
    out = capsys.readouterr().out
    return status, json.loads(out, parse_constant=_no_constants)


@pytest.fixture
def fast(tmp_path: Path) -> Path:
    return write_scenario(tmp_path)


def test_plan_json_has_the_interface_keys(capsys: pytest.CaptureFixture[str],
                                          fast: Path) -> None:
    status, data = run_json(capsys, str(fast))
    assert status == 0
    assert PLAN_KEYS <= set(data)
    assert data['feasible'] is True
    assert data['outcome'] == Outcome.SUCCEEDED.value
    assert data['scenario'] == 'fast_one_obstacle'
    assert data['preset'] == 'default'
    assert data['seed'] == FAST_GA['seed']
    assert 0 < data['evaluations'] <= FAST_GA['population_size'] * FAST_GA['generations']
    assert 1 <= data['generations'] <= FAST_GA['generations']
    assert len(data['best_history']) == data['generations']
    assert data['cost_deg'] == pytest.approx(math.degrees(data['cost']))
    assert data['plan_time_s'] > 0


def test_plan_json_paths_run_from_start_to_target(capsys: pytest.CaptureFixture[str],
                                                  fast: Path) -> None:
    _, data = run_json(capsys, str(fast))
    arm = TwoLinkArm(np.array(FAST['arm']['link_lengths']),
                     np.array(FAST['arm']['joint_limits']))
    joint_path = np.array(data['joint_path'])
    ee_path = np.array(data['ee_path'])
    assert joint_path.shape[1] == 2 and ee_path.shape == joint_path.shape
    assert_allclose(ee_path[[0, -1]], [FAST['start'], FAST['target']], atol=1e-9)
    assert_allclose(arm.forward(joint_path), ee_path, atol=1e-9)
    assert np.array(data['interior_points']).shape == (FAST['interior_points'], 2)

    points = data['trajectory']
    assert {'t', 'positions', 'velocities', 'accelerations'} <= set(points[0])
    t = np.array([point['t'] for point in points])
    assert t[0] == 0.0 and np.all(np.diff(t) > 0)
    assert data['duration_s'] == pytest.approx(t[-1])
    assert_allclose(points[0]['positions'], joint_path[0], atol=1e-9)
    assert_allclose(points[-1]['positions'], joint_path[-1], atol=1e-9)
    assert_allclose([points[0]['velocities'], points[-1]['velocities']], 0.0, atol=1e-9)


def test_equal_seeds_give_equal_plans(capsys: pytest.CaptureFixture[str], fast: Path) -> None:
    _, first = run_json(capsys, str(fast), '--seed', '5')
    _, second = run_json(capsys, str(fast), '--seed', '5')
    assert first['seed'] == second['seed'] == 5  # --seed overrides the scenario's ga.seed
    assert first['joint_path'] == second['joint_path']
    assert first['cost'] == second['cost']


def test_paper_preset_is_selectable(capsys: pytest.CaptureFixture[str], fast: Path) -> None:
    _, data = run_json(capsys, str(fast), '--preset', 'paper')
    assert data['preset'] == 'paper'
    assert data['generations'] <= FAST_GA['generations']


def test_human_summary(capsys: pytest.CaptureFixture[str], fast: Path) -> None:
    assert main(['plan', str(fast)]) == 0
    out = capsys.readouterr().out
    assert out.startswith('fast_one_obstacle: succeeded')
    for word in ('deg', 'interior points', 'plan time', 'generations', 'evaluations',
                 'trajectory'):
        assert word in out


def test_unsolvable_case_exits_1(capsys: pytest.CaptureFixture[str]) -> None:
    strict = config_path('scenarios', 'paper_near_start_strict.yaml')
    status, data = run_json(capsys, str(strict), '--preset', 'default', '--seed', '0')
    assert status == 1
    assert data['feasible'] is False
    assert data['outcome'] == Outcome.NO_VALID_PATH.value
    assert data['reason']
    assert data['cost'] is None and data['cost_deg'] is None
    assert data['joint_path'] == [] and data['trajectory'] == []
    assert data['duration_s'] is None
    assert all(cost is None for cost in data['best_history'])


BAD_INPUT = [
    ('unknown_key', {'colour': 'red'}, 'colour'),
    ('nan', {'clearance': math.nan}, 'clearance'),
    ('nan_in_start', {'start': [math.nan, 0.8]}, 'start[0]'),
    ('unreachable_target', {'target': [2.5, 0.0]}, Outcome.GOAL_UNREACHABLE.value),
    ('target_outside_limits', {'target': [0.5, -1.5]}, Outcome.GOAL_UNREACHABLE.value),
    # Obstacles at the middle of link 2 in the target and in the start configuration.
    ('target_in_collision', {'obstacles': [[-1.3266, 0.3608]], 'clearance': 0.01},
     Outcome.GOAL_IN_COLLISION.value),
    ('start_in_collision', {'obstacles': [[1.348, 0.4449]], 'clearance': 0.01},
     Outcome.START_IN_COLLISION.value),
    ('negative_k', {'interior_points': -1}, 'interior_points'),
    ('bits_0', {'ga': {**FAST_GA, 'bits': 0}}, 'ga.bits'),
    ('bits_31', {'ga': {**FAST_GA, 'bits': 31}}, 'ga.bits'),
]


@pytest.mark.parametrize(('changes', 'named'), [case[1:] for case in BAD_INPUT],
                         ids=[case[0] for case in BAD_INPUT])
def test_bad_input_exits_2_with_one_line(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                         changes: dict[str, Any], named: str) -> None:
    path = write_scenario(tmp_path, **changes)
    for extra in ([], ['--json']):
        assert main(['plan', str(path), *extra]) == 2
        captured = capsys.readouterr()
        assert captured.out == ''
        assert captured.err.startswith('trajga: error: ')
        assert captured.err.count('\n') == 1
        assert named in captured.err


@pytest.mark.parametrize('args', [
    ['plan', 'absent.yaml'],
    ['plan', 'fast.yaml', '--seed', '-1'],
    ['plan', 'fast.yaml', '--preset', 'fastest'],
    ['plan'],
    ['bench', '--seeds', '0'],
    [],
], ids=['missing_file', 'negative_seed', 'unknown_preset', 'no_file', 'no_seeds', 'no_command'])
def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                             monkeypatch: pytest.MonkeyPatch, args: list[str]) -> None:
    write_scenario(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    captured = capsys.readouterr()
    assert captured.out == ''
    assert captured.err.startswith('trajga: error: ')
    assert captured.err.count('\n') == 1


def test_plot_writes_a_png(capsys: pytest.CaptureFixture[str], fast: Path,
                           tmp_path: Path) -> None:
    pytest.importorskip('matplotlib')
    image = tmp_path / 'plan.png'
    assert main(['plan', str(fast), '--plot', str(image)]) == 0
    assert image.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert 'succeeded' in capsys.readouterr().out


def test_plot_of_an_infeasible_plan(capsys: pytest.CaptureFixture[str],
                                    tmp_path: Path) -> None:
    pytest.importorskip('matplotlib')
    # The paper's unsolvable case 3: an obstacle near the start, joint 1 within [0, 180] deg.
    path = write_scenario(tmp_path, obstacles=[[1.3, 0.7]],
                          ga={'population_size': 8, 'generations': 3})
    image = tmp_path / 'failed.png'
    assert main(['plan', str(path), '--plot', str(image), '--seed', '0']) == 1
    assert image.stat().st_size > 0
    capsys.readouterr()


def test_plot_without_matplotlib_exits_2(capsys: pytest.CaptureFixture[str], fast: Path,
                                         tmp_path: Path,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ('matplotlib', 'matplotlib.backends.backend_agg', 'matplotlib.figure',
                 'matplotlib.patches'):
        monkeypatch.setitem(sys.modules, name, None)  # makes the import fail
    image = tmp_path / 'plan.png'
    assert main(['plan', str(fast), '--json', '--plot', str(image)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ''
    assert 'matplotlib' in captured.err
    assert not image.exists()


def test_plot_to_an_unwritable_place_exits_2(capsys: pytest.CaptureFixture[str], fast: Path,
                                             tmp_path: Path) -> None:
    pytest.importorskip('matplotlib')
    assert main(['plan', str(fast), '--plot', str(tmp_path / 'absent' / 'plan.png')]) == 2
    captured = capsys.readouterr()
    assert captured.out == ''
    assert captured.err.startswith('trajga: error: cannot write the plot')


@pytest.mark.parametrize(('changes', 'status'), [
    ({}, 0),
    ({'obstacles': [[1.3, 0.7]], 'ga': {'population_size': 8, 'generations': 3, 'seed': 0}},
     1),
    ({'colour': 'red'}, 2),
], ids=['feasible', 'infeasible', 'bad_input'])
def test_module_entry_point_exit_status(tmp_path: Path, changes: dict[str, Any],
                                        status: int) -> None:
    path = write_scenario(tmp_path, **changes)
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(
        filter(None, [str(REPO), os.environ.get('PYTHONPATH')]))}
    done = subprocess.run([sys.executable, '-m', 'trajga_ros.cli.main', 'plan', str(path),
                           '--json'], capture_output=True, text=True, env=env, cwd=tmp_path,
                          timeout=120)
    assert done.returncode == status, done.stderr
    if status == 2:
        assert done.stdout == ''
        assert done.stderr.startswith('trajga: error: ')
    else:
        assert json.loads(done.stdout)['feasible'] is (status == 0)


def test_bench_json(capsys: pytest.CaptureFixture[str]) -> None:
    status = main(['bench', '--seeds', '1', '--cases', 'paper_one_obstacle_neg',
                   'paper_near_start_strict', '--presets', 'default', '--json'])
    captured = capsys.readouterr()
    assert status == 0
    data = json.loads(captured.out, parse_constant=_no_constants)
    optima = bench.load_optima()
    grid = optima.cost_deg['paper_one_obstacle_neg']
    assert data['seeds'] == [0] and data['failed'] is False
    assert data['grid_resolution_deg'] == optima.resolution_deg
    solvable, strict = data['cases']
    assert (solvable['case'], solvable['preset'], solvable['must_fail']) == \
        ('paper_one_obstacle_neg', 'default', False)
    assert solvable['grid_cost_deg'] == grid
    assert solvable['successes'] == 1
    # The grid's T is an upper bound on the optimum, within a few tenths of a degree of it
    # at its resolution: no plan can be much cheaper.
    assert solvable['median_cost_deg'] >= grid - 0.5
    assert solvable['median_over_grid'] == pytest.approx(solvable['median_cost_deg'] / grid)
    assert solvable['median_evaluations_per_s'] > 0
    assert strict['must_fail'] is True and strict['successes'] == 0
    assert strict['grid_cost_deg'] is None
    assert [run['seed'] for run in strict['runs']] == [0]
    assert 'paper_near_start_strict' in captured.err  # progress goes to stderr


def _run(seed: int, outcome: Outcome, cost: float, time_s: float) -> bench_results.Run:
    return bench_results.Run(seed, outcome, cost, time_s, evaluations=1000,
                             unique_evaluations=500, generations=10)


def test_bench_statistics_and_table() -> None:
    solvable = bench_results.CaseResult('paper_four_obstacles', 'paper', [
        _run(0, Outcome.SUCCEEDED, 110.0, 0.5), _run(1, Outcome.SUCCEEDED, 120.0, 1.0),
        _run(2, Outcome.NO_VALID_PATH, math.inf, 2.0)], grid_cost_deg=104.25)
    summary = solvable.summary()
    assert summary['successes'] == 2 and summary['run_count'] == 3
    assert summary['median_cost_deg'] == 115.0 and summary['worst_cost_deg'] == 120.0
    assert summary['median_over_grid'] == pytest.approx(115.0 / 104.25)
    assert summary['median_plan_time_s'] == 1.0 and summary['worst_plan_time_s'] == 2.0
    assert summary['median_evaluations_per_s'] == pytest.approx(1000.0)
    assert summary['median_unique_evaluations_per_s'] == pytest.approx(500.0)
    strict = bench_results.CaseResult('paper_near_start_strict', 'default',
                                      [_run(0, Outcome.NO_VALID_PATH, math.inf, 0.3)])
    strict.runs[0] = dataclasses.replace(strict.runs[0], proven=True)
    assert strict.summary()['proven'] == 1
    assert not bench_results.bench_failed([solvable, strict])
    optima = bench_results.GridOptima(0.25, {'paper_four_obstacles': 104.25})
    table = bench_results.format_table([solvable, strict], optima)
    assert table.index('paper_four_obstacles') < table.index('Must fail') \
        < table.index('paper_near_start_strict')
    assert '115.00' in table and '104.25' in table and 'no_valid_path x1' in table
    assert 'proven' in table and '  1/1 ' in table
    assert 'grid T' in table and 'upper bound on the optimum' in table
    assert '0.25-deg C-space grid' in table and 'opt T' not in table
    strict.runs.append(_run(1, Outcome.SUCCEEDED, 140.0, 0.3))
    assert bench_results.bench_failed([solvable, strict])


def test_bench_reads_the_grid_optima_file(tmp_path: Path) -> None:
    optima = bench.load_optima()
    assert set(optima.cost_deg) == set(bench_results.ALL_CASES)
    assert optima.cost_deg['paper_near_start_strict'] is None
    assert all(optima.cost_deg[case] > 90.0 for case in bench_results.SOLVABLE_CASES)
    bad = tmp_path / 'optima.yaml'
    bad.write_text('cases: [1, 2]\n')
    with pytest.raises(ValueError, match='benchmarks.optima'):
        bench.load_optima(bad)


def test_progress_bar_draws_generation_and_cost_and_erases_itself():
    import io

    stream = io.StringIO()
    bar = ProgressBar(100, stream)
    bar(1, math.inf, False, 0.0)
    bar(2, 1.9, True, 0.01)                  # throttled: within 0.1 s of the last draw
    bar(50, math.radians(110.0), True, 0.5)
    bar.close()
    text = stream.getvalue()
    assert 'generation 1/100, no feasible path yet' in text
    assert 'generation 2/' not in text
    assert 'generation 50/100, best T  110.00 deg' in text
    assert text.endswith('\r\033[K')


def test_no_progress_bar_when_not_on_a_terminal(tmp_path, capsys):
    path = tmp_path / 'fast.yaml'
    path.write_text(yaml.safe_dump(FAST))
    main(['plan', str(path)])
    assert 'generation' not in capsys.readouterr().err


def test_an_internal_error_has_its_own_exit_status(capsys: pytest.CaptureFixture[str],
                                                   fast: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(*args: Any, **kwargs: Any) -> PlanResult:
        return PlanResult(Outcome.INTERNAL_ERROR, reason='ZeroDivisionError: division by zero')

    monkeypatch.setattr(plan_command, 'plan', broken)
    for extra in ([], ['--json']):
        assert main(['plan', str(fast), *extra]) == EXIT_INTERNAL_ERROR == 3
        captured = capsys.readouterr()
        assert captured.out == ''
        assert captured.err == (f'trajga: internal error: {fast}: ZeroDivisionError: division '
                                f'by zero\n')


def test_a_closed_stdout_ends_quietly(tmp_path: Path) -> None:
    """``trajga plan ... | head``: the reader is gone before the plan is printed."""
    path = write_scenario(tmp_path)
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(
        filter(None, [str(REPO), os.environ.get('PYTHONPATH')]))}
    for extra in ([], ['--json']):
        process = subprocess.Popen([sys.executable, '-m', 'trajga_ros.cli.main', 'plan',
                                    str(path), *extra], stdout=subprocess.PIPE,
                                   stderr=subprocess.PIPE, env=env, cwd=tmp_path)
        process.stdout.close()  # before the plan is done: its output meets a closed pipe
        _, err = process.communicate(timeout=120)
        assert err == b''
        assert process.returncode == EXIT_BROKEN_PIPE
