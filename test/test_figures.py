"""Tests of the paper's figures and of ``trajga plot``: files, sizes, exit statuses, geometry."""

from __future__ import annotations

import argparse
import contextlib
import io
import math
from pathlib import Path
import struct
import subprocess
import sys

import numpy as np
import pytest
from trajga_ros.core.collision import Scene
from trajga_ros.core.kinematics import TwoLinkArm
from trajga_ros.ga import GAConfig, PRESETS
from trajga_ros.io.scenario import load_scenario
from trajga_ros.planning import plan
from trajga_ros.viz import figures
from trajga_ros.viz.plan_plot import PlottingUnavailable
import yaml

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / 'config' / 'scenarios'
PAPER_CASES = ('paper_one_obstacle_neg', 'paper_four_obstacles', 'paper_near_start')
FEASIBLE_KINDS = ('world', 'joint_space', 'trajectory', 'convergence')
INFEASIBLE_KINDS = ('world', 'joint_space', 'convergence')
MATPLOTLIB_MODULES = ('matplotlib', 'matplotlib.backends.backend_agg', 'matplotlib.figure',
                      'matplotlib.patches')


def png_size(path: Path) -> tuple[int, int]:
    """Read a PNG's (width, height) from its IHDR chunk, without matplotlib."""
    header = path.read_bytes()[:24]
    assert header[:8] == b'\x89PNG\r\n\x1a\n', f'{path} is not a PNG'
    return struct.unpack('>II', header[16:24])


def expected_size(kind: str) -> tuple[int, int]:
    width, height = figures.FIGURE_SIZES[kind]
    return round(width * figures.DPI), round(height * figures.DPI)


def parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='trajga')
    figures.add_plot_command(parser.add_subparsers())
    return parser.parse_args(['plot', *argv])


@pytest.fixture(scope='module')
def plotted(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[int, Path, str]]:
    """Plot every paper case once (default preset, seed 0): exit status, directory, stdout."""
    pytest.importorskip('matplotlib')
    runs = {}
    for case in (*PAPER_CASES, 'paper_near_start_strict'):
        directory = tmp_path_factory.mktemp(case) / 'figures'  # created by the command
        args = parse([str(SCENARIOS / f'{case}.yaml'), '--seed', '0', '-o', str(directory)])
        out = io.StringIO()
        with contextlib.redirect_stdout(out):  # capsys is per test, this fixture per module
            status = figures.plot_command(args)
        runs[case] = (status, directory, out.getvalue())
    return runs


@pytest.mark.parametrize('case', PAPER_CASES)
def test_plot_writes_every_figure_of_a_paper_case(plotted: dict, case: str) -> None:
    status, directory, out = plotted[case]
    assert status == 0
    assert sorted(p.name for p in directory.iterdir()) == sorted(
        f'{case}_{kind}.png' for kind in FEASIBLE_KINDS)
    for kind in FEASIBLE_KINDS:
        path = directory / f'{case}_{kind}.png'
        assert path.stat().st_size > 10_000, f'{path.name} looks empty'
        assert png_size(path) == expected_size(kind), path.name
        assert f'wrote {path}' in out
    assert out.startswith(f'{case}: succeeded (preset default, seed 0), T = ')


def test_plot_of_an_infeasible_case_writes_all_but_the_trajectory(plotted: dict) -> None:
    status, directory, out = plotted['paper_near_start_strict']
    assert status == 1
    names = sorted(p.name for p in directory.iterdir())
    assert names == sorted(f'paper_near_start_strict_{kind}.png' for kind in INFEASIBLE_KINDS)
    for kind in INFEASIBLE_KINDS:
        path = directory / f'paper_near_start_strict_{kind}.png'
        assert png_size(path) == expected_size(kind)
    assert 'no_valid_path' in out.splitlines()[0]


def test_plot_shows_the_same_plan_as_trajga_plan() -> None:
    scenario = load_scenario(SCENARIOS / 'paper_four_obstacles.yaml')
    config = scenario.ga_config('default', seed=3)
    plain = plan(scenario.problem, config)
    generations = figures.snapshot_generations(config)
    recorded = plan(scenario.problem, config, snapshot_generations=generations)
    assert recorded.cost == plain.cost
    np.testing.assert_array_equal(recorded.joint_path, plain.joint_path)
    assert set(recorded.snapshots) <= set(generations)
    assert 5 in recorded.snapshots


def test_snapshot_generations_are_the_papers_clipped_to_the_run() -> None:
    assert figures.snapshot_generations(PRESETS['paper']) == (1, 5, 100, 500)
    assert figures.snapshot_generations(PRESETS['default']) == (1, 5, 100)
    assert figures.snapshot_generations(GAConfig(generations=20)) == (1, 5, 20)
    assert figures.snapshot_generations(GAConfig(generations=1)) == (1,)


def test_bad_input_exits_2_with_one_line_and_writes_nothing(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    pytest.importorskip('matplotlib')
    unreachable = yaml.safe_load((SCENARIOS / 'paper_one_obstacle_neg.yaml').read_text())
    unreachable['target'] = [3.0, 0.0]
    (tmp_path / 'unreachable.yaml').write_text(yaml.safe_dump(unreachable))
    expected = {'missing.yaml': 'cannot read the scenario file',
                'unreachable.yaml': 'goal_unreachable'}
    for name, reason in expected.items():
        out = tmp_path / f'out_{name}'
        assert figures.plot_command(parse([str(tmp_path / name), '-o', str(out)])) == 2, name
        captured = capsys.readouterr()
        assert captured.out == ''
        assert captured.err.startswith('trajga: error: ') and captured.err.count('\n') == 1
        assert reason in captured.err
        assert not out.exists()


def test_an_unwritable_directory_exits_2(capsys: pytest.CaptureFixture[str],
                                         tmp_path: Path) -> None:
    pytest.importorskip('matplotlib')
    blocker = tmp_path / 'file'
    blocker.write_text('not a directory')
    fast = tmp_path / 'fast.yaml'
    data = yaml.safe_load((SCENARIOS / 'paper_one_obstacle_neg.yaml').read_text())
    data['ga'] = {'population_size': 12, 'generations': 6}
    fast.write_text(yaml.safe_dump(data))
    assert figures.plot_command(parse([str(fast), '-o', str(blocker / 'figures')])) == 2
    assert capsys.readouterr().err.startswith('trajga: error: cannot write the figures to ')


def test_usage_errors_exit_2() -> None:
    for argv in (['x.yaml'], ['x.yaml', '-o', 'd', '--preset', 'fastest'],
                 ['x.yaml', '-o', 'd', '--seed', '-1']):
        with pytest.raises(SystemExit) as raised:
            parse(argv)
        assert raised.value.code == 2


def test_plot_without_matplotlib_fails_clearly(tmp_path: Path) -> None:
    # A fresh interpreter in which matplotlib cannot be imported at all.
    out = tmp_path / 'figures'
    code = ("import sys; sys.modules['matplotlib'] = None; "
            'from trajga_ros.viz.figures import main; '
            f'sys.exit(main([{str(SCENARIOS / "paper_one_obstacle_neg.yaml")!r}, '
            f"'-o', {str(out)!r}]))")
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=60, check=False)
    assert done.returncode == 2, done.stderr
    assert done.stdout == ''
    assert done.stderr.startswith('trajga: error: plotting needs matplotlib')
    assert done.stderr.count('\n') == 1
    assert not out.exists()


def test_drawing_without_matplotlib_raises(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in MATPLOTLIB_MODULES:
        monkeypatch.setitem(sys.modules, name, None)
    scenario = load_scenario(SCENARIOS / 'paper_one_obstacle_neg.yaml')
    result = plan(scenario.problem, scenario.ga_config('default', seed=0, generations=2))
    with pytest.raises(PlottingUnavailable, match='pip install matplotlib'):
        figures.world_figure(scenario, result)


def test_occupancy_holds_every_obstacle_configuration_and_little_else() -> None:
    arm = TwoLinkArm()
    obstacle = np.array([-0.2, 1.5])
    theta1, theta2, occupied = figures.joint_space_occupancy(arm, Scene(obstacle[None, :]))
    assert occupied.shape == (1, len(theta2), len(theta1))
    assert math.isclose(np.degrees(theta1[1] - theta1[0]), 0.5)

    def cell(q: np.ndarray) -> tuple[int, int]:
        return int(np.argmin(np.abs(theta2 - q[1]))), int(np.argmin(np.abs(theta1 - q[0])))

    # Configurations that touch the obstacle: the tip on it, and link 2 through it.
    touching = [arm.inverse(obstacle)]
    for t1 in np.radians(np.arange(60.0, 100.0, 5.0)):
        elbow = arm.link_lengths[0] * np.array([np.cos(t1), np.sin(t1)])
        d = obstacle - elbow
        if np.hypot(*d) <= arm.link_lengths[1]:
            touching.append(np.array([t1, np.arctan2(d[1], d[0]) - t1]))
    assert len(touching) > 3
    for q in touching:
        assert occupied[(0, *cell(q))], np.degrees(q)
    assert not occupied[(0, *cell(arm.inverse(np.array([1.7, 0.8]))))]
    # A clearance-0 point is a curve in joint space (eq. 1): a thin band of cells.
    assert occupied.mean() < 0.02
    widened = figures.joint_space_occupancy(arm, Scene(obstacle[None, :], clearance=0.2))[2]
    assert widened.mean() > 5 * occupied.mean()
    assert np.all(widened >= occupied)


def test_first_violation_finds_the_colliding_step() -> None:
    arm = TwoLinkArm(joint_limits=np.array([[-math.pi, math.pi], [0.0, math.pi]]))
    scene = Scene(np.array([[0.0, 1.5]]))
    # An arc at radius 1.5 from (1.5, 0) to (-1.5, 0) runs through the obstacle at 90 deg.
    angles = np.radians(np.linspace(0.0, 180.0, 37))
    path = 1.5 * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    step, q, what = figures.first_violation(arm, scene, path)
    assert 'collides' in what
    assert 16 <= step <= 18
    np.testing.assert_allclose(arm.forward(q), path[step], atol=1e-9)
    assert figures.first_violation(arm, Scene(np.zeros((0, 2))), path) is None
    outside = np.vstack([path[:5], [[3.0, 0.0]]])
    assert figures.first_violation(arm, scene, outside)[2] == 'unreachable'
