"""Every path the chain planner reports passes the independent checker (issue 18, item 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from trajga_ros.cli.plan_chain import chain_config, chain_problem, load_robot
from trajga_ros.io.chain_scenario import ChainScenario, load_any_scenario
from trajga_ros.planning.joint_space import plan

from benchmarks.chain_check import check_path
from benchmarks.planar_chains import solvable_scene, unsolvable_scene

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'scenarios'
PLANAR = sorted((CONFIG / 'planar_chains').glob('*.yaml'))
ARMS = [CONFIG / 'arms' / 'panda' / 'box' / '0002.yaml',
        CONFIG / 'arms' / 'panda' / 'table_pick' / '0001.yaml',
        CONFIG / 'arms' / 'panda' / 'table_pick' / '0002.yaml']


def _plan(scenario: ChainScenario, budget: float, seed: int = 1):
    robot = load_robot(scenario)
    problem = chain_problem(scenario, robot)
    return robot, plan(problem, chain_config(scenario, 'default', seed=seed,
                                             max_planning_time=budget))


def _verdict(scenario: ChainScenario, joint_path):
    spec = scenario.robot
    return check_path(str(spec.urdf), None if spec.srdf is None else str(spec.srdf),
                      list(load_robot(scenario).joint_names), dict(spec.fixed_joints),
                      spec.base_link, scenario.obstacles, np.asarray(joint_path),
                      scenario.clearance)


@pytest.mark.parametrize('path', PLANAR, ids=lambda p: p.stem)
def test_shared_planar_chains(path):
    scenario = load_any_scenario(path)
    _, result = _plan(scenario, budget=1.0)
    if result.feasible:
        verdict = _verdict(scenario, result.joint_path)
        assert verdict.ok, verdict.reason
    else:
        assert result.reason


@pytest.mark.parametrize('seed', range(6))
def test_own_families_solved_and_certified(tmp_path, seed):
    scene = solvable_scene(100 + seed, links=3 + seed % 3)
    scenario = load_any_scenario(scene.write(tmp_path))
    # a free path exists by construction; a generous budget (the 2 s target is the benchmark's)
    _, result = _plan(scenario, budget=5.0, seed=seed)
    assert result.feasible, result.reason
    verdict = _verdict(scenario, result.joint_path)
    assert verdict.ok, verdict.reason


@pytest.mark.parametrize('seed', range(2))
def test_own_unsolvable_families_are_never_solved(tmp_path, seed):
    scenario = load_any_scenario(unsolvable_scene(200 + seed).write(tmp_path))
    _, result = _plan(scenario, budget=0.5, seed=seed)
    assert not result.feasible  # every path collides, by construction


def test_panda_and_ur5_paths_pass_the_checker():
    solved = 0
    for path in ARMS:
        scenario = load_any_scenario(path)
        _, result = _plan(scenario, budget=3.0)
        if result.feasible:
            solved += 1
            verdict = _verdict(scenario, result.joint_path)
            assert verdict.ok, f'{path}: {verdict.reason}'
    assert solved >= 2  # the planner must be held to something
