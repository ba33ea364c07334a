"""
The memetic search of the ``default`` preset: its seeds, when the grid runs, the polish.

The pipeline's speed is measured by ``benchmarks/profile.py`` and ``trajga bench``, not here;
these tests pin what each piece must do: detours become the same interior points as
``PathModel.values_along`` gives, the polish never makes a candidate worse or infeasible (and
compiled and numpy polish and compass search take the same steps), a free straight joint
motion is reported after one generation, and the grid runs first exactly where the smooth model
is known to be weak.
"""

import dataclasses

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from support.kernels import COMPILED
from support.plans import assert_valid_plan
from trajga_ros.ga import PRESETS, run_ga
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario
from trajga_ros.planning import joint_paths, memetic, plan, refine
from trajga_ros.planning.model import PathModel
from trajga_ros.planning.problem import end_configurations
from trajga_ros.robot.two_link.collision import Scene


def _case(name):
    problem = load_scenario(config_path('scenarios', f'{name}.yaml')).problem
    _, _, starts, targets = end_configurations(problem)
    return problem, starts[0], targets[0]


def _box(problem):
    bounds = problem.arm.workspace_bounds()
    return (np.tile(bounds[:, 0], problem.interior_points),
            np.tile(bounds[:, 1], problem.interior_points))


@pytest.mark.parametrize('name', ['paper_four_obstacles', 'paper_near_start'])
def test_detours_give_the_interior_points_values_along_gives(name):
    problem, q_start, q_target = _case(name)
    model = PathModel(problem, q_start, 'polar', q_target)
    paths = joint_paths.detours(problem, q_start, q_target)
    assert all(path.shape == (4, 2) for path in paths)
    assert all(np.all(problem.arm.within_limits(path)) for path in paths)
    assert_array_equal([path[0] for path in paths], [q_start] * len(paths))
    expected = np.array([model.values_along(path) for path in paths])
    assert_allclose(joint_paths.points_along(problem, np.array(paths)), expected, atol=1e-12)


def _ga_candidates(name, seed):
    problem, q_start, q_target = _case(name)
    model = PathModel(problem, q_start, 'polar', q_target)
    box = _box(problem)
    config = PRESETS['default'].with_overrides(seed=seed, generations=8)
    ga = run_ga(model.evaluate, *box, config, kernel=model.kernel_spec(),
                seeds=memetic.seed_pool(model, [np.stack([q_start, q_target])],
                                        np.array(joint_paths.detours(problem, q_start,
                                                                     q_target))))
    feasible = ga.candidate_violations == 0
    return model, box, ga.candidates[feasible][:2], ga.candidate_costs[feasible][:2]


@pytest.mark.parametrize('seed', range(3))
@pytest.mark.parametrize('name', ['paper_one_obstacle_neg', 'paper_four_obstacles'])
def test_the_polish_never_makes_a_candidate_worse_or_infeasible(name, seed):
    model, box, starts, costs = _ga_candidates(name, seed)
    assert len(starts)
    values, polished, scored, iterations = refine.polish(
        model, starts, costs, box, rng=np.random.default_rng(seed), iterations=20)
    assert np.all(polished <= costs) and scored > 0 and 1 <= iterations <= 20
    cost, violation = model.evaluate(values)
    assert_array_equal(violation, 0.0)
    assert_allclose(cost, polished, rtol=1e-12)
    assert np.all(values >= box[0]) and np.all(values <= box[1])
    assert polished.min() < costs.min()     # 8 generations leave room: it does improve


@COMPILED
@pytest.mark.parametrize('seed', range(3))
def test_compiled_and_numpy_polish_take_the_same_steps(seed):
    model, box, starts, costs = _ga_candidates('paper_near_start', seed)
    compiled = refine.polish(model, starts, costs, box, rng=np.random.default_rng(seed))
    model.compiled = False
    reference = refine.polish(model, starts, costs, box, rng=np.random.default_rng(seed))
    assert compiled[2:] == reference[2:]
    assert_allclose(compiled[0], reference[0], atol=1e-12)
    assert_allclose(compiled[1], reference[1], rtol=1e-12)


@COMPILED
@pytest.mark.parametrize('seed', range(3))
@pytest.mark.parametrize('name', ['paper_four_obstacles', 'paper_near_start'])
def test_compiled_and_numpy_compass_search_take_the_same_steps(name, seed):
    model, box, starts, costs = _ga_candidates(name, seed)
    for limits in (box, None):
        compiled = refine.refine(model, starts[0], float(costs[0]), limits)
        model.compiled = False
        reference = refine.refine(model, starts[0], float(costs[0]), limits)
        model.compiled = True
        assert compiled[1] < costs[0]                    # it did move: the steps are compared
        assert_allclose(compiled[0], reference[0], atol=1e-12)
        assert_allclose(compiled[1], reference[1], rtol=1e-12)


@COMPILED
def test_the_compiled_searches_refuse_arrays_they_were_not_compiled_for():
    from trajga_ros.fast import polish_kernel
    from trajga_ros.fast.interface import KernelArgumentError

    model, box, starts, costs = _ga_candidates('paper_near_start', 0)
    size = starts.shape[1]
    lower, upper = np.zeros(size), np.ones(size)
    steps = polish_kernel.PolishSteps(0.1, 0.01, True, 2.0, 0.5, 0.2, 0.5, 1e-3, 5)
    with pytest.raises(KernelArgumentError, match='normals'):
        polish_kernel.polish(starts=starts, costs=costs, lower=lower, upper=upper, clip=True,
                             normals=np.zeros((3, len(starts), 2, size + 1)), steps=steps,
                             spec=model.kernel_spec())
    with pytest.raises(KernelArgumentError, match='upper'):
        polish_kernel.compass(start=starts[0], cost=float(costs[0]), lower=lower,
                              upper=np.ones(size, dtype=np.float32), clip=True, first=0.1,
                              last=0.01, iterations=3, spec=model.kernel_spec())
    with pytest.raises(TypeError, match='ScoreSpec'):
        polish_kernel.compass(start=starts[0], cost=float(costs[0]), lower=lower,
                              upper=upper, clip=True, first=0.1, last=0.01, iterations=3,
                              spec=tuple(model.kernel_spec()))


def test_a_free_straight_joint_motion_is_reported_after_one_generation():
    problem, _, _ = _case('paper_one_obstacle_neg')
    free = dataclasses.replace(problem, scene=Scene(np.zeros((0, 2)), 0.0))
    result = plan(free, PRESETS['default'].with_overrides(seed=1))
    assert result.feasible and result.path_source == 'straight_joint_motion'
    assert result.generations == 1 and result.evaluations <= 24       # one generation only
    assert_valid_plan(free, result)
    # The paper's algorithm runs its GA whatever: the same path, found after it.
    paper = plan(free, PRESETS['paper'].with_overrides(seed=1, generations=3))
    assert paper.path_source == 'straight_joint_motion' and paper.generations == 3
    assert paper.cost == pytest.approx(result.cost)


def test_the_grid_runs_first_only_where_the_smooth_model_is_weak():
    problem, q_start, q_target = _case('paper_four_obstacles')

    def weak(changed, q0=q_start, q1=q_target):
        return memetic.smooth_model_is_weak(PathModel(changed, q0, 'polar', q1), q0, q1)

    assert not weak(problem)
    assert weak(dataclasses.replace(problem, steps=5))
    assert weak(dataclasses.replace(problem, interior_points=1))
    assert weak(dataclasses.replace(problem, interior_points=5))
    assert weak(dataclasses.replace(problem, scene=Scene(problem.scene.obstacles, 0.1)))
    on_limit = np.array([0.0, q_start[1]])
    assert weak(problem, q0=on_limit)
    stretched = np.array([q_start[0], 0.1])
    assert weak(problem, q0=stretched)
