"""trajga itself as a peer: :func:`trajga_ros.planning.plan` under a preset."""

from __future__ import annotations

from trajga_ros.ga import PRESETS
from trajga_ros.planning import plan

from benchmarks.model import Task
from benchmarks.peers.common import Attempt


def run_trajga(task: Task, seed: int, preset: str) -> list[Attempt]:
    """Plan with :func:`trajga_ros.planning.plan` and a preset (overrides on top)."""
    config = PRESETS[preset].with_overrides(**task.ga_overrides, seed=seed)
    result = plan(task.problem, config)
    return [Attempt(
        f'trajga {preset}', result.feasible, result.joint_path if result.feasible else None,
        result.plan_time_s, True,
        result.trajectory.duration if result.trajectory is not None else None,
        result.outcome.value,
        {'generations': result.generations, 'evaluations': result.evaluations,
         'unique_evaluations': result.unique_evaluations})]
