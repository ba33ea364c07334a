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
          CONFIG / 'arms' / 'ur5' / 'table_pick' / '0001.yaml',
          CONFIG / 'planar_chains' / 'example_planar4_004.yaml']
#: Every shipped MotionBenchMaker problem (their ends sit 2-30 mm from the obstacles).
ARMS = sorted((CONFIG / 'arms').glob('*/*/*.yaml'))
#: An end farther than this (m) from collision, by the exact mesh distance, is accepted.
ACCEPTED = 0.001


_ROBOTS: dict = {}


def _robot(scenario):
    """Load a scenario's robot once per robot description (the shipped scenes share two)."""
    spec = scenario.robot
    key = (str(spec.urdf), str(spec.srdf), spec.base_link, spec.tip_link, tuple(spec.joints),
           tuple(sorted(spec.fixed_joints.items())))
    if key not in _ROBOTS:
        _ROBOTS[key] = load_robot(scenario)
    return _ROBOTS[key]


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


@pytest.mark.parametrize('path', ARMS, ids=lambda p: '-'.join(p.parts[-3:]))
def test_ends_clear_of_the_meshes_are_accepted(path):
    """The model accepts every end the meshes keep over a millimetre clear, never one closer."""
    scenario = load_any_scenario(path)
    spec = scenario.robot
    robot = _robot(scenario)
    model = load_model(str(spec.urdf), None if spec.srdf is None else str(spec.srdf),
                       tuple(robot.joint_names), tuple(sorted(spec.fixed_joints.items())),
                       spec.base_link)
    checker = Checker(model, scenario.obstacles, 0.0)
    for q in (scenario.start, scenario.target_joints):
        exact = checker.min_distance(q)[0]
        fine = float(robot.clearance(q, scenario.obstacles))
        assert fine <= exact + 1e-6
        if exact > ACCEPTED:
            assert fine >= scenario.clearance, (exact, fine, robot.colliding_pairs(
                q, scenario.obstacles, scenario.clearance))


@pytest.mark.parametrize('path', SCENES[:3], ids=lambda p: p.stem)
def test_two_coverings_give_the_larger_lower_bound(path):
    scenario, robot, checker = _both(path)
    assert robot.coarse is not None
    assert np.all(robot.spheres.bounds <= 0.01) and np.all(robot.coarse.bounds >= 0.0)
    assert np.mean(robot.spheres.bounds) < np.mean(robot.coarse.bounds)
    rng = np.random.default_rng(3)
    q = _near(scenario, robot, rng, 60, 0.2)
    both = robot.clearance(q, scenario.obstacles)
    coarse = robot._clearance(q, scenario.obstacles, np.inf, True)
    fine = robot._clearance(q, scenario.obstacles, np.inf, False)
    # the larger of two lower bounds; the fine one exact below the band (its cutoff there)
    assert np.all(both >= coarse - 1e-12) and np.all(both <= np.maximum(coarse, fine) + 1e-12)
    below = (coarse < robot.fine_band) & (fine < robot.fine_band)
    assert below.any()
    assert np.allclose(both[below], np.maximum(coarse, fine)[below], atol=1e-12)
    exact = np.array([checker.min_distance(c)[0] for c in q])
    free = exact > 0.0
    assert np.all(both[free] <= exact[free] + 1e-6)


def test_two_level_compiled_matches_numpy():
    from trajga_ros.robot.chain.robot import ChainRobot
    scenario, robot, _ = _both(SCENES[0])
    reference = ChainRobot(robot.model, robot.spheres, compiled=False, coarse=robot.coarse)
    rng = np.random.default_rng(4)
    q = _near(scenario, robot, rng, 4, 0.1)
    assert np.allclose(reference.clearance(q, scenario.obstacles),
                       robot.clearance(q, scenario.obstacles), atol=1e-12)
    segments = np.stack([q[:2], q[2:]], axis=1)
    numpy_verdict = reference.certify(segments, scenario.obstacles, 0.0, max_depth=4)
    compiled_verdict = robot.certify(segments, scenario.obstacles, 0.0, max_depth=4)
    # the compiled kernels' pruning certifies only what the reference certifies
    assert not np.any(compiled_verdict & ~numpy_verdict)
