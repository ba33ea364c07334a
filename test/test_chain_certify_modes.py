"""
The compiled certificate's shortcuts against the numpy reference: adaptive cutoffs and spans.

The adaptive cutoffs (a sample's coarse value at least ``c + min(M, CAP)`` stands) and the
entry-wise halving give the reference's verdicts on short segments, never more beyond; the
span mode (from both ends to the first refusal)
gives the full verdicts outside the refused span and False inside it; the joint-space model's
split pieces certify only segments that keep the clearance (dense sampling). Seeded random
segments and paths near obstacles, on the Panda and a planar chain.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_chain_certificate import fast_of, random_segments, scene_near, SPECS
from trajga_ros.planning.joint_space import JointSpaceProblem
from trajga_ros.planning.joint_space.model import HermiteJointModel
from trajga_ros.robot.chain.robot import ChainRobot
from trajga_ros.robot.obstacles import Obstacles


@pytest.fixture(scope='module', params=['panda', 'planar3'])
def robots(request):
    source, base, tip, srdf = SPECS[request.param]
    loaded = ChainRobot.from_urdf(source, base, tip, srdf=srdf, compiled=False)
    # One covering, the coarse one (as test_chain_certificate.py: the fine one's thousands of
    # spheres make the numpy reference too slow; the kernels are the same for any covering).
    numpy_robot = ChainRobot(loaded.model, loaded.coarse, compiled=False)
    return request.param, numpy_robot, fast_of(numpy_robot)


def free_scene(robot: ChainRobot, rng: np.random.Generator, count: int, steps: int
               ) -> tuple[Obstacles, np.ndarray]:
    """
    Draw a scene near the arm with ``count`` free random starts, and paths from them.

    Paths ``(count, steps + 1, n)``: each start, then a random walk of small steps.
    """
    low, high = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    for _ in range(20):
        obstacles = scene_near(robot, rng)
        start = rng.uniform(low, high, (100 * count, robot.dof))
        start = start[fast_of(robot).clearance(start, obstacles) > 0.0][:count, None]
        if len(start) == count:
            break
    assert len(start) == count, 'no scene with enough free starts'
    walk = np.cumsum(rng.normal(size=(count, steps, robot.dof)) * 0.08, axis=1)
    return obstacles, np.clip(np.concatenate([start, start + walk], axis=1), low, high)


def test_adaptive_cutoffs_give_the_reference_verdicts(robots):
    name, robot, compiled = robots
    rng = np.random.default_rng(31)
    agree = total = 0
    for clearance in (0.0, 0.005):  # the Panda's own links keep ~1 cm at most
        obstacles = scene_near(robot, rng)
        segments = random_segments(robot, rng, 40 if name == 'planar3' else 12, obstacles,
                                   clearance)
        reference = robot.certify(segments, obstacles, clearance, max_depth=6)
        adaptive = compiled.certify(segments, obstacles, clearance, max_depth=6)
        # Never more than the reference; and no less where the motion stays under the cap
        # (a coarse value >= c + M never fails), nearly never beyond it.
        assert not np.any(adaptive & ~reference)
        agree += int(np.sum(adaptive == reference))
        total += reference.size
        assert reference.any()
        short = segments[:, :1] + 0.02 * (segments[:, 1:] - segments[:, :1])
        assert np.array_equal(robot.certify(short, obstacles, clearance, max_depth=6),
                              compiled.certify(short, obstacles, clearance, max_depth=6))
    assert agree >= 0.9 * total


def test_span_gives_the_full_verdicts_outside_the_refused_span(robots):
    name, robot, compiled = robots
    rng = np.random.default_rng(32)
    obstacles, paths = free_scene(robot, rng, 24, 12)
    full = compiled.certify(paths, obstacles, 0.0)
    span = compiled.certify(paths, obstacles, 0.0, span=True)
    refused = 0
    for whole, part in zip(full, span):
        bad = np.flatnonzero(~whole)
        if not len(bad):
            assert part.all()
            continue
        refused += 1
        expected = whole.copy()
        expected[bad[0]:bad[-1] + 1] = False
        assert np.array_equal(part, expected)
    assert 0 < refused < len(paths)
    # The numpy reference has no span mode: it certifies every segment.
    assert np.array_equal(robot.certify(paths[:2], obstacles, 0.0, max_depth=4, span=True),
                          robot.certify(paths[:2], obstacles, 0.0, max_depth=4))


def test_model_pieces_certify_only_free_segments(robots):
    name, robot, compiled = robots
    rng = np.random.default_rng(33)
    obstacles, paths = free_scene(robot, rng, 30, 8)
    start, goal = rng.uniform(robot.joint_limits[:, 0], robot.joint_limits[:, 1],
                              (2, robot.dof))
    problem = JointSpaceProblem(compiled, obstacles, start, goal, clearance=0.0, steps=8)
    model = HermiteJointModel(problem, problem.start, problem.goal, 0.0)
    verdict = model.certify(paths)
    assert verdict.shape == (30, 8)
    t = np.linspace(0.0, 1.0, 129)[:, None]
    certified = 0
    for path, ok in zip(paths, verdict):
        for a, b in zip(path[:-1][ok], path[1:][ok]):
            assert compiled.clearance(a + t * (b - a), obstacles).min() >= -1e-12
            certified += 1
    assert certified > 0


@pytest.fixture(scope='module')
def two_level_panda():
    """Load the shipped Panda as the planner builds it: both coverings, compiled."""
    source, base, tip, srdf = SPECS['panda']
    robot = ChainRobot.from_urdf(source, base, tip, srdf=srdf, compiled=True)
    assert robot.coarse is not None
    return robot


def test_two_level_span_is_whole_exactly_when_the_full_certificate_is(two_level_panda):
    robot = two_level_panda
    rng = np.random.default_rng(33)
    obstacles, paths = free_scene(robot, rng, 24, 16)
    for clearance in (0.0, 0.01):
        full = robot.certify(paths, obstacles, clearance)
        span = robot.certify(paths, obstacles, clearance, span=True)
        assert not np.any(span & ~full)  # span mode certifies nothing the full one refuses
        assert np.array_equal(span.all(axis=-1), full.all(axis=-1))
        # Paths that are whole only thanks to the fine covering: the segments the coarse one
        # refuses and the fine one takes, cut in four (span mode must go past the coarse
        # refusals, from both ends and in the middle).
        coarse = ChainRobot(robot.model, robot.coarse, compiled=True)
        rows, cols = np.nonzero(full & ~coarse.certify(paths, obstacles, clearance))
        a, b = paths[rows, cols], paths[rows, cols + 1]
        pieces = a[:, None] + np.linspace(0.0, 1.0, 5)[None, :, None] * (b - a)[:, None]
        whole = robot.certify(pieces, obstacles, clearance).all(axis=-1)
        rescued = whole & ~coarse.certify(pieces, obstacles, clearance).all(axis=-1)
        assert rescued.any()
        assert np.array_equal(robot.certify(pieces, obstacles, clearance, span=True)
                              .all(axis=-1), whole)
