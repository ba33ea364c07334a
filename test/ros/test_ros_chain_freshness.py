"""
A serial arm's plan is checked again, before it is sent, against the scene as it is now.

The scene a request was planned in may change before its plan is executed (objects whose
callbacks ran after the request was read): ``stale_reason`` certifies the planned path in the
new scene and says why it must not be sent when it meets it.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from support.panda_node import GOAL, READY, reference_robot
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.ros.requests.chain_freshness import same_obstacles, stale_reason

pytestmark = pytest.mark.ros


def box_at(point: np.ndarray, half: float = 0.02) -> Obstacles:
    return Obstacles(box_centers=np.asarray(point, dtype=float)[None, :],
                     box_half_sizes=np.full((1, 3), half), box_rotations=np.eye(3)[None])


@pytest.fixture(scope='module')
def setting() -> SimpleNamespace:
    """Build a straight Panda path, the hand 70 % of the way along it, and a request read."""
    robot = reference_robot()
    far = np.array([2.0] + GOAL[1:])
    path = np.linspace(np.array(READY), far, 33)
    point = robot.tip_position(np.array(READY) + 0.7 * (far - np.array(READY)))
    assert np.all(robot.certify(path, Obstacles(), 0.0))
    return SimpleNamespace(robot=robot, path=path, point=point)


def request(setting: SimpleNamespace) -> SimpleNamespace:
    return SimpleNamespace(chain=SimpleNamespace(robot=setting.robot), chain_obstacles=Obstacles(),
                           settings=SimpleNamespace(clearance=0.0, frame_id='panda_link0'))


def ask(setting: SimpleNamespace, call: SimpleNamespace, now: Obstacles) -> str:
    goal = SimpleNamespace(obstacles=[], ignore_obstacles_topic=False, collision_objects=[])
    return stale_reason(call, SimpleNamespace(joint_path=setting.path), goal,
                        SimpleNamespace(obstacles=None), lambda objects, ignore: now)


def test_an_object_that_arrived_on_the_path_stops_the_plan(setting) -> None:
    reason = ask(setting, request(setting), box_at(setting.point))
    assert 'the scene changed while the plan was made' in reason
    assert 'meets it' in reason and '1 obstacles now, 0 when' in reason


def test_an_unchanged_scene_or_one_the_path_keeps_clear_of_lets_it_go(setting) -> None:
    assert ask(setting, request(setting), Obstacles()) == ''
    call = request(setting)
    away = box_at(setting.point + np.array([0.0, 0.0, 2.0]))
    assert ask(setting, call, away) == ''
    assert same_obstacles(call.chain_obstacles, away)  # the scene it was checked in


def test_a_two_link_request_is_not_checked(setting) -> None:
    call = request(setting)
    call.chain = None
    assert ask(setting, call, box_at(setting.point)) == ''
