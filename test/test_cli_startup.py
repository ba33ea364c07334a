"""Start-up of ``trajga plan``: what it loads before planning and what it says about it."""

from __future__ import annotations

import json
from pathlib import Path
import subprocess
import sys
from typing import Any, Callable

import pytest
from support.scenes import paper_one_obstacle_data
from trajga_ros.cli.main import main
from trajga_ros.planning import warm
import yaml

FAST = paper_one_obstacle_data('fast_one_obstacle', {'population_size': 24, 'generations': 20,
                                                     'seed': 1})


@pytest.fixture
def scenario(tmp_path: Path) -> Path:
    path = tmp_path / 'fast.yaml'
    path.write_text(yaml.safe_dump(FAST), encoding='utf-8')
    return path


def test_a_cold_cache_is_announced_on_stderr_before_the_plan(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
        scenario: Path) -> None:
    calls: list[str] = []

    def cold_warm_up(log: Callable[[str], None] | None = None) -> float:
        calls.append('warm_up')
        if log is not None:
            log("compiling the planner's kernels (once per machine) ...")
        return 0.0

    monkeypatch.setattr(warm, 'warm_up', cold_warm_up)
    assert main(['plan', str(scenario), '--json']) == 0
    captured = capsys.readouterr()
    assert calls == ['warm_up']
    assert captured.err == "trajga: compiling the planner's kernels (once per machine) ...\n"
    assert json.loads(captured.out)['outcome'] == 'succeeded'  # stdout stays one JSON object


def test_a_warm_cache_says_nothing(capsys: pytest.CaptureFixture[str],
                                   monkeypatch: pytest.MonkeyPatch, scenario: Path) -> None:
    def warm_cache(log: Any = None) -> float:
        return 0.01

    monkeypatch.setattr(warm, 'warm_up', warm_cache)
    assert main(['plan', str(scenario)]) == 0
    assert capsys.readouterr().err == ''


def test_bad_input_is_reported_before_any_kernel_is_loaded(
        capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
        tmp_path: Path) -> None:
    def must_not_run(log: Any = None) -> float:
        raise AssertionError('warm_up ran for a bad scenario')

    monkeypatch.setattr(warm, 'warm_up', must_not_run)
    assert main(['plan', str(tmp_path / 'missing.yaml')]) == 2
    assert capsys.readouterr().err.startswith('trajga: error: ')


def test_plan_does_not_import_the_plotting_or_toppra(scenario: Path) -> None:
    code = ('import sys; from trajga_ros.cli.main import main; status = main(["plan", '
            f'{str(scenario)!r}]); print(sorted(name for name in ("matplotlib", "toppra") '
            'if name in sys.modules), file=sys.stderr); sys.exit(status)')
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip().splitlines()[-1] == '[]'
