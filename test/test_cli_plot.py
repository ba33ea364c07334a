"""Tests of ``trajga plot``: the files it writes, its output and its exit statuses."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path
import subprocess
import sys

import pytest
from support.figures import expected_size, png_size
from trajga_ros.cli.main import main
import yaml

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / 'config' / 'scenarios'
PAPER_CASES = ('paper_one_obstacle_neg', 'paper_four_obstacles', 'paper_near_start')
FEASIBLE_KINDS = ('world', 'joint_space', 'trajectory', 'convergence')
INFEASIBLE_KINDS = ('world', 'joint_space', 'convergence')


def one_line_error(captured: pytest.CaptureResult[str]) -> str:
    assert captured.out == ''
    assert captured.err.startswith('trajga: error: ') and captured.err.count('\n') == 1
    return captured.err


@pytest.fixture(scope='module')
def plotted(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[int, Path, str]]:
    """Plot every paper case once (default preset, seed 0): exit status, directory, stdout."""
    pytest.importorskip('matplotlib')
    runs = {}
    for case in (*PAPER_CASES, 'paper_near_start_strict'):
        directory = tmp_path_factory.mktemp(case) / 'figures'  # created by the command
        out, err = io.StringIO(), io.StringIO()
        # capsys is per test, this fixture per module.
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = main(['plot', str(SCENARIOS / f'{case}.yaml'), '--seed', '0', '-o',
                           str(directory)])
        assert err.getvalue() == ''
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
    assert out.splitlines()[0].startswith('paper_near_start_strict: no_valid_path (preset '
                                          'default, seed 0), no collision-free path')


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
        assert main(['plot', str(tmp_path / name), '-o', str(out)]) == 2, name
        assert reason in one_line_error(capsys.readouterr())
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
    assert main(['plot', str(fast), '-o', str(blocker / 'figures')]) == 2
    assert one_line_error(capsys.readouterr()).startswith(
        'trajga: error: cannot write the figures to ')


@pytest.mark.parametrize('argv', [['x.yaml'], ['x.yaml', '-o', 'd', '--preset', 'fastest'],
                                  ['x.yaml', '-o', 'd', '--seed', '-1']],
                         ids=['no_directory', 'unknown_preset', 'negative_seed'])
def test_usage_errors_exit_2(capsys: pytest.CaptureFixture[str], argv: list[str]) -> None:
    assert main(['plot', *argv]) == 2
    one_line_error(capsys.readouterr())


def test_plot_without_matplotlib_fails_clearly(tmp_path: Path) -> None:
    # A fresh interpreter in which matplotlib cannot be imported at all.
    out = tmp_path / 'figures'
    code = ("import sys; sys.modules['matplotlib'] = None; "
            'from trajga_ros.cli.main import main; '
            f"sys.exit(main(['plot', {str(SCENARIOS / 'paper_one_obstacle_neg.yaml')!r}, "
            f"'-o', {str(out)!r}]))")
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=60, check=False)
    assert done.returncode == 2, done.stderr
    assert done.stdout == ''
    assert done.stderr.startswith('trajga: error: plotting needs matplotlib')
    assert done.stderr.count('\n') == 1
    assert not out.exists()
