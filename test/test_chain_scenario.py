"""Chain scenario files: every shared example reads; bad values are refused naming the key."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from trajga_ros.io.chain_scenario import (
    chain_scenario_from_dict,
    ChainScenario,
    load_any_scenario,
    rotation_matrix,
)
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario, Scenario, ScenarioError
import yaml

SHARED = config_path('scenarios')
CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'scenarios'
PANDA_BOX = CONFIG / 'arms' / 'panda' / 'box' / '0001.yaml'
PLANAR = CONFIG / 'planar_chains' / 'example_planar3_000.yaml'


def _data(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


def _load(data: dict, directory: Path) -> ChainScenario:
    return chain_scenario_from_dict(data, source='test.yaml', directory=directory)


@pytest.mark.parametrize('path', sorted(CONFIG.glob('**/*.yaml')), ids=lambda p: p.name)
def test_every_config_scenario_reads(path):
    scenario = load_any_scenario(path)
    if 'robot' in _data(path):
        assert isinstance(scenario, ChainScenario)
        assert scenario.robot.urdf.is_file()
        assert len(scenario.start) == len(scenario.robot.joints)
    else:
        assert isinstance(scenario, Scenario)


def test_panda_scene_contents():
    scenario = load_any_scenario(PANDA_BOX)
    assert scenario.name == 'panda_box_0001'
    assert scenario.robot.base_link == 'panda_link0' and scenario.robot.tip_link == 'panda_hand'
    assert scenario.robot.srdf is not None and scenario.robot.srdf.is_file()
    obstacles = scenario.obstacles
    assert len(obstacles.box_centers) == 6 and len(obstacles.cylinder_centers) == 1
    raw = _data(PANDA_BOX)['obstacles']
    np.testing.assert_allclose(obstacles.box_half_sizes[0], np.array(raw['boxes'][0]['size']) / 2)
    np.testing.assert_allclose(obstacles.cylinder_half_lengths, [0.07])
    for rotation in np.concatenate([obstacles.box_rotations, obstacles.cylinder_rotations]):
        np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(rotation) == pytest.approx(1.0)
    assert scenario.target_joints is not None and scenario.target_pose is None


def test_planar_points_get_z_zero_and_position_target():
    scenario = load_any_scenario(CONFIG / 'planar_chains' / 'example_planar3_001.yaml')
    assert scenario.obstacles.points.shape[1] == 3
    assert np.all(scenario.obstacles.points[:, 2] == 0.0)
    assert scenario.target_pose is not None and scenario.target_pose.orientation is None
    assert scenario.target_pose.position.shape == (3,)


def test_two_link_loader_unchanged_and_points_at_the_chain_loader():
    two_link = load_scenario(CONFIG / 'paper_one_obstacle_pos.yaml')
    assert isinstance(two_link, Scenario)
    with pytest.raises(ScenarioError, match='robot.*load_any_scenario'):
        load_scenario(PANDA_BOX)


def test_rotation_matrix_of_a_quarter_turn_about_z():
    q = np.array([0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)])
    np.testing.assert_allclose(rotation_matrix(q) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0],
                               atol=1e-12)


def test_quaternion_normalised():
    data = _data(PANDA_BOX)
    data['obstacles']['boxes'][0]['orientation'] = [0.0, 0.0, 0.0, 2.0]
    scenario = _load(data, PANDA_BOX.parent)
    np.testing.assert_allclose(scenario.obstacles.box_rotations[0], np.eye(3))


def test_urdf_relative_to_the_scenario_file(tmp_path):
    data = _data(PLANAR)
    with pytest.raises(ScenarioError, match='robot.urdf: no such file'):
        _load(data, tmp_path)
    assert _load(data, PLANAR.parent).robot.urdf == (PLANAR.parent / data['robot']['urdf']
                                                     ).resolve()


def _set(data: dict, path: str, value) -> dict:
    data = copy.deepcopy(data)
    *parents, last = path.split('.')
    node = data
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
    if value is _DELETE:
        del node[last]
    elif isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return data


_DELETE = object()


@pytest.mark.parametrize('path, value, key', [
    ('colour', 'red', 'colour'),
    ('robot.urdf_file', 'x', 'robot.urdf_file'),
    ('robot.tip_link', _DELETE, 'robot.tip_link'),
    ('robot.joints', ['panda_joint1', 'panda_joint1'], 'robot.joints'),
    ('start.joints', [0.0] * 6, 'start.joints'),
    ('start.joints', [0.0] * 6 + [float('nan')], 'start.joints[6]'),
    ('target.joints', [0.0] * 6 + [float('inf')], 'target.joints[6]'),
    ('target.position', [0.1, 0.2, 0.3], 'target'),
    ('clearance', -0.1, 'clearance'),
    ('clearance', True, 'clearance'),
    ('weights', [1.0] * 6, 'weights'),
    ('weights', [0.0] * 7, 'weights'),
    ('interior_points', 2.5, 'interior_points'),
    ('obstacles.boxes.0.size', [0.1, 0.0, 0.1], 'obstacles.boxes[0].size[1]'),
    ('obstacles.boxes.0.orientation', [0.0, 0.0, 0.0, 0.0], 'obstacles.boxes[0].orientation'),
    ('obstacles.boxes.0.orientation', [0.0, 0.0, 1.0], 'obstacles.boxes[0].orientation'),
    ('obstacles.cylinders.0.radius', float('nan'), 'obstacles.cylinders[0].radius'),
    ('obstacles.cylinders.0.height', 1.0, 'obstacles.cylinders[0].height'),
    ('obstacles.points', [[0.0, 1.0, 2.0, 3.0]], 'obstacles.points[0]'),
    ('obstacles.planes', [], 'obstacles.planes'),
    ('ga.bits', 0, 'ga.bits'),
])
def test_bad_values_name_the_key(path, value, key):
    data = _set(_data(PANDA_BOX), path, value)
    with pytest.raises(ScenarioError) as caught:
        _load(data, PANDA_BOX.parent)
    assert caught.value.key == key, str(caught.value)
    assert 'test.yaml' in str(caught.value)


def test_pose_target_with_orientation(tmp_path):
    data = _set(_data(PANDA_BOX), 'target', {'position': [0.4, 0.0, 0.5],
                                             'orientation': [1.0, 0.0, 0.0, 1.0]})
    pose = _load(data, PANDA_BOX.parent).target_pose
    np.testing.assert_allclose(pose.orientation, [math.sqrt(0.5), 0, 0, math.sqrt(0.5)])
    bad = _set(_data(PANDA_BOX), 'target.orientation', [0.0, 0.0, 0.0, 1.0])
    with pytest.raises(ScenarioError, match='target.orientation'):
        _load(bad, PANDA_BOX.parent)


def test_shared_examples_read_like_the_copies():
    for shared in sorted((SHARED / 'planar_chains').glob('*.yaml'))[:3]:
        copy_ = CONFIG / 'planar_chains' / shared.name
        a, b = load_any_scenario(shared), load_any_scenario(copy_)
        np.testing.assert_array_equal(a.start, b.start)
        np.testing.assert_array_equal(a.obstacles.points, b.obstacles.points)
