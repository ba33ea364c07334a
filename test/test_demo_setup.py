"""Tests of trajga_ros.ros.client.demo_setup: what the serial-arm demo starts (no ROS)."""

from __future__ import annotations

from pathlib import Path
import re

import numpy as np
import pytest
from trajga_ros.io.chain_scenario import load_any_scenario
from trajga_ros.robot.chain.urdf import read_urdf
from trajga_ros.ros.client import demo_setup


@pytest.mark.parametrize('robot', sorted(demo_setup.DEMO_SCENARIOS))
def test_every_demo_robot_has_a_chain_scenario_with_named_joints(robot: str) -> None:
    scenario = load_any_scenario(demo_setup.default_scenario(robot))
    assert len(demo_setup.planned_joints(scenario)) == len(scenario.start)
    assert scenario.target_joints is not None or scenario.target_pose is not None
    assert scenario.obstacles.count > 0


def test_an_unknown_robot_is_refused() -> None:
    with pytest.raises(ValueError, match="no demo scenario for robot 'pr2'"):
        demo_setup.default_scenario('pr2')


def test_the_urdf_text_names_every_mesh_by_an_absolute_path_that_exists() -> None:
    scenario = load_any_scenario(demo_setup.default_scenario('panda'))
    text = demo_setup.urdf_text(scenario.robot.urdf)
    names = re.findall(r'filename="([^"]+)"', text)
    assert names and all(name.startswith('file:///') for name in names)
    assert all(Path(name[len('file://'):]).is_file() for name in names)
    # Read as a string (no directory): every mesh resolves, the joints are the file's.
    description = read_urdf(text)
    assert description.joints.keys() == read_urdf(str(scenario.robot.urdf)).joints.keys()


def test_the_fake_arm_starts_at_the_scenario_start() -> None:
    scenario = load_any_scenario(demo_setup.default_scenario('panda'))
    values = demo_setup.fake_arm_values(scenario, 2.0)
    assert values['joint_names'] == list(scenario.robot.joints)
    assert values['initial_positions'] == [float(v) for v in scenario.start]
    assert values['time_scale'] == 2.0
    assert values['robot_description'] == demo_setup.urdf_text(scenario.robot.urdf)


def test_the_planner_gets_the_scenario_arm_and_its_clearance_with_the_margin() -> None:
    scenario = load_any_scenario(demo_setup.default_scenario('ur5'))
    words = demo_setup.planner_overrides(scenario, seed=4)
    values = dict(word.split(':=', 1) for word in words[1::2])
    assert words[0::2] == ['-p'] * len(values)
    assert values['frame_id'] == 'offset_link' and values['tip_link'] == 'ee_link'
    assert values['planning_joints'] == f'[{", ".join(scenario.robot.joints)}]'
    assert float(values['clearance']) == pytest.approx(scenario.clearance
                                                       + demo_setup.CLEARANCE_MARGIN)
    assert values['seed'] == '4'


def test_the_record_keeps_the_planned_columns_by_name() -> None:
    scenario = load_any_scenario(demo_setup.default_scenario('panda'))
    names = list(scenario.robot.joints)
    rng = np.random.default_rng(2)
    samples = rng.uniform(-1.0, 1.0, (5, 7))
    # The arm publishes its joints in another order, with one more that is not planned.
    order = rng.permutation(7)
    states = [([names[i] for i in order] + ['extra'], list(row[order]) + [9.0])
              for row in samples]
    record = demo_setup.record(scenario, 'S.yaml', names, states)
    assert record['joint_names'] == names and record['scenario'] == 'S.yaml'
    np.testing.assert_array_equal(record['joint_path'], samples)
    with pytest.raises(ValueError, match="lacks \\['panda_joint7'\\]"):
        demo_setup.record(scenario, 'S.yaml', names, [(names[:6], [0.0] * 6)])
