"""
The sphere covering of a link: it holds the geometry, and its stated bound holds.

Checks independent of the fitting code: every triangle has a sphere holding its three vertices
(the proof), dense surface samples (``trimesh``) lie in the union, and points of the union
outside the solid (signed ray crossings, written here) are within the bound of the mesh (``coal``'s
distances, else brute force).
"""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from support.kernels import COMPILED
from trajga_ros.io.paths import config_path
from trajga_ros.robot.chain import cover_sets, covering, meshes, urdf
from trajga_ros.robot.chain.cache import cover_element, EDGE

ROBOTS = str(config_path('robots'))
IDENTITY = np.eye(4)


def mesh_geometry(path: str) -> urdf.Geometry:
    return urdf.Geometry('mesh', IDENTITY, (1.0, 1.0, 1.0), f'{ROBOTS}/{path}')


CASES = {
    'panda_link1': mesh_geometry('panda/meshes/collision/link1.obj'),
    'panda_hand': mesh_geometry('panda/meshes/collision/hand.obj'),
    'panda_finger': mesh_geometry('panda/meshes/collision/finger.obj'),
    'ur5_wrist3': mesh_geometry('ur5/meshes/ur5/collision/wrist3.stl'),
    'box': urdf.Geometry('box', IDENTITY, (0.1, 0.04, 0.02)),
    'rod': urdf.Geometry('cylinder', IDENTITY, (0.005, 0.3)),
    'disc': urdf.Geometry('cylinder', IDENTITY, (0.05, 0.03)),
}


def inside_by_rays(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """
    Signed ray crossings (Moller-Trumbore) along a fixed odd direction: True inside.

    Each crossing counts +1 where the ray leaves through a face (outward normal along the ray)
    and -1 where it enters: the winding number of a closed, outward mesh, so points inside
    two overlapping shells (winding 2, which a parity count calls outside) are inside.
    """
    direction = np.array([0.5773, 0.5774, 0.5776])
    direction /= np.linalg.norm(direction)
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    e1, e2 = b - a, c - a
    h = np.cross(direction, e2)
    det = np.sum(e1 * h, axis=1)
    ok = np.abs(det) > 1e-14
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    counts = np.zeros(len(points), dtype=int)
    for start in range(0, len(points), 200):
        p = points[start:start + 200, None, :]
        s = p - a
        u = np.sum(s * h, axis=2) * inv
        qv = np.cross(s, e1)
        v = np.sum(qv * direction, axis=2) * inv
        t = np.sum(qv * e2, axis=2) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        counts[start:start + 200] = np.sum(hit * -np.sign(det), axis=1)  # det < 0: leaving
    return counts > 0


def surface_distance(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Distance (m) from points to the triangles, with coal when it imports."""
    try:
        import coal
    except ImportError:
        return np.min(meshes.point_triangle_distance(points, triangles), axis=1)
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(triangles), 3 * len(triangles))
    for a, b, c in triangles:
        model.addTriangle(a, b, c)
    model.endModel()
    probe = coal.Sphere(1e-12)
    request, out = coal.DistanceRequest(), []
    identity = coal.Transform3s()
    for point in points:
        result = coal.DistanceResult()
        place = coal.Transform3s()
        place.setTranslation(point)
        coal.distance(model, identity, probe, place, request, result)
        out.append(result.min_distance + 1e-12)
    return np.array(out)


def covered_by_some_sphere(points: np.ndarray, cover: covering.Covering) -> np.ndarray:
    gap = np.linalg.norm(points[:, None, :] - cover.centers[None], axis=2) - cover.radii
    return np.min(gap, axis=1) <= 1e-12


@pytest.fixture(scope='module', params=sorted(CASES))
def case(request):
    geometry = CASES[request.param]
    return request.param, geometry, cover_element(geometry)


def test_every_triangle_in_one_sphere(case):
    _, geometry, cover = case
    triangles = meshes.element_triangles(geometry) if geometry.kind != 'cylinder' \
        else None
    if triangles is None:  # a rod: its surface samples below; its axis slabs here
        radius, length = geometry.size
        z = np.linspace(-length / 2, length / 2, 2001)
        angle = np.linspace(0, 2 * np.pi, 64)
        rim = np.stack([radius * np.cos(angle), radius * np.sin(angle)], 1)
        points = np.concatenate([np.c_[np.repeat(rim, 4, 0)[:, :2],
                                       np.tile([-length / 2, length / 2, 0, 0.1 * length],
                                               64)]] + [np.c_[rim, np.full(64, zz)]
                                                        for zz in z[::20]])
        assert np.all(covered_by_some_sphere(points, cover))
        return
    # The pieces the fit assigned (same bisection): each within one sphere, so the union holds
    # every piece, and the pieces tile the element's triangles.
    pieces = covering.pieces(triangles, EDGE)
    assert np.isclose(covering._area(pieces), covering._area(triangles), rtol=1e-9)
    gap = (np.linalg.norm(pieces[:, :, None, :] - cover.centers[None, None], axis=3)
           - cover.radii)
    holds = np.all(gap <= 1e-12, axis=1)  # (t, s): the sphere holds all three vertices
    assert np.all(holds.any(axis=1))


def test_dense_surface_samples_are_covered(case):
    trimesh = pytest.importorskip('trimesh')
    _, geometry, cover = case
    triangles = meshes.element_triangles(geometry)
    mesh = trimesh.Trimesh(triangles.reshape(-1, 3), np.arange(3 * len(triangles)).reshape(-1, 3))
    points, _ = trimesh.sample.sample_surface(mesh, 20000, seed=3)
    if geometry.kind == 'cylinder':  # the true cylinder, inside its circumscribed prism
        radius, length = geometry.size
        rng = np.random.default_rng(4)
        angle, z = rng.uniform(0, 2 * np.pi, 20000), rng.uniform(-length / 2, length / 2, 20000)
        rho = np.sqrt(rng.uniform(0, 1, 20000)) * radius
        points = np.concatenate([np.c_[radius * np.cos(angle), radius * np.sin(angle), z],
                                 np.c_[rho * np.cos(angle), rho * np.sin(angle),
                                       np.sign(z) * length / 2]])
    assert np.all(covered_by_some_sphere(points, cover))


def test_stated_bound_holds(case):
    name, geometry, cover = case
    triangles = meshes.element_triangles(geometry)
    rng = np.random.default_rng(11)
    direction = rng.normal(size=(len(cover.radii), 60, 3))
    direction /= np.linalg.norm(direction, axis=2, keepdims=True)
    scale = rng.uniform(0.6, 1.0, (len(cover.radii), 60, 1)) ** (1 / 3)
    scale[:, :40] = 1.0  # mostly on the spheres' surfaces, where the union reaches farthest
    points = (cover.centers[:, None] + cover.radii[:, None, None] * scale * direction)
    points = points.reshape(-1, 3)
    outside = ~inside_by_rays(points, triangles)
    reach = surface_distance(points[outside], triangles)
    tolerance = 1e-6 if geometry.kind != 'cylinder' else 0.001 * geometry.size[0]
    print(f'{name}: {len(cover.radii)} spheres, bound {1e3 * cover.bound:.2f} mm, '
          f'sampled reach {1e3 * reach.max(initial=0):.2f} mm')
    assert reach.max(initial=0.0) <= cover.bound + tolerance
    assert cover.bound < 0.02  # and it is a useful bound


def test_sphere_element_is_exact():
    geometry = urdf.Geometry('sphere', IDENTITY, (0.07,))
    cover = covering.cover_element(geometry)
    assert cover.bound == 0.0 and np.allclose(cover.radii, [0.07])


@COMPILED
def test_signed_depth_compiled_matches_reference():
    from trajga_ros.fast import chain_mesh
    triangles = meshes.element_triangles(CASES['panda_hand'])
    rng = np.random.default_rng(2)
    points = rng.uniform(triangles.reshape(-1, 3).min(0) - 0.02,
                         triangles.reshape(-1, 3).max(0) + 0.02, (300, 3))
    reference = meshes.signed_depth_reference(points, triangles)
    compiled = chain_mesh.signed_depth(points, np.ascontiguousarray(triangles))
    assert np.allclose(reference, compiled, atol=1e-12)
    # and the inside test agrees with an independent ray-parity one
    assert np.array_equal(reference > 0, inside_by_rays(points, triangles))


@COMPILED
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), balls=st.integers(1, 40), faces=st.integers(1, 60))
def test_held_sets_and_greedy_compiled_match_reference(seed, balls, faces):
    from trajga_ros.fast import chain_mesh
    rng = np.random.default_rng(seed)
    vertices = rng.uniform(-0.05, 0.05, (faces + 2, 3))
    triangles = np.stack([rng.choice(len(vertices), 3, replace=False) for _ in range(faces)])
    centres = rng.uniform(-0.05, 0.05, (balls, 3))
    radii = rng.uniform(0.0, 0.08, balls)
    indptr, index, need = cover_sets.held_sets_reference(centres, radii, vertices, triangles)
    fast_sets = cover_sets.held_sets(centres, radii, vertices, triangles)
    assert np.array_equal(indptr, fast_sets[0])
    for p in range(balls):
        row = slice(indptr[p], indptr[p + 1])
        order = np.argsort(fast_sets[1][row])
        assert np.array_equal(index[row], fast_sets[1][row][order])
        assert np.allclose(need[row], fast_sets[2][row][order], atol=1e-15)
        assert np.all(need[row] <= radii[p])
    for budget in (1, 3, balls):
        reference = cover_sets.greedy_reference(indptr, index, faces, budget)
        rows = chain_mesh.greedy_cover(indptr, index, faces, budget)
        assert (reference is None) == (len(rows) == 1 and rows[0] < 0)
        if reference is not None:
            assert reference == rows.tolist()
            taken = np.zeros(faces, dtype=bool)
            for row in reference:
                taken[index[indptr[row]:indptr[row + 1]]] = True
            assert np.array_equal(taken, np.isin(np.arange(faces), index))


def test_cache_key_changes_with_the_fit(tmp_path):
    from trajga_ros.robot.chain import cache
    geometry = CASES['box']
    key = cache._key(geometry, 64, 0.003, 0.002)
    assert key != cache._key(geometry, 65, 0.003, 0.002)
    assert key != cache._key(geometry, 64, 0.003, 0.0025)
    assert key != cache._key(geometry, 64, 0.004, 0.002)
    names = [p.split('/')[-1] for p in cache.sources()]
    assert names == ['covering.py', 'cover_sets.py', 'meshes.py', 'chain_mesh.py']
    copies = []
    for k, path in enumerate(cache.sources()):
        copy = tmp_path / f'{k}.py'
        copy.write_bytes(open(path, 'rb').read())
        copies.append(str(copy))
    before = cache.hash_files(tuple(copies))
    assert before == cache._code_hash()
    with open(copies[1], 'a') as stream:
        stream.write('# a changed fit\n')
    assert cache.hash_files(tuple(copies)) != before
