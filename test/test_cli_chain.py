"""``trajga plan`` and ``trajga plot`` on chain scenarios: JSON, exit statuses, the checker."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from trajga_ros.cli.main import main
from trajga_ros.io.chain_scenario import load_any_scenario
import yaml

from benchmarks.chain_check import check_path
from benchmarks.planar_chains import solvable_scene, unsolvable_scene

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'scenarios'
CHAIN_KEYS = {'feasible', 'reason', 'cost', 'cost_deg', 'joint_names', 'joint_path', 'ee_path',
              'interior_points', 'trajectory', 'generations', 'evaluations', 'plan_time_s',
              'seed', 'outcome', 'outcome_name', 'base_link', 'tip_link', 'weights'}


@pytest.fixture(scope='module')
def small(tmp_path_factory):
    """Write a solvable 3-link scene once: return its folder, scene and scenario data."""
    folder = tmp_path_factory.mktemp('small')
    scene = solvable_scene(1, links=3)
    scene.write(folder)
    return folder, scene, scene.scenario(f'robots/{scene.name}.urdf')


def _plan_json(capsys, *args):
    status = main(['plan', *map(str, args), '--json'])
    captured = capsys.readouterr()
    return status, captured


def _certified(scenario_file: Path, joint_path) -> bool:
    scenario = load_any_scenario(scenario_file)
    spec = scenario.robot
    verdict = check_path(str(spec.urdf), None if spec.srdf is None else str(spec.srdf),
                         list(spec.joints), dict(spec.fixed_joints), spec.base_link,
                         scenario.obstacles, np.asarray(joint_path), scenario.clearance)
    return verdict.ok


def test_plan_json_of_a_planar_chain_and_the_checker_agrees(tmp_path, capsys):
    path = solvable_scene(11, links=4).write(tmp_path)
    status, captured = _plan_json(capsys, path, '--seed', 3)
    data = json.loads(captured.out)
    assert CHAIN_KEYS <= set(data)
    assert status == 0 and data['feasible'] and data['outcome_name'] == 'SUCCEEDED'
    assert data['joint_names'] == ['joint1', 'joint2', 'joint3', 'joint4']
    q = np.array(data['joint_path'])
    assert q.shape[1] == 4 and np.array(data['ee_path']).shape == (len(q), 3)
    scenario = load_any_scenario(path)
    np.testing.assert_allclose(q[0], scenario.start, atol=1e-9)
    np.testing.assert_allclose(q[-1], scenario.target_joints, atol=1e-6)
    assert data['cost'] == pytest.approx(np.sum(np.abs(np.diff(q, axis=0))), rel=1e-9)
    point = data['trajectory'][-1]
    assert set(point) == {'t', 'positions', 'velocities', 'accelerations'}
    assert len(point['positions']) == 4 and data['seed'] == 3
    assert _certified(path, q)


def test_an_unsolvable_scene_exits_1(tmp_path, capsys):
    path = unsolvable_scene(2).write(tmp_path)
    status, captured = _plan_json(capsys, path, '--seed', 1, '--max-planning-time', 0.5)
    data = json.loads(captured.out)
    assert status == 1 and not data['feasible'] and data['reason']
    assert data['joint_path'] == []


@pytest.mark.parametrize('change, key', [
    ({'clearance': -1.0}, 'clearance'),
    ({'robot': {'urdf': 'missing.urdf', 'base_link': 'base_link', 'tip_link': 'tool0'}},
     'robot.urdf'),
    ({'start': {'joints': [0.0, 0.0]}}, 'start.joints'),
    ({'obstacles': {'boxes': [{'center': [0, 0, 0], 'size': [1, 1, float('nan')]}]}},
     'obstacles.boxes[0].size[2]'),
])
def test_bad_input_is_one_line_on_stderr_naming_the_key(small, capsys, change, key):
    folder, _, data = small
    data = {**data, **change}
    path = folder / 'bad.yaml'
    path.write_text(yaml.safe_dump(data))
    status, captured = _plan_json(capsys, path)
    assert status == 2 and captured.out == ''
    assert len(captured.err.strip().splitlines()) == 1 and key in captured.err


def test_a_start_in_collision_is_refused_naming_what_collides(small, capsys):
    folder, scene, data = small
    data = yaml.safe_load(yaml.safe_dump(data))
    c, s = float(np.cos(scene.start[0])), float(np.sin(scene.start[0]))
    data['obstacles']['points'].append([0.1 * c, 0.1 * s])  # on link 1 at the start
    path = folder / 'hit.yaml'
    path.write_text(yaml.safe_dump(data))
    status, captured = _plan_json(capsys, path)
    assert status == 2 and captured.out == ''
    assert 'start' in captured.err.lower() and 'link1' in captured.err


def test_a_robot_the_loader_refuses_says_why(small, capsys):
    folder, _, data = small
    data = yaml.safe_load(yaml.safe_dump(data))
    data['robot']['tip_link'] = 'no_such_link'
    path = folder / 'tip.yaml'
    path.write_text(yaml.safe_dump(data))
    status, captured = _plan_json(capsys, path)
    assert status == 2 and 'no_such_link' in captured.err


def test_plot_options_write_pictures(small, tmp_path, capsys):
    folder, scene, _ = small
    path = folder / f'{scene.name}.yaml'
    picture = tmp_path / 'plan.png'
    status = main(['plan', str(path), '--seed', '2', '--plot', str(picture)])
    out = capsys.readouterr().out
    assert status == 0 and picture.stat().st_size > 10_000 and 'joint path' in out
    status = main(['plot', str(path), '--seed', '2', '-o', str(tmp_path / 'figures')])
    assert status == 0
    written = list((tmp_path / 'figures').glob('*.png'))
    assert len(written) == 1 and written[0].stat().st_size > 10_000


def test_panda_scene_plans_and_the_checker_certifies_the_path(capsys):
    path = CONFIG / 'arms' / 'panda' / 'box' / '0001.yaml'
    status, captured = _plan_json(capsys, path, '--seed', 1, '--max-planning-time', 3)
    data = json.loads(captured.out)
    assert status in (0, 1), captured.err
    if status == 0:
        assert len(data['joint_names']) == 7 and data['base_link'] == 'panda_link0'
        assert _certified(path, data['joint_path'])


def test_an_unreachable_pose_target_says_how_far_ik_got(small, capsys):
    folder, scene, data = small
    data = yaml.safe_load(yaml.safe_dump(data))
    data['target'] = {'position': [2.0 * sum(scene.lengths), 0.0]}  # twice the reach
    path = folder / 'far.yaml'
    path.write_text(yaml.safe_dump(data))
    status, captured = _plan_json(capsys, path)
    assert status == 2 and captured.out == ''
    assert 'goal_unreachable' in captured.err and 'mm' in captured.err


@pytest.mark.parametrize('form', ['task_space', 'both'])
def test_plan_form_of_a_planar_chain_and_the_checker_agrees(tmp_path, capsys, form):
    path = solvable_scene(11, links=4).write(tmp_path)
    status, captured = _plan_json(capsys, path, '--seed', 3, '--form', form)
    data = json.loads(captured.out)
    assert status == 0 and data['feasible'], data['reason']
    q = np.array(data['joint_path'])
    scenario = load_any_scenario(path)
    np.testing.assert_allclose(q[0], scenario.start, atol=1e-9)
    np.testing.assert_allclose(q[-1], scenario.target_joints, atol=1e-6)
    assert _certified(path, q)


def test_the_task_space_form_refuses_a_spatial_arm(capsys):
    status = main(['plan', str(CONFIG / 'arms' / 'panda' / 'box' / '0001.yaml'), '--json',
                   '--form', 'task_space'])
    captured = capsys.readouterr()
    assert status == 2 and captured.out == ''
    assert 'planar chains' in captured.err
