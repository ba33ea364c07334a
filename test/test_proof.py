"""
The proof that no path exists (planning/proof.py): it must never claim one where a path exists.

Soundness is tested against paths that exist by construction (support.scenes' known paths) and
against the certified grid on random scenes (a certified path is a path: a proof there would be
false); strength on scenes unsolvable by construction (link 1 must sweep a wall of points, the
paper's strict case, where a clearance-0 obstacle is a curve that blocks no cell).
"""

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from support.scenes import known_path_problem
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario
from trajga_ros.planning import cspace
from trajga_ros.planning.proof import prove_no_path
from trajga_ros.robot.two_link.collision import in_collision, Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm


def _ends(problem):
    arm = problem.arm
    return arm.inverse(problem.start)[None], arm.inverse(problem.target)[None]


@pytest.mark.parametrize('cell_deg', [4.0, 2.0, 1.0])
def test_the_strict_near_start_case_is_proven_at_any_resolution(cell_deg):
    """A clearance-0 point: a curve from joint 1's limit to theta2 = 0 that shuts the start in."""
    problem = load_scenario(config_path('scenarios', 'paper_near_start_strict.yaml')).problem
    proof = prove_no_path(problem.arm, problem.scene, *_ends(problem), math.radians(cell_deg))
    assert proof.proven and proof.blocked == 0      # no cell is blocked: the sides decide


@pytest.mark.parametrize('name', ['paper_one_obstacle_neg', 'paper_four_obstacles',
                                  'paper_near_start'])
def test_the_solvable_paper_cases_are_never_proven(name):
    problem = load_scenario(config_path('scenarios', f'{name}.yaml')).problem
    for cell_deg in (4.0, 1.0):
        assert not prove_no_path(problem.arm, problem.scene, *_ends(problem),
                                 math.radians(cell_deg)).proven


@settings(max_examples=20, deadline=None, derandomize=True, database=None)
@given(seed=st.integers(0, 2**31 - 1), count=st.integers(1, 12),
       clearance=st.sampled_from([0.0, 0.02, 0.1]), cell_deg=st.sampled_from([1.0, 2.0, 5.0]))
def test_a_scene_with_a_known_path_is_never_proven(seed, count, clearance, cell_deg):
    problem, _ = known_path_problem(seed, count, clearance, 2)
    assert not prove_no_path(problem.arm, problem.scene, *_ends(problem),
                             math.radians(cell_deg)).proven


def test_a_proof_never_contradicts_a_certified_path():
    """Random arms, limits, obstacles and clearances: proven means the grid finds nothing."""
    rng = np.random.default_rng(5)
    proven = solved = 0
    while proven + solved < 40:
        lengths = rng.uniform(0.3, 1.2, 2)
        limits = np.array([[rng.uniform(-3, 0), rng.uniform(0.5, 3.5)],
                           [rng.uniform(-3, 0), rng.uniform(0.5, 3.0)]])
        arm = TwoLinkArm(lengths, limits)
        count = int(rng.integers(1, 30))
        radii, angles = rng.uniform(0.05, lengths.sum(), count), rng.uniform(-np.pi, np.pi, count)
        clearance = float(rng.choice([0.0, 0.01, 0.05]))
        scene = Scene(np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1),
                      clearance)
        ends = rng.uniform(limits[:, 0], limits[:, 1], (2, 2))
        if np.any(in_collision(ends, lengths, Scene(scene.obstacles, clearance + 1e-3))):
            continue
        proof = prove_no_path(arm, scene, ends[:1], ends[1:], math.radians(2.0))
        found = cspace.search(arm, scene, [0.5, 0.5], ends[:1], ends[1:], math.radians(0.5))
        assert not (proof.proven and found.found)
        proven += proof.proven
        solved += found.found
    assert proven >= 8 and solved >= 8              # both kinds were tried


@pytest.mark.parametrize('clearance, spacing', [(0.0, 0.05), (0.02, 0.03)])
def test_a_wall_link_1_must_sweep_is_proven(clearance, spacing):
    """Points along a ray from the base at 90 deg: joint 1 must pass it from 30 to 150 deg."""
    arm = TwoLinkArm()
    radii = np.arange(0.05, 2.0, spacing)
    scene = Scene(np.stack([0.0 * radii, radii], axis=1), clearance)
    starts, targets = np.radians([[30.0, 60.0]]), np.radians([[150.0, 60.0]])
    proof = prove_no_path(arm, scene, starts, targets, math.radians(3.0))
    assert proof.proven


def test_a_request_to_stop_abandons_the_proof():
    problem = load_scenario(config_path('scenarios', 'paper_near_start_strict.yaml')).problem
    assert prove_no_path(problem.arm, problem.scene, *_ends(problem), math.radians(2.0),
                         should_stop=lambda: True) is None
