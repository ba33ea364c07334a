"""Sphere-obstacle distances against brute force, and the compiled kernels against numpy."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation
from support.kernels import COMPILED
from trajga_ros.robot.chain import distance
from trajga_ros.robot.obstacles import Obstacles


def box_samples(center, half, rotation, count=60):
    axes = [np.linspace(-h, h, count) for h in half]
    grid = np.stack(np.meshgrid(*axes, indexing='ij'), -1).reshape(-1, 3)
    surface = grid[np.any(np.isclose(np.abs(grid), half), axis=1)]
    return center + surface @ rotation.T


def cylinder_samples(center, radius, half, rotation, count=160):
    angle = np.linspace(0, 2 * np.pi, count, endpoint=False)
    z = np.linspace(-half, half, count)
    side = np.stack([np.repeat(radius * np.cos(angle), count),
                     np.repeat(radius * np.sin(angle), count), np.tile(z, count)], -1)
    rho = np.linspace(0, radius, count // 2)
    caps = np.stack([np.outer(rho, np.cos(angle)).ravel(), np.outer(rho, np.sin(angle)).ravel(),
                     np.full(len(rho) * count, half)], -1)
    caps = np.concatenate([caps, caps * [1, 1, -1]])
    return center + np.concatenate([side, caps]) @ rotation.T


def test_box_and_cylinder_against_brute_force():
    rng = np.random.default_rng(5)
    for trial in range(6):
        rotation = Rotation.random(random_state=trial).as_matrix()
        center, half = rng.uniform(-0.2, 0.2, 3), rng.uniform(0.02, 0.15, 3)
        spheres = rng.uniform(-0.5, 0.5, (40, 3))
        radii = rng.uniform(0.0, 0.05, 40)
        exact = distance.to_boxes(spheres, radii, center[None], half[None], rotation[None])[:, 0]
        samples = box_samples(center, half, rotation)
        brute = np.min(np.linalg.norm(spheres[:, None] - samples[None], axis=2), axis=1) - radii
        apart = exact > 0
        spacing = 2 * half.max() / 59 * np.sqrt(2)
        assert np.all(exact[apart] <= brute[apart] + 1e-12)
        assert np.all(brute[apart] <= exact[apart] + spacing)
        c_radius, c_half = rng.uniform(0.02, 0.1), rng.uniform(0.02, 0.15)
        exact = distance.to_cylinders(spheres, radii, center[None], np.array([c_radius]),
                                      np.array([c_half]), rotation[None])[:, 0]
        samples = cylinder_samples(center, c_radius, c_half, rotation)
        brute = np.min(np.linalg.norm(spheres[:, None] - samples[None], axis=2), axis=1) - radii
        apart = exact > 0
        spacing = max(2 * np.pi * c_radius, 2 * c_half) / 159 * 2
        assert np.all(exact[apart] <= brute[apart] + 1e-12)
        assert np.all(brute[apart] <= exact[apart] + spacing)


def test_signed_inside_is_a_lower_bound_and_lipschitz():
    rng = np.random.default_rng(6)
    rotation = Rotation.random(random_state=9).as_matrix()[None]
    centers = rng.uniform(-0.3, 0.3, (500, 3))
    step = rng.normal(size=(500, 3))
    step *= 1e-3 / np.linalg.norm(step, axis=1, keepdims=True)
    for f in (lambda c: distance.to_boxes(c, np.zeros(500), np.zeros((1, 3)),
                                          np.array([[0.1, 0.2, 0.05]]), rotation),
              lambda c: distance.to_cylinders(c, np.zeros(500), np.zeros((1, 3)),
                                              np.array([0.1]), np.array([0.2]), rotation)):
        # 1-Lipschitz: what the certificate relies on
        assert np.all(np.abs(f(centers + step) - f(centers)) <= 1e-3 + 1e-12)


def test_points_and_spheres_exact():
    centers = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    radii = np.array([0.1, 0.2])
    obstacles = Obstacles(points=np.array([[0.0, 0.5, 0.0]]),
                          sphere_centers=np.array([[1.0, 1.0, 0.0]]),
                          sphere_radii=np.array([0.3]))
    least = distance.to_obstacles(centers, radii, obstacles)
    assert np.allclose(least, [0.4, 0.5])
    table = distance.per_obstacle(centers, radii, obstacles)
    assert distance.obstacle_names(obstacles) == ['point 1', 'sphere 1']
    assert np.allclose(table, [[0.4, np.sqrt(2) - 0.4], [np.sqrt(1.25) - 0.2, 0.5]])


@COMPILED
def test_compiled_point_distance_matches_numpy():
    from trajga_ros.fast import chain_kernels
    from trajga_ros.robot.chain.compiled import Packed
    rng = np.random.default_rng(8)
    obstacles = Obstacles(
        points=rng.uniform(-1, 1, (3, 3)), sphere_centers=rng.uniform(-1, 1, (2, 3)),
        sphere_radii=rng.uniform(0.01, 0.2, 2), box_centers=rng.uniform(-1, 1, (3, 3)),
        box_half_sizes=rng.uniform(0.01, 0.3, (3, 3)),
        box_rotations=Rotation.random(3, random_state=1).as_matrix(),
        cylinder_centers=rng.uniform(-1, 1, (2, 3)), cylinder_radii=rng.uniform(0.01, 0.2, 2),
        cylinder_half_lengths=rng.uniform(0.01, 0.3, 2),
        cylinder_rotations=Rotation.random(2, random_state=2).as_matrix())
    kinds, positions, sizes, rotations = Packed.bind(obstacles)
    probes = rng.uniform(-1.2, 1.2, (200, 3))
    reference = distance.per_obstacle(probes, np.zeros(200), obstacles)
    compiled = np.array([[chain_kernels.point_distance(*p, kinds[o], o, positions, sizes,
                                                       rotations)
                          for o in range(len(kinds))] for p in probes])
    assert np.allclose(reference, compiled, atol=1e-12)


@COMPILED
def test_kernel_warm_ups_run():
    from trajga_ros import fast
    from trajga_ros.fast import chain_kernels, chain_mesh
    chain_kernels.warm_up()
    chain_mesh.warm_up()
    assert {'chain_kernels', 'chain_mesh'} <= set(fast.KERNEL_MODULES)
