"""The independent chain checker: continuous, agrees with dense sampling, frames, self pairs."""

import json
from pathlib import Path

import numpy as np
import pytest
from trajga_ros.io.chain_scenario import load_any_scenario
from trajga_ros.robot.obstacles import Obstacles

from benchmarks.chain_check import check_path, Checker, load_model, TOLERANCE
from benchmarks.planar_chains import (
    chain_urdf,
    joint_positions,
    point_link_distance,
    solvable_scene,
    unsolvable_scene,
)

CONFIG = Path(__file__).resolve().parents[1] / 'config'
PANDA_BOX = CONFIG / 'scenarios' / 'arms' / 'panda' / 'box' / '0001.yaml'
UR5_TABLE = CONFIG / 'scenarios' / 'arms' / 'ur5' / 'table_pick' / '0001.yaml'


def _model(scenario):
    spec = scenario.robot
    return load_model(str(spec.urdf), None if spec.srdf is None else str(spec.srdf),
                      spec.joints, tuple(sorted(spec.fixed_joints.items())), spec.base_link)


def _planar(tmp_path, lengths=(0.6, 0.5, 0.4)):
    urdf = tmp_path / 'chain.urdf'
    urdf.write_text(chain_urdf('chain', lengths, np.array([[-3.0, 3.0]] * len(lengths))))
    joints = tuple(f'joint{i + 1}' for i in range(len(lengths)))
    return str(urdf), joints


def _points(points):
    points = np.asarray(points, float).reshape(-1, 2)
    return Obstacles(points=np.column_stack([points, np.zeros(len(points))]))


def test_a_sweep_between_two_free_samples_is_found(tmp_path):
    urdf, joints = _planar(tmp_path)
    obstacles = _points([[0.3, 0.0]])  # on link 1 when theta_1 = 0
    path = np.array([[-0.5, 0.0, 0.0], [0.5, 0.0, 0.0]])
    model = load_model(urdf, None, joints, (), 'base_link')
    checker = Checker(model, obstacles, 0.0)
    for q in path:  # both samples are free, by far
        assert checker.min_distance(q)[0] > 0.1
    verdict = check_path(urdf, None, joints, None, 'base_link', obstacles, path, 0.0)
    assert not verdict.ok
    assert verdict.pair == ('link1_0', 'point[0]')
    assert verdict.segment == 0 and 0.0 < verdict.s < 0.5
    assert verdict.distance <= TOLERANCE
    assert checker.min_distance(verdict.configuration)[0] <= TOLERANCE


def test_every_witness_of_a_free_family_scene_passes_and_blocked_ones_fail():
    for seed in range(4):
        scene = solvable_scene(seed, links=3 + seed % 3)
        assert scene.points.shape[0] > 0
        path = Path('/tmp') / f'{scene.name}.urdf'
        path.write_text(chain_urdf(scene.name, scene.lengths, scene.limits))
        joints = tuple(f'joint{i + 1}' for i in range(len(scene.lengths)))
        verdict = check_path(str(path), None, joints, None, 'base_link', _points(scene.points),
                             scene.witness, scene.clearance)
        assert verdict.ok, verdict.reason
        blocked = unsolvable_scene(seed, links=3)
        path.write_text(chain_urdf(blocked.name, blocked.lengths, blocked.limits))
        straight = np.stack([blocked.start, blocked.target])
        verdict = check_path(str(path), None, joints[:3], None, 'base_link',
                             _points(blocked.points), straight, blocked.clearance)
        assert not verdict.ok and verdict.pair[0] == 'link1_0'


def _agree(checker, qa, qb, samples=60):
    """Dense brute force on one segment against the checker's verdict."""
    verdict = checker.check(np.stack([qa, qb]))
    dense = [checker.min_margin(qa + s * (qb - qa)) for s in np.linspace(0, 1, samples)]
    first_bad = next((s for s, d in zip(np.linspace(0, 1, samples), dense)
                      if d <= TOLERANCE), None)
    if verdict.ok:
        assert first_bad is None
    else:
        assert first_bad is None or verdict.s <= first_bad + 1e-12
        assert checker.min_margin(verdict.configuration) <= TOLERANCE + 1e-9
    return verdict.ok, first_bad is None


def test_agrees_with_dense_sampling_on_random_planar_segments(tmp_path):
    urdf, joints = _planar(tmp_path)
    rng = np.random.default_rng(3)
    obstacles = _points(rng.uniform(-1.2, 1.2, (6, 2)))
    checker = Checker(load_model(urdf, None, joints, (), 'base_link'), obstacles, 0.02)
    outcomes = set()
    for _ in range(30):
        qa, qb = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
        qb = qa + 0.4 * (qb - qa)
        outcomes.add(_agree(checker, qa, qb))
    assert (True, True) in outcomes and (False, False) in outcomes


def test_planar_distance_matches_the_analytic_one(tmp_path):
    urdf, joints = _planar(tmp_path)
    rng = np.random.default_rng(5)
    points = rng.uniform(-1.2, 1.2, (5, 2))
    checker = Checker(load_model(urdf, None, joints, (), 'base_link'), _points(points), 0.0)
    for q in rng.uniform(-3, 3, (10, 3)):
        lengths = (0.6, 0.5, 0.4)
        capsule = point_link_distance(q, lengths, points).min()  # a cylinder is inside it
        exact = min(checker.distance((b, -1 - o), exact=True) for b in range(3)
                    for o in range(5) if checker.model.move(q) is None)
        assert exact >= capsule - 1e-9
        assert exact <= capsule + 0.005 + 1e-9  # the flat end is at most the radius away
        np.testing.assert_allclose(joint_positions(q, lengths)[-1, :2],
                                   _tip(checker.model, q)[:2], atol=1e-12)


def _tip(model, q):
    model.move(q)
    frame = model.model.getFrameId('tool0')
    import pinocchio as pin
    pin.updateFramePlacements(model.model, model.data)
    return model.data.oMf[frame].translation


def test_agrees_with_dense_sampling_on_panda_segments():
    scenario = load_any_scenario(PANDA_BOX)
    checker = Checker(_model(scenario), scenario.obstacles, 0.0)
    rng = np.random.default_rng(1)
    outcomes = set()
    for _ in range(6):
        low, high = checker.model.limits.T
        end = np.clip(scenario.start + rng.normal(0.0, 0.3, 7), low, high)
        outcomes.add(_agree(checker, scenario.start, end, samples=25))
    verdict = checker.check(np.stack([scenario.start, scenario.target_joints]))
    assert not verdict.ok  # the straight line of this problem hits the box
    assert outcomes


def test_known_free_path_passes_and_start_is_where_the_readme_says():
    scenario = load_any_scenario(PANDA_BOX)
    checker = Checker(_model(scenario), scenario.obstacles, 0.0)
    d, _ = checker.min_distance(scenario.start)
    assert 0.005 < d < 0.1
    wiggle = scenario.start + np.array([0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.05])
    verdict = checker.check(np.stack([scenario.start, wiggle, scenario.start]))
    assert verdict.ok, verdict.reason
    assert verdict.min_distance > 0.0  # the least exact distance computed (inf: none needed)


def test_panda_folding_onto_itself_is_a_self_collision():
    scenario = load_any_scenario(PANDA_BOX)
    checker = Checker(_model(scenario), Obstacles(), 0.0)
    folded = np.array([0.0, 0.0, 0.0, -3.0, 0.0, 0.5, 0.0])  # the wrist folded onto link 1
    start = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    verdict = checker.check(np.stack([start, folded]))
    assert not verdict.ok, verdict
    assert verdict.pair is not None and not verdict.pair[1].startswith(('box', 'point'))
    assert checker.min_distance(verdict.configuration)[0] <= TOLERANCE + 1e-9


def test_ur5_scene_in_offset_link_equals_the_same_scene_in_base_link():
    scenario = load_any_scenario(UR5_TABLE)
    spec = scenario.robot
    in_offset = load_model(str(spec.urdf), str(spec.srdf), spec.joints, (), 'offset_link')
    in_base = load_model(str(spec.urdf), str(spec.srdf), spec.joints, (), 'base_link')
    # offset_joint: xyz 0 0 0.9144, rpy 0 0 1.57 (base_link in offset_link)
    yaw = 1.57
    rotation = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0],
                         [0, 0, 1]])
    shift = np.array([0.0, 0.0, 0.9144])
    o = scenario.obstacles
    moved = Obstacles(box_centers=(o.box_centers - shift) @ rotation,
                      box_half_sizes=o.box_half_sizes,
                      box_rotations=np.einsum('ji,bjk->bik', rotation, o.box_rotations),
                      cylinder_centers=(o.cylinder_centers - shift) @ rotation,
                      cylinder_radii=o.cylinder_radii,
                      cylinder_half_lengths=o.cylinder_half_lengths,
                      cylinder_rotations=np.einsum('ji,bjk->bik', rotation,
                                                   o.cylinder_rotations))
    a = _obstacle_distance(Checker(in_offset, o, 0.0), scenario.target_joints)
    b = _obstacle_distance(Checker(in_base, moved, 0.0), scenario.target_joints)
    assert a == pytest.approx(b, abs=1e-9)
    assert 0.0 < a < 0.02  # the README: UR5 goals a few mm from the obstacles
    wrong = _obstacle_distance(Checker(in_base, o, 0.0), scenario.target_joints)  # frame!
    assert abs(wrong - a) > 1e-3


def _obstacle_distance(checker, q):
    checker.model.move(q)
    return min(checker.distance(p, exact=True) for p in checker.pairs if p[1] < 0)


def test_a_path_outside_the_limits_or_enclosing_an_obstacle_fails(tmp_path):
    urdf, joints = _planar(tmp_path)
    model = load_model(urdf, None, joints, (), 'base_link')
    verdict = Checker(model, Obstacles(), 0.0).check(np.array([[0, 0, 0], [3.5, 0, 0.0]]))
    assert not verdict.ok and 'limits' in verdict.reason
    scenario = load_any_scenario(PANDA_BOX)
    panda = _model(scenario)
    panda.move(scenario.start)
    inside = panda.data.oMi[panda.bodies[4].joint].act(panda.bodies[4].sphere_center)
    checker = Checker(panda, Obstacles(points=inside[None]), 0.0)
    assert checker.min_distance(scenario.start)[0] > 0.0  # the mesh is a surface to coal
    verdict = checker.check(np.stack([scenario.start, scenario.start]))
    assert not verdict.ok and verdict.pair == ('panda_link4_0', 'point[0]')


def test_command_line_reads_a_plan_and_says_where_it_fails(tmp_path, capsys):
    from benchmarks.chain_check_cli import main
    scenario = load_any_scenario(PANDA_BOX)
    plan = tmp_path / 'plan.json'
    plan.write_text(json.dumps({'joint_path': [scenario.start.tolist(),
                                               scenario.target_joints.tolist()]}))
    assert main([str(PANDA_BOX), str(plan)]) == 1
    assert 'FAILED at segment 0' in capsys.readouterr().out
    plan.write_text(json.dumps({'joint_path': [scenario.start.tolist()] * 2}))
    assert main([str(PANDA_BOX), str(plan)]) == 0
    plan.write_text('{"joint_path": []}')
    assert main([str(PANDA_BOX), str(plan)]) == 2
