"""Tests of trajga_ros.ros.client.chain_inputs: the chain options of trajga request (no ROS)."""

from __future__ import annotations

import argparse
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
from numpy.testing import assert_allclose
import pytest
from trajga_ros.cli.main import build_parser
from trajga_ros.io.paths import config_path
from trajga_ros.ros.client.chain_inputs import chain_request, load_cloud, pose_values
from trajga_ros.ros.client.client_inputs import request_inputs

PANDA_BOX = str(config_path('scenarios', 'arms', 'panda', 'box', '0001.yaml'))
PAPER = str(config_path('scenarios', 'paper_one_obstacle_neg.yaml'))


def parse(*words: str) -> argparse.Namespace:
    return build_parser().parse_args(['request', *words])


def test_a_pose_of_three_numbers_is_a_position_only_goal() -> None:
    request = chain_request(parse('--plan-only', '--pose', '0.4', '0.1', '0.5'))
    assert_allclose(request.position, [0.4, 0.1, 0.5])
    assert request.orientation is None and request.position_only and request.has_goal
    assert request.joints is None and request.frame_id == 'base_link'


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-2.0, 2.0), min_size=4, max_size=4).filter(
    lambda q: np.linalg.norm(q) > 1e-3))
def test_a_pose_quaternion_is_normalised(quaternion: list[float]) -> None:
    position, orientation = pose_values([0.1, 0.2, 0.3, *quaternion])
    assert_allclose(position, [0.1, 0.2, 0.3])
    assert_allclose(np.linalg.norm(orientation), 1.0)
    assert_allclose(orientation * np.linalg.norm(quaternion), quaternion, atol=1e-12)


@pytest.mark.parametrize('words, message', [
    (['--pose', '1', '2'], '--pose takes x y z (m), or x y z qx qy qz qw, got 2 numbers'),
    (['--pose', '1', '2', '3', '0', '0'], 'got 5 numbers'),
    (['--pose', '1', '2', '3', '0', '0', '0', '0'], 'the quaternion qx qy qz qw must not be zero'),
    (['--pose', '1', 'nan', '3'], '--pose must be finite numbers, got [nan]'),
    (['--joints', '0.1', 'inf'], '--joints must be finite numbers, got [inf]'),
    (['--joints', '0.1', '0.2', '--joint-names', 'a'], '--joint-names gives 1 names for the 2'),
    (['--joints', '0.1', '0.2', '--joint-names', 'a', 'a'], 'must be distinct non-empty names'),
    (['--joint-names', 'a'], '--joint-names needs --joints'),
    (['--joints', '0.1', '--pose', '1', '2', '3'], 'give --joints or --pose, not both'),
    (['--scene', PAPER], 'is a two-link scenario (no robot: key): use --scenario'),
    (['--scene', '/no/such/scene.yaml'], '/no/such/scene.yaml'),
])
def test_bad_chain_options_are_refused_naming_the_option(words: list[str], message: str) -> None:
    with pytest.raises(ValueError) as refused:
        chain_request(parse('--plan-only', *words))
    assert message in str(refused.value)


def test_a_scene_gives_its_obstacles_target_joints_names_and_frame() -> None:
    request = chain_request(parse('--execute', '--scene', PANDA_BOX))
    assert request.scene_name == 'panda_box_0001'
    assert request.frame_id == 'panda_link0'
    assert request.obstacles.box_centers.shape == (6, 3)
    assert request.obstacles.cylinder_centers.shape == (1, 3)
    assert request.joint_names == tuple(f'panda_joint{i}' for i in range(1, 8))
    assert_allclose(request.joints[:2], [0.4534448383669427, 1.7628])
    # --joints and --frame-id win over the scene's target and frame; the scene still names
    # seven values, not three.
    other = chain_request(parse('--execute', '--scene', PANDA_BOX, '--frame-id', '/world',
                                '--joints', '0', '0', '0'))
    assert_allclose(other.joints, [0, 0, 0]) and other.joint_names is None
    assert other.frame_id == 'world'
    posed = chain_request(parse('--execute', '--scene', PANDA_BOX, '--pose', '0.3', '0', '0.5'))
    assert posed.joints is None and posed.position_only


def test_a_cloud_file_is_read_as_points_with_nan_kept(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    points = rng.uniform(-1.0, 1.0, (50, 3)).astype(np.float32)
    points[7] = np.nan
    np.save(tmp_path / 'cloud.npy', points)
    cloud = load_cloud(tmp_path / 'cloud.npy')
    assert cloud.shape == (50, 3) and cloud.dtype == float
    assert np.isnan(cloud[7]).all()
    assert_allclose(cloud[~np.isnan(cloud[:, 0])], points[~np.isnan(points[:, 0])])
    assert chain_request(parse('--plan-only', '--cloud', str(tmp_path / 'cloud.npy'),
                               '--joints', '1')).cloud.shape == (50, 3)


@pytest.mark.parametrize('content, message', [
    (np.zeros((4, 2)), 'must hold an (n, 3) array of numbers'),
    (np.zeros(3), 'got shape (3,)'),
    (np.array([['a', 'b', 'c']]), 'must hold an (n, 3) array'),
    (np.array([[0.0, np.inf, 0.0]]), 'point 0 is infinite'),
    (np.array([[0, 1, 2]], dtype=object), 'cannot read it as a .npy array'),
])
def test_a_bad_cloud_file_is_refused(tmp_path: Path, content: np.ndarray, message: str) -> None:
    path = tmp_path / 'cloud.npy'
    np.save(path, content, allow_pickle=True)
    with pytest.raises(ValueError) as refused:
        load_cloud(path)
    assert message in str(refused.value) and '--cloud' in str(refused.value)


def test_a_cloud_file_that_is_not_npy_is_refused(tmp_path: Path) -> None:
    path = tmp_path / 'cloud.npy'
    path.write_text('x y z\n')
    with pytest.raises(ValueError, match='cannot read it as a .npy array'):
        load_cloud(path)


@pytest.mark.parametrize('words, message', [
    (['--joints', '0.1', '0.2'], '--joints needs --plan-only or --execute'),
    (['--latest', '--scene', PANDA_BOX], '--scene needs --plan-only or --execute'),
    (['--execute', '--joints', '0.1', '--target', '1', '1'], '--target cannot go with a chain'),
    (['--execute', '--pose', '1', '0', '0', '--start', '1', '1'], '--start cannot go with'),
    (['--execute', '--scene', PANDA_BOX, '--scenario', PAPER], 'not both'),
])
def test_chain_options_that_do_not_fit_the_request_are_refused(words: list[str],
                                                               message: str) -> None:
    with pytest.raises(ValueError) as refused:
        request_inputs(parse(*words))
    assert message in str(refused.value)


def test_a_chain_goal_needs_no_planar_target_and_a_cloud_may_go_with_one(tmp_path: Path) -> None:
    inputs = request_inputs(parse('--plan-only', '--joints', '0.1', '0.2'))
    assert inputs['target'] is None and inputs['chain'].has_goal
    np.save(tmp_path / 'c.npy', np.zeros((2, 3)))
    planar = request_inputs(parse('--plan-only', '--target', '-1.8', '0.2', '--cloud',
                                  str(tmp_path / 'c.npy')))
    assert_allclose(planar['target'], [-1.8, 0.2]) and not planar['chain'].has_goal
    assert request_inputs(parse('--plan-only', '--target', '1', '1'))['chain'] is None
