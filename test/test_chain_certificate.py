"""
The continuous certificate of chain segments, and ChainRobot's compiled paths against numpy.

Property: no certified segment holds a configuration closer than the clearance, found by dense
sampling with the numpy distances (many seeded random segments near obstacles, Panda, UR5 and a
planar chain). The compiled kernels give the numpy reference's distances and verdicts.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from trajga_ros.io.paths import config_path
from trajga_ros.robot.chain import certificate, collision
from trajga_ros.robot.chain.robot import ChainRobot
from trajga_ros.robot.obstacles import Obstacles

ROBOTS = str(config_path('robots'))
PLANAR = str(config_path('scenarios', 'planar_chains', 'robots'))
SPECS = {
    'panda': (f'{ROBOTS}/panda/panda.urdf', 'panda_link0', 'panda_hand',
              f'{ROBOTS}/panda/panda.srdf'),
    'ur5': (f'{ROBOTS}/ur5/ur5.urdf', 'offset_link', 'ee_link', f'{ROBOTS}/ur5/ur5.srdf'),
    'planar3': (f'{PLANAR}/example_planar3_000.urdf', 'base_link', 'tool0', None),
}


_FAST = {}
#: Segments per trial, (numpy, compiled), and dense samples per segment: fewer for the arms,
#: whose numpy reference costs ~75 ms a configuration (the compiled twin is held to it below).
SIZES = {'panda': (12, 60, 257), 'ur5': (8, 60, 257), 'planar3': (25, 150, 513)}


def fast_of(robot: ChainRobot) -> ChainRobot:
    """Return the compiled twin of a numpy robot (numba is a declared dependency)."""
    if id(robot) not in _FAST:
        _FAST[id(robot)] = (robot, ChainRobot(robot.model, robot.spheres, compiled=True))
    return _FAST[id(robot)][1]


@pytest.fixture(scope='module', params=sorted(SPECS))
def robots(request):
    source, base, tip, srdf = SPECS[request.param]
    loaded = ChainRobot.from_urdf(source, base, tip, srdf=srdf, compiled=False)
    # One covering, the coarse one: the certificate is the same for any covering, and the fine
    # one's thousands of spheres make the numpy reference too slow here (the two-level robot
    # is held to the exact meshes in test_chain_check_model.py).
    numpy_robot = ChainRobot(loaded.model, loaded.coarse, compiled=False)
    return request.param, numpy_robot, fast_of(numpy_robot)


def scene_near(robot: ChainRobot, rng: np.random.Generator) -> Obstacles:
    """Obstacles of every kind placed a few centimetres from the arm at random poses."""
    q = rng.uniform(robot.joint_limits[:, 0], robot.joint_limits[:, 1], (4, robot.dof))
    centres, radii, _ = robot.covering(q)
    moving = np.flatnonzero(robot.spheres.segment >= 1)  # never inside the base
    picks = rng.choice(moving, 4)
    anchor = centres[np.arange(4), picks] + rng.normal(size=(4, 3)) * 0.08
    return Obstacles(points=anchor[:1], sphere_centers=anchor[1:2], sphere_radii=np.array([0.03]),
                     box_centers=anchor[2:3], box_half_sizes=np.array([[0.05, 0.02, 0.08]]),
                     box_rotations=Rotation.random(1, random_state=int(rng.integers(99))
                                                   ).as_matrix(),
                     cylinder_centers=anchor[3:], cylinder_radii=np.array([0.02]),
                     cylinder_half_lengths=np.array([0.1]),
                     cylinder_rotations=np.eye(3)[None])


def random_segments(robot: ChainRobot, rng: np.random.Generator, count: int,
                    obstacles: Obstacles | None = None, free: float = -np.inf) -> np.ndarray:
    """Random segments (up to ~0.5 rad a joint) whose starts keep ``free`` (m) if given."""
    low, high = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    start = rng.uniform(low, high, (200 * count, robot.dof))
    if obstacles is not None:
        start = start[fast_of(robot).clearance(start, obstacles) > free]
    start = start[:count]
    end = np.clip(start + rng.normal(size=start.shape) * rng.uniform(0.02, 0.3,
                                                                    (len(start), 1)), low, high)
    return np.stack([start, end], axis=1)


@pytest.mark.parametrize('kind', ['numpy', 'compiled'])
def test_certified_segments_keep_the_clearance(robots, kind):
    name, robot, _ = robots
    checker = fast_of(robot)  # exact distances, equal to numpy's (test_compiled_matches_numpy)
    subject = robot if kind == 'numpy' else checker
    rng = np.random.default_rng(17)
    certified = refused = 0
    for trial in range(4):
        obstacles = scene_near(robot, rng)
        clearance = [0.0, 0.01, 0.03, 0.05][trial]
        by_numpy, by_kernels, samples = SIZES[name]
        segments = random_segments(robot, rng, by_numpy if kind == 'numpy' else by_kernels,
                                   obstacles, clearance + 0.005)
        verdict = subject.certify(segments, obstacles, clearance, max_depth=10)[:, 0]
        t = np.linspace(0.0, 1.0, samples)
        dense = segments[:, :1] + t[None, :, None] * (segments[:, 1:] - segments[:, :1])
        lowest = checker.clearance(dense[verdict], obstacles).min(axis=1, initial=np.inf)
        assert np.all(lowest >= clearance - 1e-12), name
        certified += int(verdict.sum())
        refused += int((~verdict).sum())
    # The property is not vacuous: both verdicts occur.
    assert certified > (1 if kind == 'numpy' else 10) and refused > 0


def test_end_inside_the_clearance_is_refused(robots):
    name, robot, _ = robots
    rng = np.random.default_rng(3)
    obstacles = scene_near(robot, rng)
    segments = random_segments(robot, rng, 80 if name == 'planar3' else 30)
    ends = fast_of(robot).clearance(segments, obstacles)
    verdict = robot.certify(segments, obstacles, 0.02)[:, 0]
    assert not np.any(verdict & (ends.min(axis=1) < 0.02))


def test_multi_step_paths_and_batch_shape(robots):
    _, robot, _ = robots
    rng = np.random.default_rng(4)
    obstacles = scene_near(robot, rng)
    low, high = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    paths = np.linspace(rng.uniform(low, high, (2, 3, robot.dof)),
                        rng.uniform(low, high, (2, 3, robot.dof)), 9, axis=2)
    verdict = robot.certify(paths, obstacles, 0.0)
    assert verdict.shape == (2, 3, 8)
    single = np.stack([robot.certify(paths[i, j], obstacles, 0.0)
                       for i in range(2) for j in range(3)]).reshape(2, 3, 8)
    assert np.array_equal(verdict, single)
    nan = paths.copy()
    nan[0, 0, 4, 0] = np.nan
    assert not robot.certify(nan, obstacles, 0.0)[0, 0, 3:5].any()


def test_compiled_matches_numpy(robots):
    name, robot, compiled = robots
    rng = np.random.default_rng(21)
    obstacles = scene_near(robot, rng)
    q = rng.uniform(robot.joint_limits[:, 0], robot.joint_limits[:, 1], (60, robot.dof))
    assert np.allclose(robot.distances(q, obstacles), compiled.distances(q, obstacles),
                       atol=1e-12)
    assert np.allclose(robot.clearance(q, obstacles), compiled.clearance(q, obstacles),
                       atol=1e-12)
    # With a cutoff the compiled clearance is a lower bound, exact below the cutoff.
    coarse = compiled.clearance(q, obstacles, clearance_cutoff=0.05)
    exact = robot.clearance(q, obstacles)
    assert np.all(coarse <= exact + 1e-12)
    assert np.allclose(coarse[exact < 0.05], exact[exact < 0.05], atol=1e-12)
    segments = random_segments(robot, rng, 40 if name == 'planar3' else 15, obstacles, 0.0)
    for clearance in (0.0, 0.02):
        reference = robot.certify(segments, obstacles, clearance, max_depth=6)
        table = compiled.bind(obstacles)
        exact = compiled._kernels.certify(segments, table, clearance, 6, cutoff=np.inf)
        assert np.array_equal(reference, exact)
        # The bounding spheres' lower bounds certify only what the reference does.
        pruned = compiled.certify(segments, obstacles, clearance, max_depth=6)
        assert not np.any(pruned & ~reference)


def test_reference_certificate_function_agrees_with_robot(robots):
    _, robot, _ = robots
    rng = np.random.default_rng(5)
    obstacles = scene_near(robot, rng)
    segments = random_segments(robot, rng, 20, obstacles, 0.01)
    direct = certificate.certify(robot.model, robot.spheres, segments, obstacles, 0.01, 6)
    assert np.array_equal(direct, robot.certify(segments, obstacles, 0.01, max_depth=6))


def test_colliding_pairs_name_links_and_obstacles():
    source, base, tip, srdf = SPECS['panda']
    robot = ChainRobot.from_urdf(source, base, tip, srdf=srdf, compiled=False)
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    position = robot.tip_position(q)
    obstacles = Obstacles(box_centers=position[None], box_half_sizes=np.array([[0.02] * 3]),
                          box_rotations=np.eye(3)[None])
    names = robot.colliding_pairs(q, obstacles)
    assert names and all(' - box 1' in n for n in names)
    assert any(n.startswith('panda_hand') or 'finger' in n for n in names)
    assert robot.colliding_pairs(q, Obstacles()) == []
    # Folded onto itself: a self pair is named.
    folded = np.array([0.0, 1.7, 0.0, -0.1, 0.0, 3.7, 0.0])
    if robot.clearance(folded, Obstacles()) < 0:
        assert any(' - panda_link' in n for n in robot.colliding_pairs(folded, Obstacles()))


def test_bind_caches_by_identity():
    source, base, tip, _ = SPECS['planar3']
    robot = ChainRobot.from_urdf(source, base, tip)
    obstacles = Obstacles(points=np.array([[0.5, 0.5, 0.0]]))
    assert robot.bind(obstacles) is robot.bind(obstacles)
    other = Obstacles(points=np.array([[0.5, 0.5, 0.0]]))
    assert robot.bind(other) is not robot.bind(obstacles) or robot.bind(other) is other


def test_levers_are_conservative_by_sampling(robots):
    """Each sphere moves at most its levers' bound over random segments (measured densely)."""
    _, robot, _ = robots
    rng = np.random.default_rng(9)
    segments = random_segments(robot, rng, 20)
    t = np.linspace(0, 1, 201)
    dense = segments[:, :1] + t[None, :, None] * (segments[:, 1:] - segments[:, :1])
    centres = collision.centers(robot.model, robot.spheres, dense)
    travelled = np.sum(np.linalg.norm(np.diff(centres, axis=1), axis=-1), axis=1)
    bound = collision.motion_bounds(robot.spheres, segments[:, 1] - segments[:, 0])
    assert np.all(travelled <= bound[:, :len(robot.spheres.radii)] + 1e-9)


def test_print_figures(robots):
    """Print (pytest -s) the covering per link and the compiled clearance's time."""
    name, robot, compiled = robots
    counts = np.bincount(robot.spheres.link, minlength=len(robot.link_names))
    print(f'\n{name}: {len(robot.spheres.radii)} spheres, {len(robot.spheres.pairs)} self pairs')
    for link, count in zip(robot.link_names, counts):
        print(f'  {link}: {count} spheres, bound {1e3 * robot.covering_bounds()[link]:.2f} mm')
    if compiled is not None:
        rng = np.random.default_rng(1)
        obstacles = scene_near(robot, rng)
        q = rng.uniform(robot.joint_limits[:, 0], robot.joint_limits[:, 1], (2000, robot.dof))
        compiled.clearance(q[:2], obstacles)
        started = time.perf_counter()
        compiled.clearance(q, obstacles)
        elapsed = (time.perf_counter() - started) / len(q)
        print(f'  clearance (compiled, exact): {1e6 * elapsed:.1f} us per configuration')
    assert len(counts) == len(robot.link_names)
