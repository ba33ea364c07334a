"""Tests of trajga_ros.ros.support.parameters: declarations, the shipped files, validation."""

from __future__ import annotations

import array
import math
import re
from typing import Any

import numpy as np
from numpy.testing import assert_array_equal
import pytest
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file
from support.urdfs import other_arm_urdf, shipped_urdf
from trajga_ros.core.validate import FieldError
from trajga_ros.ga import PRESETS
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import scenario_from_dict, ScenarioError
from trajga_ros.io.urdf import parse_arm
from trajga_ros.ros.fake_arm.fake_arm_parameters import FAKE_ARM_PARAMETERS, FakeArmSettings
from trajga_ros.ros.support.parameters import (
    defaults,
    GA_OVERRIDES,
    PLANNER_PARAMETERS,
    PlannerSettings,
)


def yaml_values(name: str) -> dict[str, Any]:
    messages = parameter_dict_from_yaml_file(str(config_path(name)))
    return {key: Parameter.from_parameter_msg(msg).value for key, msg in messages.items()}


def values(specs: Any = PLANNER_PARAMETERS, **changes: Any) -> dict[str, Any]:
    return {**defaults(specs), **changes}


@pytest.mark.parametrize('file, specs', [('planner.yaml', PLANNER_PARAMETERS),
                                         ('fake_arm.yaml', FAKE_ARM_PARAMETERS)])
def test_the_shipped_file_sets_every_declared_parameter_with_its_type(file: str,
                                                                     specs: Any) -> None:
    shipped = yaml_values(file)
    assert set(shipped) == {spec.name for spec in specs}
    for spec in specs:
        assert Parameter.Type.from_parameter_value(shipped[spec.name]) \
            == Parameter.Type.from_parameter_value(spec.default), spec.name


def test_the_shipped_planner_file_is_the_papers_arm_with_a_small_clearance() -> None:
    shipped = yaml_values('planner.yaml')
    settings = PlannerSettings.from_values(shipped)
    assert_array_equal(settings.arm.link_lengths, [1.0, 1.0])
    assert_array_equal(settings.arm.joint_limits, [[0.0, math.pi], [0.0, math.pi]])
    assert 0.0 < settings.clearance <= 0.05
    assert settings.joint_names == ('joint1', 'joint2')
    assert settings.ga == PRESETS['default'].with_overrides(max_planning_time=5.0)
    # The shipped values are the declared defaults, so in-code and file-based starts agree.
    declared = defaults(PLANNER_PARAMETERS)
    for name, value in shipped.items():
        assert plain(value) == plain(declared[name]), name


def test_the_shipped_planner_file_documents_the_presets_the_code_has() -> None:
    """Every GA override's comment gives the default and paper presets' values: they match."""
    documented = {}
    for line in config_path('planner.yaml').read_text(encoding='utf-8').splitlines():
        found = re.match(r"\s+(\w+): \S+ +# \S+ preset's \(([^ ,)]+) / ([^ ,)]+)", line)
        if found:
            documented[found[1]] = found[2], found[3]
    assert set(documented) == set(GA_OVERRIDES)
    for name, (default, paper) in documented.items():
        for preset, text in (('default', default), ('paper', paper)):
            value = getattr(PRESETS[preset], name)
            same = float(text) == value if isinstance(value, float) else text == str(value)
            assert same, (name, preset, text, value)


def plain(value: Any) -> Any:
    return list(value) if isinstance(value, (list, tuple, array.array)) else value


def test_the_shipped_fake_arm_starts_at_the_papers_start() -> None:
    settings = FakeArmSettings.from_values(yaml_values('fake_arm.yaml'))
    planner = PlannerSettings.from_values(yaml_values('planner.yaml'))
    assert settings.joint_names == planner.joint_names
    np.testing.assert_allclose(planner.arm.forward(settings.initial_positions), [1.7, 0.8],
                               atol=1e-12)


@pytest.mark.parametrize('specs', [PLANNER_PARAMETERS, FAKE_ARM_PARAMETERS])
def test_every_parameter_is_described_and_numbers_have_ranges(specs: Any) -> None:
    for spec in specs:
        descriptor = spec.descriptor()
        assert descriptor.description, spec.name
        if isinstance(spec.default, float):
            assert len(descriptor.floating_point_range) == 1, spec.name
        if isinstance(spec.default, int) and not isinstance(spec.default, bool):
            assert len(descriptor.integer_range) == 1, spec.name


def test_ga_parameters_override_the_preset_and_sentinels_keep_it() -> None:
    settings = PlannerSettings.from_values(values(preset='paper', seed=7, generations=30,
                                                  mutation_rate=0.01, selection='tournament'))
    expected = PRESETS['paper'].with_overrides(seed=7, generations=30, mutation_rate=0.01,
                                               selection='tournament', max_planning_time=5.0)
    assert settings.ga == expected
    assert PlannerSettings.from_values(values(max_planning_time=0.5)).ga.max_planning_time == 0.5


def test_one_velocity_limit_applies_to_every_joint() -> None:
    settings = PlannerSettings.from_values(values(max_velocity=[0.5]))
    assert_array_equal(settings.max_velocity, [0.5, 0.5])
    assert settings.problem(np.array([1.7, 0.8]), np.array([-1.8, 0.2]),
                            np.zeros((0, 2))).max_velocity.tolist() == [0.5, 0.5]


@pytest.mark.parametrize('change, match', [
    ({'joint_names': ['joint1']}, 'joint_names'),
    ({'joint_names': ['a', 'a']}, 'joint_names'),
    ({'link_lengths': [1.0, 0.0]}, 'link_lengths'),
    ({'link_lengths': [1.0, math.nan]}, 'link_lengths'),
    ({'joint_limits_lower': [0.0, 4.0]}, 'joint_limits_lower'),
    ({'joint_limits_upper': [math.inf, 3.0]}, 'joint_limits_upper'),
    ({'elbow': 'sideways'}, 'elbow'),
    ({'clearance': -0.1}, 'clearance'),
    ({'clearance': math.nan}, 'clearance'),
    ({'frame_id': ''}, 'frame_id'),
    ({'mu': -0.1}, 'mu'),
    ({'mu': 1.5}, 'mu'),
    ({'steps': 0}, 'steps'),
    ({'max_velocity': [1.0, -1.0]}, 'max_velocity'),
    ({'max_acceleration': [1.0, 1.0, 1.0]}, 'max_acceleration'),
    ({'preset': 'fast'}, 'preset'),
    ({'seed': -2}, 'seed'),
    ({'max_planning_time': 0.0}, 'max_planning_time'),
    ({'population_size': 1}, 'population_size'),
    ({'bits': 31}, 'bits'),
    ({'selection': 'random'}, 'selection'),
    ({'crossover': 'two_point'}, 'crossover'),
    ({'crossover_rate': -0.5}, 'crossover_rate'),
    ({'mutation_rate': 1.5}, 'mutation_rate'),
    ({'population_size': 10, 'elitism': 10}, 'elitism'),
    ({'tip_link': ''}, 'tip_link'),
    ({'tip_link': '/'}, 'tip_link'),
    ({'goal_tolerance': 0.0}, 'goal_tolerance'),
    ({'goal_tolerance': math.inf}, 'goal_tolerance'),
    ({'max_joint_state_age': -0.1}, 'max_joint_state_age'),
    ({'max_joint_state_age': math.nan}, 'max_joint_state_age'),
    ({'execution_start_timeout': 0.0}, 'execution_start_timeout'),
    ({'execution_time_margin': -1.0}, 'execution_time_margin'),
], ids=lambda value: '-'.join(value) if isinstance(value, dict) else None)
def test_bad_planner_values_are_refused_naming_the_parameter(change: dict[str, Any],
                                                             match: str) -> None:
    with pytest.raises(ValueError, match=match):
        PlannerSettings.from_values(values(**change))


@pytest.mark.parametrize('parameter, key, value', [
    ('clearance', 'clearance', -0.5),
    ('mu', 'mu', 1.5),
    ('steps', 'steps', 0),
    ('interior_points', 'interior_points', -1),
    ('link_lengths', 'arm.link_lengths', [1.0, 0.0]),
    ('elbow', 'arm.elbow', 'sideways'),
    ('max_velocity', 'timing.max_joint_velocity', [1.0, -1.0]),
])
def test_a_bad_value_is_refused_by_the_rule_and_with_the_words_of_the_scenario_file(
        parameter: str, key: str, value: Any) -> None:
    with pytest.raises(FieldError) as refused:
        PlannerSettings.from_values(values(**{parameter: value}))
    data = {'arm': {'link_lengths': [1.0, 1.0], 'joint_limits': [[0.0, 3.0], [0.0, 3.0]]},
            'start': [1.7, 0.8], 'target': [-1.8, 0.2]}
    section, _, name = key.rpartition('.')
    (data.setdefault(section, {}) if section else data)[name] = value
    with pytest.raises(ScenarioError) as scenario:
        scenario_from_dict(data)
    assert refused.value.problem == scenario.value.problem
    assert scenario.value.key == key + refused.value.field[len(parameter):]


@pytest.mark.parametrize('change, match', [
    ({'initial_positions': [0.0, math.nan]}, 'initial_positions'),
    ({'initial_positions': [0.0]}, 'initial_positions'),
    ({'joint_names': ['j', '']}, 'joint_names'),
    ({'publish_rate': 0.0}, 'publish_rate'),
    ({'time_scale': -1.0}, 'time_scale'),
    ({'start_tolerance': -0.1}, 'start_tolerance'),
    ({'base_frame': ''}, 'base_frame'),
    ({'tip_link': ' '}, 'tip_link'),
], ids=lambda value: '-'.join(value) if isinstance(value, dict) else None)
def test_bad_fake_arm_values_are_refused_naming_the_parameter(change: dict[str, Any],
                                                              match: str) -> None:
    with pytest.raises(ValueError, match=match):
        FakeArmSettings.from_values(values(FAKE_ARM_PARAMETERS, **change))


# --- execution, state age, tip link ------------------------------------------------------------

def test_the_execution_and_state_parameters_become_settings() -> None:
    settings = PlannerSettings.from_values(values())
    assert (settings.goal_tolerance, settings.max_joint_state_age, settings.tip_link,
            settings.execution_start_timeout, settings.execution_time_margin) \
        == (0.01, 1.0, 'tool0', 2.0, 2.0)
    assert settings.joint_signs == (1, 1) and settings.geometry_source == 'parameters'
    changed = PlannerSettings.from_values(values(
        goal_tolerance=0.05, max_joint_state_age=0.0, tip_link='/flange',
        execution_start_timeout=0.5, execution_time_margin=0.0))
    assert (changed.goal_tolerance, changed.max_joint_state_age, changed.tip_link,
            changed.execution_start_timeout, changed.execution_time_margin) \
        == (0.05, 0.0, 'flange', 0.5, 0.0)


@pytest.mark.parametrize('name, low, high', [
    ('goal_tolerance', 0.0, 10.0), ('max_joint_state_age', 0.0, 3600.0),
    ('execution_start_timeout', 0.0, 3600.0), ('execution_time_margin', 0.0, 3600.0)])
def test_the_execution_parameters_are_declared_with_their_range(name: str, low: float,
                                                                 high: float) -> None:
    [spec] = [spec for spec in PLANNER_PARAMETERS if spec.name == name]
    [declared] = spec.descriptor().floating_point_range
    assert (declared.from_value, declared.to_value) == (low, high)
    assert '(s)' in spec.description or '(rad)' in spec.description


# --- the arm from a URDF -----------------------------------------------------------------------

def test_with_arm_takes_the_geometry_of_the_urdf_and_keeps_the_rest() -> None:
    base = PlannerSettings.from_values(values(max_acceleration=[3.0, 4.0], clearance=0.05,
                                              elbow='up', max_velocity=[0.2]))
    urdf = other_arm_urdf(1.2, 0.7, ('shoulder', 'elbow')).replace(
        '<axis xyz="0 0 1"/>\n    <limit lower="0.0" upper="3.141592653589793" velocity="1.0"',
        '<axis xyz="0 0 -1"/>\n    <limit lower="-2.0" upper="0.5" velocity="1.5"', 1)
    description = parse_arm(urdf, 'base_link', 'tool0')
    settings = base.with_arm(description)
    assert settings.joint_names == ('shoulder', 'elbow')
    assert_array_equal(settings.arm.link_lengths, [1.2, 0.7])
    # Joint 1 turns about -z: its planner angle is minus its position, limits flipped.
    assert settings.joint_signs == (-1, 1)
    assert_array_equal(settings.arm.joint_limits, [[-0.5, 2.0], [0.0, math.pi]])
    assert_array_equal(settings.max_velocity, [1.5, 1.0])
    assert settings.geometry_source == f'robot_description: {description.summary()}'
    assert 'shoulder, elbow: L = 1.2, 0.7 m' in settings.geometry_source
    assert settings.geometry_source in settings.describe()
    # The parameters' own values stay.
    assert_array_equal(settings.max_acceleration, [3.0, 4.0])
    assert settings.clearance == 0.05 and settings.arm.elbow == 'up'
    assert settings.ga == base.ga and settings.frame_id == base.frame_id
    # The planning problem is the URDF's arm: the target at full reach of 1.9 m is reachable.
    problem = settings.problem(np.array([1.2, 0.7]), np.array([0.0, 1.9]), np.zeros((0, 2)))
    assert_array_equal(problem.arm.link_lengths, [1.2, 0.7])
    assert_array_equal(problem.max_velocity, [1.5, 1.0])
    # Settings themselves are unchanged (frozen): with_arm returns new ones.
    assert base.joint_names == ('joint1', 'joint2') and base.geometry_source == 'parameters'


def test_the_shipped_urdf_gives_the_shipped_parameters_geometry() -> None:
    shipped = PlannerSettings.from_values(yaml_values('planner.yaml'))
    settings = shipped.with_arm(parse_arm(shipped_urdf(), shipped.frame_id, shipped.tip_link))
    assert settings.joint_names == shipped.joint_names
    assert_array_equal(settings.arm.link_lengths, shipped.arm.link_lengths)
    assert_array_equal(settings.arm.joint_limits, shipped.arm.joint_limits)
    assert_array_equal(settings.max_velocity, shipped.max_velocity)
    assert settings.geometry_source.startswith('robot_description: joint1, joint2: L = 1, 1 m')


# --- the fake arm's robot_description ----------------------------------------------------------

def fake_arm_values(**changes: Any) -> dict[str, Any]:
    return values(FAKE_ARM_PARAMETERS, **changes)


def test_without_robot_description_the_fake_arm_keeps_its_joint_names() -> None:
    settings = FakeArmSettings.from_values(fake_arm_values(joint_names=['a', 'b', 'c'],
                                                           initial_positions=[0.0, 1.0, 2.0]))
    assert settings.joint_names == ('a', 'b', 'c')
    assert settings.robot_description == '' and settings.arm is None


@pytest.mark.parametrize('joint_names', [['joint1', 'joint2'], ['shoulder', 'elbow']])
def test_the_fake_arm_takes_its_joint_names_from_robot_description(
        joint_names: list[str]) -> None:
    """Left at the default, or given as the URDF's, joint_names gives the URDF's joints."""
    urdf = other_arm_urdf(0.8, 0.5, ('shoulder', 'elbow'))
    settings = FakeArmSettings.from_values(fake_arm_values(robot_description=urdf,
                                                           joint_names=joint_names))
    assert settings.joint_names == ('shoulder', 'elbow')
    assert settings.robot_description == urdf
    assert settings.arm is not None and settings.arm.link_lengths == (0.8, 0.5)


def test_the_fake_arm_refuses_joint_names_that_disagree_with_robot_description() -> None:
    urdf = other_arm_urdf(0.8, 0.5, ('shoulder', 'elbow'))
    with pytest.raises(ValueError, match=r"joint_names \['elbow', 'shoulder'\] disagree with "
                                         r"the joints of robot_description \['shoulder', "
                                         r"'elbow'\]"):
        FakeArmSettings.from_values(fake_arm_values(robot_description=urdf,
                                                    joint_names=['elbow', 'shoulder']))


@pytest.mark.parametrize('change, reason', [
    ({'robot_description': '<robot name="x"'}, 'is not valid XML'),
    ({'robot_description': '<robot name="x"/>'}, "no chain from 'base_link' to tip link "
                                                 "'tool0'"),
    ({'tip_link': 'flange'}, "tip link 'flange'"),
    ({'base_frame': 'world'}, "'world'"),
    ({'robot_description': other_arm_urdf(1.0, 1.0).replace('type="revolute"',
                                                            'type="prismatic"', 1)},
     'exactly two revolute joints'),
])
def test_the_fake_arm_refuses_a_urdf_it_cannot_stand_for_with_the_reason(
        change: dict[str, Any], reason: str) -> None:
    given = {'robot_description': shipped_urdf(), **change}
    with pytest.raises(ValueError) as refused:
        FakeArmSettings.from_values(fake_arm_values(**given))
    assert str(refused.value).startswith('robot_description refused: ')
    assert reason in str(refused.value)
    assert '<robot' not in str(refused.value)  # the reason, not the document


def test_the_fake_arm_needs_one_initial_position_per_joint_of_the_urdf() -> None:
    with pytest.raises(ValueError, match='initial_positions'):
        FakeArmSettings.from_values(fake_arm_values(robot_description=shipped_urdf(),
                                                    initial_positions=[0.0, 0.0, 0.0]))
