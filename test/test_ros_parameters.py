"""Tests of trajga_ros.ros.parameters: declarations, the shipped files, validation."""

from __future__ import annotations

import array
import math
import re
from typing import Any

import numpy as np
from numpy.testing import assert_array_equal
import pytest
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file
from trajga_ros.core.validate import FieldError
from trajga_ros.ga import PRESETS
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import scenario_from_dict, ScenarioError
from trajga_ros.ros.parameters import (
    defaults,
    FAKE_ARM_PARAMETERS,
    FakeArmSettings,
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
    ({'mu': 0.0}, 'mu'),
    ({'mu': 1.0}, 'mu'),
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
], ids=lambda value: '-'.join(value) if isinstance(value, dict) else None)
def test_bad_planner_values_are_refused_naming_the_parameter(change: dict[str, Any],
                                                             match: str) -> None:
    with pytest.raises(ValueError, match=match):
        PlannerSettings.from_values(values(**change))


@pytest.mark.parametrize('parameter, key, value', [
    ('clearance', 'clearance', -0.5),
    ('mu', 'mu', 1.0),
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
], ids=lambda value: '-'.join(value) if isinstance(value, dict) else None)
def test_bad_fake_arm_values_are_refused_naming_the_parameter(change: dict[str, Any],
                                                              match: str) -> None:
    with pytest.raises(ValueError, match=match):
        FakeArmSettings.from_values(values(FAKE_ARM_PARAMETERS, **change))
