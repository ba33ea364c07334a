"""
Coverings kept on disk, so that a robot loads in milliseconds after its first time.

Fitting a covering (:mod:`.covering`) takes seconds per mesh; its result depends only on the
element (kind, sizes, origin, the mesh file's bytes), the fitting parameters and the fitting
code. The key is a SHA-256 of all of these (the code by the source of :mod:`.covering`,
:mod:`.cover_sets`, :mod:`.meshes` and :mod:`trajga_ros.fast.chain_mesh`), so a changed mesh
or algorithm is fitted afresh, never loaded stale. The
directory is ``$XDG_CACHE_HOME/trajga_ros/coverings`` (default ``~/.cache/...``), or under the
system's temporary directory when that is not writable; ``TRAJGA_COVERING_CACHE=0`` turns the
cache off.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import os
import tempfile

import numpy as np
from trajga_ros.robot.chain import cover_sets, covering, meshes
from trajga_ros.robot.chain.covering import Covering
from trajga_ros.robot.chain.model import LinkPart
from trajga_ros.robot.chain.urdf import Geometry

#: Spheres allowed per collision element by default (the fine covering).
MAX_SPHERES = 768
#: Excess (m) good enough for a covering by default (a smaller one is not sought).
TARGET = 0.0015
#: Spheres allowed per element and excess (m) good enough, for the coarse covering: the fast
#: first test, which the fine one refines near contact (:class:`.robot.ChainRobot`).
COARSE_MAX_SPHERES, COARSE_TARGET = 192, 0.004
#: Longest triangle edge (m) after subdivision, by default.
EDGE = 0.003


def sources() -> tuple[str, ...]:
    """Return the files (paths) of the fitting code, whose bytes enter every key."""
    kernels = importlib.util.find_spec('trajga_ros.fast.chain_mesh').origin  # not imported
    return covering.__file__, cover_sets.__file__, meshes.__file__, kernels


def hash_files(paths: tuple[str, ...]) -> bytes:
    """Return the SHA-256 of the files' bytes, in order."""
    digest = hashlib.sha256()
    for path in paths:
        with open(path, 'rb') as source:
            digest.update(source.read())
    return digest.digest()


@functools.lru_cache(maxsize=1)
def _code_hash() -> bytes:
    return hash_files(sources())


def _directory() -> str | None:
    if os.environ.get('TRAJGA_COVERING_CACHE', '').strip() == '0':
        return None
    home = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    for candidate in (os.path.join(home, 'trajga_ros', 'coverings'),
                      os.path.join(tempfile.gettempdir(), f'trajga_ros-{os.getuid()}',
                                   'coverings')):
        try:
            os.makedirs(candidate, exist_ok=True)
        except OSError:
            continue
        if os.access(candidate, os.W_OK):
            return candidate
    return None


def _key(geometry: Geometry, max_spheres: int, edge: float, target: float) -> str:
    digest = hashlib.sha256(_code_hash())
    digest.update(repr((geometry.kind, geometry.size, max_spheres, edge, target)).encode())
    digest.update(np.ascontiguousarray(geometry.origin, dtype=float).tobytes())
    if geometry.kind == 'mesh':
        try:
            with open(geometry.filename, 'rb') as stream:
                digest.update(stream.read())
        except OSError:
            pass  # the fit itself reports the unreadable mesh
    return digest.hexdigest()[:32]


def cover_element(geometry: Geometry, max_spheres: int = MAX_SPHERES, edge: float = EDGE,
                  target: float = TARGET) -> Covering:
    """:func:`trajga_ros.robot.chain.covering.cover_element`, from the disk cache when there."""
    directory = _directory()
    path = None if directory is None else os.path.join(
        directory, _key(geometry, max_spheres, edge, target) + '.npz')
    if path is not None and os.path.exists(path):
        try:
            with np.load(path) as stored:
                return Covering(stored['centers'], stored['radii'], float(stored['bound']))
        except (OSError, ValueError, KeyError):
            pass  # a damaged file: fitted again and rewritten
    result = covering.cover_element(geometry, max_spheres, edge, target)
    if path is not None:
        temporary = f'{path}.{os.getpid()}.tmp.npz'
        np.savez(temporary, centers=result.centers, radii=result.radii, bound=result.bound)
        os.replace(temporary, path)
    return result


def cover_link(part: LinkPart, max_spheres: int = MAX_SPHERES, edge: float = EDGE,
               target: float = TARGET) -> Covering:
    """Cover every element of a link (cached), in its segment's frame (m)."""
    pieces = [cover_element(geometry, max_spheres, edge, target).moved(part.pose)
              for geometry in part.geometry]
    return Covering(np.concatenate([p.centers for p in pieces]),
                    np.concatenate([p.radii for p in pieces]), max(p.bound for p in pieces))
