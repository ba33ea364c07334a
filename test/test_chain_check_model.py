"""The planner's robot model held against the independent checker: never optimistic, tight."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from trajga_ros.cli.plan_chain import load_robot
from trajga_ros.io.chain_scenario import load_any_scenario

from benchmarks.chain_check import Checker, load_model

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'scenarios'
SCENES = [CONFIG / 'arms' / 'panda' / 'box' / '0001.yaml',
          CONFIG / 'arms' / 'panda' / 'bookshelf_small' / '0001.yaml',
          CONFIG / 'planar_chains' / 'example_planar4_004.yaml']


def _both(path: Path):
    scenario = load_any_scenario(path)
    robot = load_robot(scenario)
    spec = scenario.robot
    model = load_model(str(spec.urdf), None if spec.srdf is None else str(spec.srdf),
                       tuple(robot.joint_names), tuple(sorted(spec.fixed_joints.items())),
                       spec.base_link)
    return scenario, robot, Checker(model, scenario.obstacles, 0.0)


def _near(scenario, robot, rng, count, spread):
    """Draw configurations around the start and the target (where the scenes are tight)."""
    ends = np.stack([scenario.start, scenario.target_joints])
    q = ends[rng.integers(2, size=count)] + rng.normal(0.0, spread, (count, robot.dof))
    low, high = robot.joint_limits.T
    return np.clip(q, low, high)


@pytest.mark.parametrize('path', SCENES, ids=lambda p: p.stem)
def test_clearance_is_a_lower_bound_of_the_exact_distance(path):
    scenario, robot, checker = _both(path)
    rng = np.random.default_rng(7)
    q = _near(scenario, robot, rng, 40, 0.3)
    model_clearance = robot.clearance(q, scenario.obstacles)
    exact = np.array([checker.min_distance(c)[0] for c in q])
    free = exact > 0.0  # penetration depths are not comparable: there both must say collision
    assert np.all(model_clearance[~free] <= 0.0)
    assert np.all(model_clearance[free] <= exact[free] + 1e-6), \
        np.max(model_clearance[free] - exact[free])
    bounds = robot.covering_bounds()
    # tight as stated: at most two coverings' bounds below the exact distance where free
    assert np.all(exact[free] - model_clearance[free] <= 2 * max(bounds.values()) + 1e-6)


@pytest.mark.parametrize('path', SCENES, ids=lambda p: p.stem)
def test_a_segment_the_model_certifies_passes_the_checker(path):
    scenario, robot, checker = _both(path)
    rng = np.random.default_rng(11)
    starts = _near(scenario, robot, rng, 16, 0.1)
    ends = np.clip(starts + rng.normal(0.0, 0.25, starts.shape), *robot.joint_limits.T)
    certified = [bool(robot.certify(np.stack([a, b]), scenario.obstacles,
                                    scenario.clearance)[0]) for a, b in zip(starts, ends)]
    checked = 0
    for a, b, ok in zip(starts, ends, certified):
        if ok:
            checked += 1
            verdict = Checker(checker.model, scenario.obstacles, scenario.clearance).check(
                np.stack([a, b]))
            assert verdict.ok, verdict.reason
    assert checked >= 1
