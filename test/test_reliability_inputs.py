"""
Reliability, offline entry points: bad and extreme input to the planner, scenario files and CLI.

The input-validation matrix of issue 6 for everything that needs no ROS graph. Cases the other
test files already cover are not repeated here (test_scenario.py: the key-path matrix of
scenario values; test_cli.py: NaN clearance and start, unreachable or colliding target, start
in collision with a clearance, k < 0, bits 0 and 31, a negative seed, an unknown preset); this
file fills the gaps: empty arrays, infinities in every kind of field, obstacles exactly on a
link, 10,000 obstacles, coincident interior points (zero-length Hermite segments), k = 0,
population 1 and 2, bits 1 and 30, generations 0 and 1, a frame_id key, and odd flag values.
Every answer is either a clear error (exit status 2, one line naming the key, nothing on
stdout) or a plan whose feasible path passes the independent dense check; each test states the
outcome it expects (the seeded one where the GA decides).
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
import tracemalloc
from typing import Any

import numpy as np
from numpy.testing import assert_allclose
import pytest
from support.ros_checks import independent_violations
from trajga_ros.cli.main import main
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise
from trajga_ros.ga import PRESETS
from trajga_ros.planning import attempt, PathModel, plan, PlanningProblem
from trajga_ros.robot.two_link import collision
from trajga_ros.robot.two_link.collision import interval_safety_axis_first, Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

pytestmark = pytest.mark.timeout(120)

START, TARGET = (1.7, 0.8), (-1.8, 0.2)
#: The paper's arm and its configurations at the start and the target (elbow down).
ARM = TwoLinkArm()
Q_START = ARM.inverse(np.array(START))
Q_TARGET = ARM.inverse(np.array(TARGET))
#: A full-turn joint 1: the direct path from START to TARGET is then reachable.
WIDE_LIMITS = [[-math.pi, math.pi], [0.0, math.pi]]
FAST_GA = {'population_size': 24, 'generations': 20, 'seed': 1}
BASE = {
    'arm': {'link_lengths': [1.0, 1.0], 'joint_limits': [[0.0, math.pi], [0.0, math.pi]]},
    'start': list(START),
    'target': list(TARGET),
    'obstacles': [[-0.2, 1.5]],
    'clearance': 0.0,
    'ga': FAST_GA,
}


def arm_points(q: np.ndarray) -> dict[str, list[float]]:
    """Return the base, link midpoints, elbow and tip of the arm at ``q`` (m)."""
    base, elbow, tip = ARM.joint_positions(q)
    return {'base': base.tolist(), 'link1_middle': ((base + elbow) / 2).tolist(),
            'elbow': elbow.tolist(), 'link2_middle': ((elbow + tip) / 2).tolist(),
            'tip': tip.tolist()}


def write(tmp_path: Path, data: dict[str, Any] | str, name: str = 'case.yaml') -> Path:
    path = tmp_path / name
    # JSON is YAML (1.2) and dumps 10,000 obstacles in milliseconds.
    path.write_text(data if isinstance(data, str) else json.dumps(data), encoding='utf-8')
    return path


def changed(**changes: Any) -> dict[str, Any]:
    """Return the base scenario with top-level keys replaced; ``arm_*`` keys edit ``arm``."""
    data = copy.deepcopy(BASE)
    for key, value in changes.items():
        if key.startswith('arm_'):
            data['arm'][key[4:]] = value
        elif key.startswith('ga_'):
            data['ga'] = {**data['ga'], key[3:]: value}
        else:
            data[key] = value
    return data


def yaml_text(**lines: str) -> str:
    """Return the base scenario as YAML text with some top-level values written verbatim."""
    values = {'arm': '{link_lengths: [1.0, 1.0], joint_limits: [[0.0, 3.14159], '
                     '[0.0, 3.14159]]}',
              'start': '[1.7, 0.8]', 'target': '[-1.8, 0.2]', 'obstacles': '[[-0.2, 1.5]]',
              'ga': '{population_size: 24, generations: 20, seed: 1}', **lines}
    return ''.join(f'{key}: {value}\n' for key, value in values.items())


def run_cli(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    status = main(['plan', *args])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def check_refused(status: int, out: str, err: str, named: str) -> None:
    assert status == 2, err
    assert out == ''
    assert err.startswith('trajga: error: ') and err.count('\n') == 1, err
    assert named in err, err


def check_answered(status: int, out: str, data: dict[str, Any]) -> dict[str, Any]:
    """Check a plan's JSON: exit 0 with a path that passes the independent check, or 1."""
    result = json.loads(out)
    assert status == (0 if result['feasible'] else 1)
    if result['feasible']:
        q = np.array(result['joint_path'])
        arm = TwoLinkArm(np.array(data['arm']['link_lengths']),
                         np.array(data['arm']['joint_limits']))
        assert_allclose(arm.forward(q[[0, -1]]), [data['start'], data['target']], atol=1e-9)
        assert independent_violations(q, data.get('obstacles', []),
                                      data.get('clearance', 0.0)) == (0, 0)
    else:
        assert result['reason'] and result['joint_path'] == []
    return result


# --- scenario files through the command line: refused with the key named ------------------------

REFUSED_FILES = [
    # empty arrays
    ('empty_link_lengths', changed(arm_link_lengths=[]), 'arm.link_lengths'),
    ('empty_joint_limits', changed(arm_joint_limits=[]), 'arm.joint_limits'),
    ('empty_start', changed(start=[]), 'start'),
    ('empty_target', changed(target=[]), 'target'),
    ('empty_obstacle', changed(obstacles=[[]]), 'obstacles[0]'),
    ('empty_velocity_limits', changed(timing={'max_joint_velocity': []}),
     'timing.max_joint_velocity'),
    ('empty_search_bounds', changed(search_bounds=[]), 'search_bounds'),
    # NaN and infinities, as YAML writes them, in every kind of field
    ('inf_link_length', yaml_text(arm='{link_lengths: [.inf, 1.0], joint_limits: [[0, 3], '
                                      '[0, 3]]}'), 'arm.link_lengths[0]'),
    ('nan_joint_limit', yaml_text(arm='{link_lengths: [1.0, 1.0], joint_limits: [[0, .nan], '
                                      '[0, 3]]}'), 'arm.joint_limits[0][1]'),
    ('minus_inf_obstacle', yaml_text(obstacles='[[-.inf, 0.0]]'), 'obstacles[0][0]'),
    ('nan_mu', yaml_text(mu='.nan'), 'mu'),
    ('nan_crossover_rate', yaml_text(ga='{crossover_rate: .nan}'), 'ga.crossover_rate'),
    ('inf_acceleration_limit', yaml_text(timing='{max_joint_acceleration: .inf}'),
     'timing.max_joint_acceleration'),
    ('inf_planning_time', yaml_text(ga='{max_planning_time: .inf}'), 'ga.max_planning_time'),
    ('nan_as_a_word', yaml_text(start='[nan, 0.8]'), 'start[0]'),
    # the arm
    ('zero_link_length', changed(arm_link_lengths=[0.0, 1.0]), 'arm.link_lengths[0]'),
    ('negative_link_length', changed(arm_link_lengths=[1.0, -1.0]), 'arm.link_lengths[1]'),
    ('inverted_joint_limits', changed(arm_joint_limits=[[math.pi, 0.0], [0.0, math.pi]]),
     'arm.joint_limits[0]'),
    # GA settings at and beyond their limits
    ('population_1', changed(ga_population_size=1), 'ga.population_size'),
    ('generations_0', changed(ga_generations=0), 'ga.generations'),
    # the default preset keeps 2 elites: a population of 2 cannot combine with it
    ('population_2_default_preset', changed(ga_population_size=2), "preset 'default'"),
    # a scenario has no frame: it is always in the arm's base frame
    ('frame_id', changed(frame_id='map'), 'frame_id: unknown key'),
]


@pytest.mark.parametrize(('data', 'named'), [case[1:] for case in REFUSED_FILES],
                         ids=[case[0] for case in REFUSED_FILES])
def test_a_bad_scenario_file_exits_2_naming_the_key(capsys: pytest.CaptureFixture[str],
                                                    tmp_path: Path, data: Any,
                                                    named: str) -> None:
    check_refused(*run_cli(capsys, str(write(tmp_path, data)), '--json'), named)


# --- scenario files: endpoints that cannot be used --------------------------------------------

@pytest.mark.parametrize(('start', 'outcome'), [
    ((2.5, 0.0), Outcome.START_UNREACHABLE),       # beyond the reach
    ((1.7, -0.8), Outcome.START_UNREACHABLE),      # reachable only outside the joint limits
], ids=['beyond_reach', 'outside_joint_limits'])
def test_an_unusable_start_exits_2(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                   start: tuple[float, float], outcome: Outcome) -> None:
    path = write(tmp_path, changed(start=list(start)))
    check_refused(*run_cli(capsys, str(path), '--json'), outcome.value)


@pytest.mark.parametrize('where', sorted(arm_points(Q_START)))
def test_an_obstacle_exactly_on_the_arm_at_the_start_exits_2(
        capsys: pytest.CaptureFixture[str], tmp_path: Path, where: str) -> None:
    path = write(tmp_path, changed(obstacles=[arm_points(Q_START)[where]]))
    check_refused(*run_cli(capsys, str(path)), Outcome.START_IN_COLLISION.value)


# Not the base: link 1 always touches it, so the start is refused first.
@pytest.mark.parametrize('where', sorted(set(arm_points(Q_TARGET)) - {'base'}))
def test_an_obstacle_exactly_on_the_arm_at_the_target_is_goal_in_collision(where: str) -> None:
    """Clearance 0 still refuses distance 0: touching is a collision (the core API)."""
    problem = PlanningProblem(ARM, Scene(np.array([arm_points(Q_TARGET)[where]])),
                              np.array(START), np.array(TARGET))
    result = plan(problem, PRESETS['default'].with_overrides(**FAST_GA))
    assert result.outcome is Outcome.GOAL_IN_COLLISION, result.reason
    assert 'clearance 0.000 m' in result.reason and result.generations == 0


def test_an_obstacle_exactly_at_the_clearance_is_a_collision() -> None:
    """The boundary counts as a collision: a link at exactly the clearance is too close."""
    elbow, tip = ARM.joint_positions(Q_START)[1:]
    normal = np.array([-(tip - elbow)[1], (tip - elbow)[0]]) / np.linalg.norm(tip - elbow)
    obstacle = (elbow + tip) / 2 + 0.05 * normal
    problem = PlanningProblem(ARM, Scene(obstacle[None, :], 0.05), np.array(START),
                              np.array(TARGET), path_tolerance=0.0)
    result = plan(problem, PRESETS['default'].with_overrides(**FAST_GA))
    assert result.outcome is Outcome.START_IN_COLLISION


# --- scenario files: extreme values that are planned --------------------------------------------

def answered(capsys: pytest.CaptureFixture[str], tmp_path: Path, data: dict[str, Any],
             *args: str) -> dict[str, Any]:
    status, out, err = run_cli(capsys, str(write(tmp_path, data)), '--json', *args)
    assert err == ''
    return check_answered(status, out, data)


def test_10000_obstacles_beyond_the_reach_are_planned_around_quickly(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    angles = np.linspace(0.0, 2.0 * math.pi, 10_000, endpoint=False)
    far = np.stack([3.0 * np.cos(angles), 3.0 * np.sin(angles)], axis=1).round(6).tolist()
    result = answered(capsys, tmp_path, changed(obstacles=[[-0.2, 1.5], *far]))
    assert result['feasible']


def _below_the_x_axis(seed: int) -> list[list[float]]:
    """Return 10,000 obstacles within reach, below the x axis (where no path of the case goes)."""
    rng = np.random.default_rng(seed)
    radii = rng.uniform(0.2, 1.95, 10_000)
    angles = rng.uniform(math.radians(200), math.radians(340), 10_000)
    return np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1).round(6).tolist()


def test_10000_obstacles_within_reach_are_all_checked(capsys: pytest.CaptureFixture[str],
                                                      tmp_path: Path) -> None:
    """The obstacles below the x axis leave the paper's path above it: a plan is found."""
    data = changed(obstacles=[[-0.2, 1.5], *_below_the_x_axis(6)], clearance=0.01,
                   ga={'generations': 5, 'seed': 3, 'max_planning_time': 120.0})
    result = answered(capsys, tmp_path, data)
    assert result['outcome'] == 'succeeded', result['reason']
    assert result['stop_reason'] == 'generations'


def test_10000_obstacles_within_reach_are_answered_within_the_budget(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """
    Check 10,000 obstacles within reach of a scene without a path: the budget stops the GA.

    The paper's case 3 with joint 1 in [0, 180] deg has no collision-free path: whatever the
    machine's speed, the answer is timed_out, never a colliding path.
    """
    data = changed(obstacles=[[1.3, 0.7], *_below_the_x_axis(6)], clearance=0.01,
                   ga={'max_planning_time': 0.3, 'generations': 10**6, 'seed': 3,
                       'stagnation_generations': 0})
    result = answered(capsys, tmp_path, data)
    assert result['outcome'] == 'timed_out', result['reason']
    assert result['stop_reason'] == 'time' and result['generations'] >= 1


def test_duplicate_interior_points_zero_length_segments_are_planned(
        capsys: pytest.CaptureFixture[str], tmp_path: Path,
        monkeypatch: pytest.MonkeyPatch) -> None:
    """With 1 bit per coordinate, 5 interior points share the 4 corners of a small box."""
    # The GA alone: the coarse grid next to it and a GA of 3 points first have far better paths,
    # and the refinement would move the points off the box's corners.
    monkeypatch.setattr(attempt, 'COARSE_NODES', 0)
    monkeypatch.setattr(attempt, 'STAGED_POINTS', 8)
    monkeypatch.setattr(attempt, 'REFINE', False)
    # The obstacle blocks the straight joint motion, which would otherwise be the plan.
    data = changed(obstacles=[[-0.3, 1.82]], arm_joint_limits=WIDE_LIMITS, interior_points=5,
                   search_bounds=[[0.2, 0.3], [1.3, 1.4]],
                   ga={'bits': 1, 'population_size': 16, 'generations': 10, 'seed': 2})
    for preset in ('default', 'paper'):
        result = answered(capsys, tmp_path, data, '--preset', preset)
        points = np.array(result['interior_points']).round(9)
        assert len(np.unique(points, axis=0)) < len(points)  # some coincide
        assert result['feasible'], result['reason']  # the corners are all reachable
        t = np.array([point['t'] for point in result['trajectory']])
        assert np.all(np.diff(t) > 0) and np.all(np.isfinite(t))


def test_no_interior_points_plans_the_direct_path(capsys: pytest.CaptureFixture[str],
                                                  tmp_path: Path) -> None:
    data = changed(obstacles=[], arm_joint_limits=WIDE_LIMITS, interior_points=0)
    result = answered(capsys, tmp_path, data)
    assert result['feasible'] and result['interior_points'] == [] and result['generations'] == 1


def test_no_interior_points_around_an_obstacle_is_planned_by_the_joint_space_search(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """The direct Hermite path hits the obstacle: the joint-space grid's path is reported."""
    data = changed(interior_points=0)
    result = answered(capsys, tmp_path, data)
    assert result['outcome'] == 'succeeded' and result['interior_points'] == []
    assert independent_violations(np.array(result['joint_path']), data['obstacles'],
                                  data['clearance']) == (0, 0)


# The GA's outcome is that of the seed (FAST_GA's); with 1 bit every interior point is a corner
# of the search box, outside the reach, and a GA of 2 rarely finds a path: where it finds none,
# the joint-space search does, so every setting is planned.
@pytest.mark.parametrize(('ga', 'preset', 'outcome'), [
    ({'population_size': 2, 'generations': 20}, 'paper', 'succeeded'),
    ({'bits': 1, 'stagnation_generations': 0}, 'default', 'succeeded'),
    ({'bits': 30, 'stagnation_generations': 0}, 'default', 'succeeded'),
    ({'bits': 30}, 'paper', 'succeeded'),
    ({'generations': 1}, 'default', 'succeeded'),
    ({'generations': 1, 'population_size': 2, 'elitism': 1}, 'default', 'succeeded'),
], ids=['population_2_paper', 'bits_1', 'bits_30', 'bits_30_paper', 'generations_1',
        'generations_1_population_2'])
def test_ga_settings_at_their_limits_are_planned(capsys: pytest.CaptureFixture[str],
                                                 tmp_path: Path, ga: dict[str, Any],
                                                 preset: str, outcome: str) -> None:
    result = answered(capsys, tmp_path, changed(ga={**FAST_GA, **ga}), '--preset', preset)
    assert result['outcome'] == outcome, result['reason']
    assert result['generations'] == ga.get('generations', FAST_GA['generations'])


# --- command-line flags ---------------------------------------------------------------------

@pytest.mark.parametrize(('flags', 'named'), [
    (['--seed', 'nan'], '--seed'),
    (['--seed', 'inf'], '--seed'),
    (['--seed', '1.5'], '--seed'),
    (['--seed='], '--seed'),
    (['--preset='], '--preset'),
    (['--plot='], '--plot'),          # once wrote a hidden '.png' in the working directory
    (['--plot', ' '], '--plot'),
    (['--frobnicate'], 'unrecognized arguments'),
], ids=['seed_nan', 'seed_inf', 'seed_float', 'seed_empty', 'preset_empty', 'plot_empty',
        'plot_blank', 'unknown_flag'])
def test_a_bad_flag_exits_2_naming_it(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                      monkeypatch: pytest.MonkeyPatch, flags: list[str],
                                      named: str) -> None:
    monkeypatch.chdir(tmp_path)
    path = write(tmp_path, changed())
    check_refused(*run_cli(capsys, str(path), *flags), named)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['case.yaml']  # nothing written


def test_a_seed_beyond_64_bits_is_used_as_given(capsys: pytest.CaptureFixture[str],
                                                tmp_path: Path) -> None:
    result = answered(capsys, tmp_path, changed(), '--seed', str(2 ** 70))
    assert result['seed'] == 2 ** 70
    assert result['feasible'], result['reason']


# --- the core: memory with 10,000 obstacles, coincident interior points ---------------------

def test_10000_obstacles_near_the_arm_take_megabytes_not_gigabytes() -> None:
    """
    Regression: the continuous check once held obstacles x candidates x samples at once.

    That was 1 GB for the default preset's population, 3 GB for the paper's.
    """
    rng = np.random.default_rng(0)
    radii, angles = rng.uniform(0.2, 1.9, 10_000), rng.uniform(0.0, 2 * math.pi, 10_000)
    obstacles = np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)
    q = rng.uniform(0.0, math.pi, (2, 32, 41))  # joint-first: the default preset's population
    scene = Scene(obstacles, 0.02)
    tracemalloc.start()
    try:
        safe = interval_safety_axis_first(q, ARM.link_lengths, scene, 1e-3)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert safe.shape == (32, 40)
    assert peak < 64 * 2 ** 20, f'{peak / 2 ** 20:.0f} MB'


def test_the_obstacle_blocks_give_the_same_answer_as_one_block(
        monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(1)
    obstacles = rng.uniform(-2.0, 2.0, (300, 2))
    # 7 smooth joint paths of 40 small steps (joint-first), some of them near obstacles.
    steps = rng.uniform(-0.02, 0.02, (2, 7, 41))
    q = rng.uniform(0.0, math.pi, (2, 7, 1)) + np.cumsum(steps, axis=-1)
    scene = Scene(obstacles, 0.0)
    whole = interval_safety_axis_first(q, ARM.link_lengths, scene)
    assert 0 < whole.sum() < whole.size  # a mix of safe and unsafe intervals
    for size in (1, 77, 1 << 30):
        monkeypatch.setattr(collision, 'CHUNK_ELEMENTS', size)
        np.testing.assert_array_equal(interval_safety_axis_first(q, ARM.link_lengths, scene),
                                      whole)


@pytest.mark.parametrize('space', ['cartesian', 'polar'])
def test_coincident_knots_give_finite_paths_and_trajectories(space: str) -> None:
    """Interior points on the start, on the target and on each other: zero-length chords."""
    arm = TwoLinkArm(joint_limits=np.array(WIDE_LIMITS))
    problem = PlanningProblem(arm, Scene(np.array([[-0.2, 1.5]]), 0.02), np.array(START),
                              np.array(TARGET), interior_points=3)
    model = PathModel(problem, arm.inverse(np.array(START)), space)
    middle = [0.3, 1.6]
    values = np.array([[*START, *START, *START],
                       [*TARGET, *TARGET, *TARGET],
                       [*START, *TARGET, *TARGET],
                       [*middle, *middle, *middle],
                       [*START, *middle, *TARGET]])
    xy, q, valid = model.joint_paths(values, 40)
    cost, violation = model.evaluate(values)
    assert np.all(np.isfinite(xy)) and np.all(np.isfinite(cost)) and np.all(violation >= 0)
    # In (x, y) the curve through knots piled on the start bulges out beyond the reach next to
    # them (the unreachable samples are invalid); in polar coordinates it stays in the annulus.
    expected = [False, False, False, True, True] if space == 'cartesian' else [True] * 5
    assert valid.all(axis=1).tolist() == expected
    for i in range(len(values)):
        assert_allclose(xy[:, i, [0, -1]].T, [START, TARGET], atol=1e-9)
        if expected[i]:
            trajectory = time_parameterise(q[:, i].T, 1.0, 2.0)
            assert np.all(np.diff(trajectory.t) > 0)
            assert np.all(np.isfinite(trajectory.qd)) and np.all(np.isfinite(trajectory.qdd))
            assert_allclose(trajectory.qd[[0, -1]], 0.0, atol=1e-12)
