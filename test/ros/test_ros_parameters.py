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
    # An empty array cannot be written in a parameters file (rcl gives it no type): such a
    # parameter may be left out, and is declared dynamically typed (its type in type_name).
    empty = {spec.name for spec in specs if isinstance(spec.default, list) and not spec.default}
    assert {spec.name for spec in specs} - empty <= set(shipped) <= {spec.name for spec in specs}
    for spec in specs:
        if spec.name in empty:
            assert spec.descriptor().dynamic_typing, spec.name
            if spec.name in shipped:
                assert type_word(shipped[spec.name]) == spec.type_name, spec.name
            continue
        assert Parameter.Type.from_parameter_value(shipped[spec.name]) \
            == Parameter.Type.from_parameter_value(spec.default), spec.name


def type_word(value: Any) -> str:
    """Name an array's type as the docs do: ``double[]``, ``string[]``."""
    kind = Parameter.Type.from_parameter_value(value)
    return {Parameter.Type.DOUBLE_ARRAY: 'double[]',
            Parameter.Type.STRING_ARRAY: 'string[]'}.get(kind, str(kind))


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
    settings = FakeArmSettings.from_values({**defaults(FAKE_ARM_PARAMETERS),
                                            **yaml_values('fake_arm.yaml')})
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
    ({'base_frame': 3}, 'base_frame'),
    ({'tip_link': ' '}, 'tip_link'),
    ({'joint_names': ['j', 'j']}, 'joint_names'),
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
    assert settings.robot_description == '' and settings.description is None
    # Neither given: the paper's two joints at 0 rad.
    default = FakeArmSettings.from_values(fake_arm_values())
    assert default.joint_names == ('joint1', 'joint2')
    assert_array_equal(default.initial_positions, [0.0, 0.0])


def test_the_fake_arm_takes_its_joint_names_from_robot_description() -> None:
    """joint_names left empty: the URDF's movable joints, in file order."""
    urdf = other_arm_urdf(0.8, 0.5, ('shoulder', 'elbow'))
    settings = FakeArmSettings.from_values(fake_arm_values(robot_description=urdf))
    assert settings.joint_names == ('shoulder', 'elbow')
    assert settings.robot_description == urdf
    assert settings.description is not None and settings.description.name == 'two_link_arm'


def test_the_fake_arm_takes_exactly_the_joint_names_set_in_any_order() -> None:
    urdf = other_arm_urdf(0.8, 0.5, ('shoulder', 'elbow'))
    for chosen in (['elbow', 'shoulder'], ['elbow']):
        settings = FakeArmSettings.from_values(fake_arm_values(
            robot_description=urdf, joint_names=chosen, initial_positions=[0.5] * len(chosen)))
        assert settings.joint_names == tuple(chosen)
    with pytest.raises(ValueError, match=r"joint_names \['joint1', 'joint2'\]: \['joint1', "
                                         r"'joint2'\] are not movable joints of "
                                         r"robot_description \['shoulder', 'elbow'\]"):
        FakeArmSettings.from_values(fake_arm_values(robot_description=urdf,
                                                    joint_names=['joint1', 'joint2']))


def test_mimic_and_fixed_joints_are_not_simulated() -> None:
    urdf = shipped_urdf().replace('</robot>', """
  <link name="finger"/>
  <joint name="finger_joint" type="prismatic">
    <parent link="base_link"/><child link="finger"/>
    <limit lower="0" upper="0.04" velocity="0.1"/>
    <mimic joint="joint2"/>
  </joint>
</robot>""")
    settings = FakeArmSettings.from_values(fake_arm_values(robot_description=urdf))
    assert settings.joint_names == ('joint1', 'joint2')
    with pytest.raises(ValueError, match='not movable joints'):
        FakeArmSettings.from_values(fake_arm_values(
            robot_description=urdf, joint_names=['finger_joint'], initial_positions=[0.0]))


@pytest.mark.parametrize('change, reason', [
    ({'robot_description': '<robot name="x"'}, 'not well-formed XML'),
    ({'robot_description': '<robot name="x"/>'}, "robot 'x' has no movable joint"),
    ({'base_frame': 'base_link', 'tip_link': 'flange'}, "tip link 'flange'"),
    ({'base_frame': 'world', 'tip_link': 'tool0'}, "'world'"),
    ({'robot_description': shipped_urdf().replace('link="link1"', 'link="nowhere"', 1)},
     "unknown link 'nowhere'"),
])
def test_the_fake_arm_refuses_a_urdf_it_cannot_stand_for_with_the_reason(
        change: dict[str, Any], reason: str) -> None:
    given = {'robot_description': shipped_urdf(), **change}
    with pytest.raises(ValueError) as refused:
        FakeArmSettings.from_values(fake_arm_values(**given))
    assert str(refused.value).startswith('robot_description refused: ')
    assert reason in str(refused.value)
    assert '<robot' not in str(refused.value)  # the reason, not the document


def test_the_fake_arm_checks_base_frame_and_tip_link_only_when_both_are_set() -> None:
    settings = FakeArmSettings.from_values(fake_arm_values(
        robot_description=shipped_urdf(), base_frame='/base_link', tip_link='tool0'))
    assert settings.joint_names == ('joint1', 'joint2')
    with pytest.raises(ValueError, match='go together'):
        FakeArmSettings.from_values(fake_arm_values(robot_description=shipped_urdf(),
                                                    base_frame='base_link'))


def test_the_fake_arm_needs_one_initial_position_per_joint_of_the_urdf() -> None:
    with pytest.raises(ValueError, match='initial_positions'):
        FakeArmSettings.from_values(fake_arm_values(robot_description=shipped_urdf(),
                                                    initial_positions=[0.0, 0.0, 0.0]))
