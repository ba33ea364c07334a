"""Tests of trajga_ros.io.scenario: the shipped files load, bad input is refused by key path."""

from __future__ import annotations

import copy
from dataclasses import fields
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.testing import assert_allclose
import pytest
from support.scenes import paper_one_obstacle_data
from trajga_ros.core.validate import FieldError
from trajga_ros.ga import GAConfig, PRESETS
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario, scenario_from_dict, ScenarioError
from trajga_ros.planning import PlanningProblem
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

SHIPPED = sorted(config_path('scenarios').glob('*.yaml'))
PAPER_CASES = {'paper_one_obstacle_neg', 'paper_one_obstacle_pos', 'paper_four_obstacles',
               'paper_near_start', 'paper_near_start_strict'}
DELETE = object()


def base_data() -> dict[str, Any]:
    """Return a valid scenario with every key the interface fixes."""
    return paper_one_obstacle_data('base', {})


def edited(path: tuple[str, ...], value: Any) -> dict[str, Any]:
    """Return the base scenario with the value at ``path`` replaced (or deleted: DELETE)."""
    data = copy.deepcopy(base_data())
    parent = data
    for key in path[:-1]:
        parent = parent.setdefault(key, {})
    if value is DELETE:
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
    return data


def write(tmp_path: Path, text: str, name: str = 'scenario.yaml') -> Path:
    path = tmp_path / name
    path.write_text(text, encoding='utf-8')
    return path


@pytest.mark.parametrize('path', SHIPPED, ids=[path.stem for path in SHIPPED])
def test_shipped_scenario_loads(path: Path) -> None:
    scenario = load_scenario(path)
    assert scenario.name == path.stem
    assert scenario.source == str(path)
    assert_allclose(scenario.problem.start, [1.7, 0.8])
    assert_allclose(scenario.problem.target, [-1.8, 0.2])
    assert_allclose(scenario.problem.arm.link_lengths, [1.0, 1.0])
    assert scenario.problem.interior_points in (2, 3)
    for preset in PRESETS:
        assert scenario.ga_config(preset) == PRESETS[preset]


def test_every_paper_case_is_shipped() -> None:
    assert PAPER_CASES <= {path.stem for path in SHIPPED}


def test_defaults_of_optional_keys() -> None:
    data = base_data()
    for key in ('name', 'obstacles', 'clearance', 'mu', 'interior_points', 'ga'):
        del data[key]
    scenario = scenario_from_dict(data, default_name='fallback')
    problem = scenario.problem
    assert scenario.name == 'fallback'
    assert problem.scene.obstacles.shape == (0, 2)
    assert problem.scene.clearance == 0.0
    assert problem.mu == 0.5
    assert problem.interior_points == 2
    assert problem.steps == 40
    assert problem.arm.elbow == 'down'
    assert problem.search_bounds is None
    assert_allclose(problem.max_velocity, [1.0, 1.0])
    assert_allclose(problem.max_acceleration, [2.0, 2.0])
    assert scenario.ga_config('default') == PRESETS['default']


def test_optional_keys_reach_the_problem() -> None:
    data = base_data()
    data['arm']['elbow'] = 'up'
    data['arm']['joint_limits'] = [[-math.pi, math.pi], [-math.pi, 0.0]]
    data.update(steps=30, clearance=0.05, mu=0.3, interior_points=0,
                timing={'max_joint_velocity': [0.5, 0.8], 'max_joint_acceleration': 3},
                search_bounds=[[-2, 2], [0, 2]])
    problem = scenario_from_dict(data).problem
    assert problem.arm.elbow == 'up'
    assert problem.steps == 30
    assert problem.scene.clearance == 0.05
    assert problem.mu == 0.3
    assert problem.interior_points == 0
    assert_allclose(problem.max_velocity, [0.5, 0.8])
    assert_allclose(problem.max_acceleration, [3.0, 3.0])
    assert_allclose(problem.search_bounds, [[-2.0, 2.0], [0.0, 2.0]])
    assert_allclose(problem.scene.obstacles, [[-0.2, 1.5]])


GA_BAD = [
    ('bits', 0), ('bits', 31), ('bits', 12.0), ('bits', True), ('bits', '12'),
    ('population_size', 1), ('generations', 0), ('crossover_rate', 1.5),
    ('crossover_rate', -0.1), ('mutation_rate', math.nan), ('selection', 'wheel'),
    ('selection_pressure', 25.0), ('tournament_size', 1), ('crossover', 'two_point'),
    ('elitism', -1), ('gray_code', 1), ('stagnation_generations', -1),
    ('max_planning_time', 0.0), ('max_planning_time', math.inf), ('seed', -1),
    ('seed', 'abc'), ('seed', 1.5),
]

BAD = [
    # unknown keys, at every level
    (('colour',), 'red', 'colour'),
    (('arm', 'lenghts'), [1.0, 1.0], 'arm.lenghts'),
    (('ga', 'populaton_size'), 24, 'ga.populaton_size'),
    (('timing', 'max_velocity'), 1.0, 'timing.max_velocity'),
    # missing required keys
    (('start',), DELETE, 'start'),
    (('target',), DELETE, 'target'),
    (('arm',), DELETE, 'arm'),
    (('arm', 'link_lengths'), DELETE, 'arm.link_lengths'),
    (('arm', 'joint_limits'), DELETE, 'arm.joint_limits'),
    # positions: type, length, NaN, inf, bool
    (('start',), 'origin', 'start'),
    (('start',), [1.0], 'start'),
    (('start',), [1.7, 0.8, 0.0], 'start'),
    (('start',), [math.nan, 0.8], 'start[0]'),
    (('target',), [-1.8, math.inf], 'target[1]'),
    (('start',), [True, 0.8], 'start[0]'),
    (('start',), None, 'start'),
    # the arm
    (('arm',), [1.0, 1.0], 'arm'),
    (('arm', 'link_lengths'), [1.0, -1.0], 'arm.link_lengths[1]'),
    (('arm', 'link_lengths'), [0.0, 1.0], 'arm.link_lengths[0]'),
    (('arm', 'link_lengths'), [1.0, 1.0, 1.0], 'arm.link_lengths'),
    (('arm', 'joint_limits'), [[3.0, 0.0], [0.0, 3.0]], 'arm.joint_limits[0]'),
    (('arm', 'joint_limits'), [[0.0, 3.0], [1.0, 1.0]], 'arm.joint_limits[1]'),
    (('arm', 'joint_limits'), [[0.0, 3.0]], 'arm.joint_limits'),
    (('arm', 'joint_limits'), [[0.0, 3.0], [0.0, math.nan]], 'arm.joint_limits[1][1]'),
    (('arm', 'joint_limits'), [[0.0, 3.0], [0.0, 1.0, 2.0]], 'arm.joint_limits[1]'),
    (('arm', 'elbow'), 'sideways', 'arm.elbow'),
    # the scene
    (('obstacles',), [[1.0]], 'obstacles[0]'),
    (('obstacles',), [[-0.2, 1.5], [math.nan, 1.0]], 'obstacles[1][0]'),
    (('obstacles',), None, 'obstacles'),
    (('obstacles',), {'x': 1.0}, 'obstacles'),
    (('clearance',), -0.1, 'clearance'),
    (('clearance',), '0.1', 'clearance'),
    (('clearance',), math.inf, 'clearance'),
    # the objective and the sampling
    (('mu',), -0.1, 'mu'),
    (('mu',), 1.5, 'mu'),
    (('mu',), True, 'mu'),
    (('mu',), math.nan, 'mu'),
    (('interior_points',), -1, 'interior_points'),
    (('interior_points',), 2.0, 'interior_points'),
    (('interior_points',), True, 'interior_points'),
    (('steps',), 0, 'steps'),
    (('steps',), 2.5, 'steps'),
    # the optional extras
    (('timing',), 1.0, 'timing'),
    (('timing', 'max_joint_velocity'), [1.0, 0.0], 'timing.max_joint_velocity[1]'),
    (('timing', 'max_joint_acceleration'), -2.0, 'timing.max_joint_acceleration'),
    (('timing', 'max_joint_velocity'), [1.0, 1.0, 1.0], 'timing.max_joint_velocity'),
    (('search_bounds',), [[1.0, -1.0], [0.0, 2.0]], 'search_bounds[0]'),
    (('search_bounds',), [[-2.0, 2.0]], 'search_bounds'),
    (('search_bounds',), None, 'search_bounds'),
    (('name',), 3, 'name'),
    (('name',), '', 'name'),
    # the GA overrides
    (('ga',), [24], 'ga'),
    (('ga',), None, 'ga'),
    *((('ga', name), value, f'ga.{name}') for name, value in GA_BAD),
]


@pytest.mark.parametrize(('path', 'value', 'key'), BAD,
                         ids=[f'{key}={value!r}' for _, value, key in BAD])
def test_bad_value_is_refused_naming_the_key(path: tuple[str, ...], value: Any,
                                             key: str) -> None:
    with pytest.raises(ScenarioError) as caught:
        scenario_from_dict(edited(path, value), source='bad.yaml')
    assert caught.value.key == key
    assert str(caught.value).startswith(f'bad.yaml: {key}: ')
    assert isinstance(caught.value, ValueError)


def test_message_gives_the_range_and_the_value() -> None:
    with pytest.raises(ScenarioError) as caught:
        scenario_from_dict(edited(('ga', 'bits'), 0))
    message = str(caught.value)
    assert message.startswith('<dict>: ga.bits: must be ')
    assert '1..30' in message
    assert message.endswith(', got 0')


@pytest.mark.parametrize(('path', 'value', 'build'), [
    (('clearance',), -1, lambda: Scene(np.zeros((0, 2)), -1)),
    (('ga', 'bits'), 0, lambda: GAConfig(bits=0)),
    (('mu',), 1.5, lambda: PlanningProblem(TwoLinkArm(), Scene([]), [1.7, 0.8], [-1.8, 0.2],
                                           mu=1.5)),
], ids=['clearance', 'ga.bits', 'mu'])
def test_the_scenario_and_the_core_state_a_rule_alike(path: tuple[str, ...], value: Any,
                                                      build: Any) -> None:
    """One rule, one message: the file names the key path, the core its argument."""
    with pytest.raises(ScenarioError) as from_file:
        scenario_from_dict(edited(path, value))
    with pytest.raises(FieldError) as from_core:
        build()
    assert from_file.value.problem == from_core.value.problem
    assert from_file.value.problem.endswith(f', got {value}')


def test_unknown_key_suggests_the_close_one() -> None:
    with pytest.raises(ScenarioError, match="did you mean 'population_size'"):
        scenario_from_dict(edited(('ga', 'populaton_size'), 24))


def test_top_level_must_be_a_mapping() -> None:
    with pytest.raises(ScenarioError, match='must be a mapping'):
        scenario_from_dict([1, 2])


def test_ga_overrides_reach_the_config() -> None:
    overrides = {'population_size': 24, 'generations': 20, 'bits': 10, 'seed': 7,
                 'mutation_rate': 0.01, 'gray_code': False}
    scenario = scenario_from_dict(edited(('ga',), overrides))
    for preset, base in PRESETS.items():
        config = scenario.ga_config(preset)
        for f in fields(GAConfig):
            expected = overrides.get(f.name, getattr(base, f.name))
            assert getattr(config, f.name) == expected, (preset, f.name)
    assert scenario.ga_config('paper', seed=3).seed == 3


def test_every_ga_field_can_be_overridden() -> None:
    values = {f.name: getattr(PRESETS['default'], f.name) for f in fields(GAConfig)}
    values['seed'] = 11
    scenario = scenario_from_dict(edited(('ga',), values))
    assert scenario.ga_config('paper') == GAConfig(**values)


def test_overrides_that_clash_with_a_preset() -> None:
    scenario = scenario_from_dict(edited(('ga',), {'population_size': 2}))
    assert scenario.ga_config('paper').population_size == 2
    with pytest.raises(ScenarioError) as caught:
        scenario.ga_config('default')  # its elitism of 2 needs a larger population
    assert caught.value.key == 'ga'
    with pytest.raises(ScenarioError, match='ga.elitism'):
        scenario_from_dict(edited(('ga',), {'population_size': 4, 'elitism': 4}))
    with pytest.raises(ValueError, match='unknown preset'):
        scenario.ga_config('fastest')


def test_file_with_yaml_1_2_numbers(tmp_path: Path) -> None:
    text = Path(SHIPPED[0]).read_text(encoding='utf-8') + 'steps: 40\nga: {mutation_rate: 5e-3}\n'
    text = text.replace('clearance: 0.0', 'clearance: 1.0e-3')
    scenario = load_scenario(write(tmp_path, text))
    assert scenario.problem.scene.clearance == pytest.approx(1e-3)
    assert scenario.ga_config('paper').mutation_rate == pytest.approx(5e-3)


@pytest.mark.parametrize(('text', 'message'), [
    ('', 'empty'),
    ('# only a comment\n', 'empty'),
    ('arm: [1, 2\n', 'YAML error at line 2'),
    ('name: a\nname: b\n', "duplicate key 'name'"),
    ('- 1\n- 2\n', 'must be a mapping'),
    ('arm: {link_lengths: [1, 1], joint_limits: [[0, 3], [0, 3]]}\nstart: [.nan, 0]\n'
     'target: [1, 1]\n', 'start[0]: must be a finite number, got nan'),
    ('arm: {link_lengths: [1, 1], joint_limits: [[0, 3], [0, 3]]}\nstart: [1, 0]\n'
     'target: [1, 1]\nclearance: .inf\n', 'clearance'),
])
def test_bad_file_is_refused(tmp_path: Path, text: str, message: str) -> None:
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert str(caught.value).startswith(f'{path}: ')
    assert message in str(caught.value)
    assert '\n' not in str(caught.value)


def test_missing_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match='cannot read the scenario file'):
        load_scenario(tmp_path / 'absent.yaml')


def test_problem_arrays_are_float() -> None:
    data = edited(('start',), [1, 1])
    data['obstacles'] = []
    problem = scenario_from_dict(data).problem
    assert problem.start.dtype == np.float64
    assert problem.scene.obstacles.shape == (0, 2)
