"""
Triangle geometry of collision elements, and the signed depth of points inside a solid.

A collision element becomes a triangle soup in its link's frame (m): meshes read with
``trimesh`` (scaled, then moved by the element's origin), boxes as 12 triangles, cylinders as a
*circumscribed* prism (its flat sides touch the true cylinder from outside, so the prism holds
it). The solid an element bounds is the set of points of generalised winding number above 1/2
(Jacobson et al., "Robust inside-outside segmentation using generalized winding numbers",
SIGGRAPH 2013): exact for a closed, consistently oriented mesh, and the usual reading of one
with small holes. A mesh whose faces are not consistently oriented is read as its convex hull's
solid for the depth (the hull holds the mesh).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import ConvexHull
from trajga_ros.robot.chain.urdf import Geometry, URDFError

FloatArray = NDArray[np.float64]

#: Sides of the prism that stands for a cylinder.
CYLINDER_SIDES = 48


def element_triangles(geometry: Geometry) -> FloatArray:
    """
    Triangles ``(t, 3, 3)`` (m) of a box, cylinder or mesh element in its link's frame.

    :raises URDFError: when a mesh cannot be read or holds no triangle.
    """
    if geometry.kind == 'mesh':
        vertices, faces = _mesh(geometry)
    elif geometry.kind == 'box':
        vertices, faces = _box(np.asarray(geometry.size) / 2.0)
    elif geometry.kind == 'cylinder':
        vertices, faces = _prism(*geometry.size)
    else:
        raise ValueError(f'no triangles for a {geometry.kind}')
    vertices = vertices @ geometry.origin[:3, :3].T + geometry.origin[:3, 3]
    return vertices[faces]


def _mesh(geometry: Geometry) -> tuple[FloatArray, NDArray[np.int64]]:
    """Read a mesh file, merged and scaled."""
    import trimesh

    try:
        mesh = trimesh.load(geometry.filename, force='mesh')
    except Exception as error:  # noqa: BLE001 - trimesh raises many kinds on a bad file
        raise URDFError(f'mesh {geometry.filename!r} cannot be read: {error}') from None
    if not hasattr(mesh, 'faces') or len(mesh.faces) == 0:
        raise URDFError(f'mesh {geometry.filename!r} holds no triangle')
    mesh.merge_vertices(merge_tex=True, merge_norm=True)
    vertices = np.asarray(mesh.vertices, dtype=float) * np.asarray(geometry.size)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if np.prod(geometry.size) < 0:  # a mirroring scale flips the orientation
        faces = faces[:, ::-1]
    return vertices, faces


def _box(half: FloatArray) -> tuple[FloatArray, NDArray[np.int64]]:
    """Return a box's 8 corners and 12 outward triangles."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)],
                       dtype=float) * half
    hull = ConvexHull(np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)],
                               dtype=float))
    return corners, _outward(corners, hull.simplices)


def _prism(radius: float, length: float) -> tuple[FloatArray, NDArray[np.int64]]:
    """Return the prism circumscribed about a cylinder (axis z, centred): it holds the cylinder."""
    outer = radius / np.cos(np.pi / CYLINDER_SIDES)
    angle = 2.0 * np.pi * np.arange(CYLINDER_SIDES) / CYLINDER_SIDES
    ring = np.stack([outer * np.cos(angle), outer * np.sin(angle)], axis=1)
    vertices = np.concatenate([np.c_[ring, np.full(CYLINDER_SIDES, -length / 2)],
                               np.c_[ring, np.full(CYLINDER_SIDES, length / 2)],
                               [[0.0, 0.0, -length / 2], [0.0, 0.0, length / 2]]])
    k = CYLINDER_SIDES
    faces = []
    for i in range(k):
        j = (i + 1) % k
        faces += [[i, j, k + j], [i, k + j, k + i], [2 * k, j, i], [2 * k + 1, k + i, k + j]]
    return vertices, _outward(vertices, np.array(faces))


def _outward(vertices: FloatArray, faces: NDArray[np.int64]) -> NDArray[np.int64]:
    """Orient the faces of a convex, centred solid outward."""
    tri = vertices[faces]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    flip = np.sum(normal * tri.mean(axis=1), axis=1) < 0
    faces = faces.copy()
    faces[flip] = faces[flip][:, ::-1]
    return faces


def subdivide(triangles: FloatArray, longest: float) -> FloatArray:
    """
    Split triangles (longest-edge bisection) until every edge is at most ``longest`` (m).

    The two halves tile each triangle exactly: the surface is unchanged.
    """
    done, todo = [], triangles
    while len(todo):
        edges = np.linalg.norm(todo - np.roll(todo, -1, axis=1), axis=2)  # edge i: v_i v_i+1
        small = edges.max(axis=1) <= longest
        done.append(todo[small])
        big = todo[~small]
        if not len(big):
            break
        first = np.argmax(edges[~small], axis=1)
        rows = np.arange(len(big))
        a = big[rows, first]
        b = big[rows, (first + 1) % 3]
        c = big[rows, (first + 2) % 3]
        middle = (a + b) / 2.0
        todo = np.concatenate([np.stack([a, middle, c], axis=1),
                               np.stack([middle, b, c], axis=1)])
    return np.concatenate(done)


def point_triangle_distance(points: FloatArray, triangles: FloatArray) -> FloatArray:
    """
    Exact distances (m) from points ``(p, 3)`` to triangles ``(t, 3, 3)``, shape ``(p, t)``.

    The closest point by Voronoi regions of the triangle (Ericson, "Real-Time Collision
    Detection", 5.1.5).
    """
    p = points[:, None, :]
    a, b, c = (triangles[None, :, i, :] for i in range(3))
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    bp, cp = p - b, p - c
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    d5, d6 = _dot(ab, cp), _dot(ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    denom = va + vb + vc
    denom = np.where(np.abs(denom) < 1e-300, 1e-300, denom)
    v, w = vb / denom, vc / denom
    closest = a + ab * v[..., None] + ac * w[..., None]  # inside the face
    # Edges and vertices, in the reverse order of precedence (later assignments win).
    t_bc = _safe(d4 - d3, (d4 - d3) + (d5 - d6))
    closest = np.where(((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0))[..., None],
                       b + (c - b) * t_bc[..., None], closest)
    t_ac = _safe(d2, d2 - d6)
    closest = np.where(((vb <= 0) & (d2 >= 0) & (d6 <= 0))[..., None],
                       a + ac * t_ac[..., None], closest)
    t_ab = _safe(d1, d1 - d3)
    closest = np.where(((vc <= 0) & (d1 >= 0) & (d3 <= 0))[..., None],
                       a + ab * t_ab[..., None], closest)
    closest = np.where(((d6 >= 0) & (d5 <= d6))[..., None], c, closest)
    closest = np.where(((d3 >= 0) & (d4 <= d3))[..., None], b, closest)
    closest = np.where(((d1 <= 0) & (d2 <= 0))[..., None], a, closest)
    return np.linalg.norm(p - closest, axis=-1)


def _dot(u: FloatArray, v: FloatArray) -> FloatArray:
    return np.sum(u * v, axis=-1)


def _safe(numerator: FloatArray, denominator: FloatArray) -> FloatArray:
    return numerator / np.where(np.abs(denominator) < 1e-300, 1e-300, denominator)


def winding_number(points: FloatArray, triangles: FloatArray) -> FloatArray:
    """
    Generalised winding number of each point ``(p, 3)`` w.r.t. outward triangles, ``(p,)``.

    ``w = sum Omega / (4 pi)``, each solid angle by Van Oosterom and Strackee's formula.
    """
    total = np.zeros(len(points))
    step = max(1, 400_000 // max(len(triangles), 1))
    for start in range(0, len(points), step):
        p = points[start:start + step, None, :]
        a, b, c = (triangles[None, :, i, :] - p for i in range(3))
        la, lb, lc = (np.linalg.norm(x, axis=-1) for x in (a, b, c))
        numerator = _dot(a, np.cross(b, c))
        denominator = la * lb * lc + _dot(a, b) * lc + _dot(b, c) * la + _dot(c, a) * lb
        total[start:start + step] = np.sum(2.0 * np.arctan2(numerator, denominator), axis=1)
    return total / (4.0 * np.pi)


def consistent(triangles: FloatArray) -> bool:
    """Tell whether a soup's faces are consistently oriented and enclose a positive volume."""
    rounded = np.round(triangles / 1e-9).astype(np.int64)
    edges = {}
    for tri in rounded:
        for i in range(3):
            key = (tuple(tri[i]), tuple(tri[(i + 1) % 3]))
            edges[key] = edges.get(key, 0) + 1
    if any(count > 1 for count in edges.values()):
        return False  # an edge walked twice the same way: two faces disagree
    volume = np.sum(_dot(triangles[:, 0], np.cross(triangles[:, 1], triangles[:, 2]))) / 6.0
    return bool(volume > 0)


def signed_depth(points: FloatArray, triangles: FloatArray, oriented: bool = True) -> FloatArray:
    """
    Signed distance (m) of points ``(p, 3)`` to the solid of ``triangles``: > 0 inside.

    :param oriented: False for a soup whose orientation cannot be trusted: then the solid is
        its convex hull (which holds it), and the depth is the distance to the hull's surface.
    """
    if not oriented:
        vertices = triangles.reshape(-1, 3)
        hull = ConvexHull(vertices)
        triangles = vertices[_outward(vertices - vertices.mean(axis=0), hull.simplices)]
    from trajga_ros import fast
    if fast.available():
        from trajga_ros.fast import chain_mesh
        return chain_mesh.signed_depth(np.ascontiguousarray(points, dtype=float),
                                       np.ascontiguousarray(triangles, dtype=float))
    return signed_depth_reference(points, triangles)


def signed_depth_reference(points: FloatArray, triangles: FloatArray) -> FloatArray:
    """:func:`signed_depth` of oriented triangles in numpy (the compiled kernel's oracle)."""
    distance = np.empty(len(points))
    step = max(1, 200_000 // max(len(triangles), 1))
    for start in range(0, len(points), step):
        chunk = points[start:start + step]
        distance[start:start + step] = point_triangle_distance(chunk, triangles).min(axis=1)
    inside = winding_number(points, triangles) > 0.5
    return np.where(inside, distance, -distance)
