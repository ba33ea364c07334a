"""
Compiled hot paths (numba): paths, kinematics, collision certificate, objective, GA loop.

Path sampling, inverse kinematics, the continuous collision certificate, the objective and the
GA's generation loop.

The numpy code in :mod:`trajga_ros.core`, :mod:`trajga_ros.planning.model` and
:mod:`trajga_ros.ga` stays the reference (the tests' oracle); the kernels here compute the same
results (same feasibility, costs within rounding) and the model and the GA dispatch to them when
:func:`available`. Setting the environment variable ``TRAJGA_NO_COMPILE=1`` selects the numpy
reference everywhere.

**Compilation happens once per machine.** Every kernel is ``numba.njit(cache=True)``: the first
process compiles it (some seconds) and writes the machine code to numba's on-disk cache; later
processes load it (tens of milliseconds). :func:`warm_up` compiles or loads every kernel, so that
no plan pays for it; the planner node calls it before it reports ready. numba keys a cached
kernel on its own source file only, not on the files of the kernels it calls, so the cache lives
in a directory named for a hash of all the kernels' sources and numba's version
(:func:`cache_directory`): a changed kernel anywhere is compiled afresh, never loaded stale. The
directory is ``__pycache__/numba-<hash>`` beside this package's sources; when that is not
writable (a system-wide install) it is ``$XDG_CACHE_HOME/trajga_ros/numba-<hash>`` (default
``~/.cache/trajga_ros/...``), and when that is not writable either, under the system's
temporary directory; ``NUMBA_CACHE_DIR``, when set, replaces the base of these. A cache numba
cannot use (another CPU, say) is recompiled over, never used wrongly. A warm-up that compiles
removes the directories of other hashes beside its own (untouched for an hour).
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.metadata
import os
import shutil
import tempfile
import time
from types import ModuleType
from typing import Any, Callable

#: The environment variable that, set to ``1``, selects the numpy reference everywhere.
DISABLE_VARIABLE = 'TRAJGA_NO_COMPILE'
#: The modules holding the kernels, loaded by :func:`kernels`.
KERNEL_MODULES = ('paths', 'certify', 'population', 'ga_kernel', 'ga_loop')
#: Kernel modules of other parts of the planner (the time parameterisation's, the memetic
#: polish's), each with a ``warm_up()``: warmed up and hashed when present.
OPTIONAL_MODULES = ('timing_kernels', 'polish_kernel', 'grid_kernel', 'chain_mesh',
                    'chain_kernels')

_here = os.path.dirname(os.path.abspath(__file__))


def disabled() -> bool:
    """Tell whether ``TRAJGA_NO_COMPILE=1`` asks for the numpy reference."""
    return os.environ.get(DISABLE_VARIABLE, '').strip() == '1'


def available() -> bool:
    """
    Tell whether the compiled kernels are used: numba imports and they are not disabled.

    The first call imports numba and the kernel modules (about 0.5 s; no compilation).
    """
    return not disabled() and _loaded() is not None


def kernels() -> ModuleType:
    """
    Return the module of fused entry points (:mod:`trajga_ros.fast.population`).

    Whether to use them is decided by :func:`available` when an object is built (a model made
    before ``TRAJGA_NO_COMPILE=1`` was set keeps its kernels).

    :raises RuntimeError: when numba (or the kernels) cannot be imported.
    """
    loaded = _loaded()
    if loaded is None:
        raise RuntimeError('compiled kernels are not available: numba cannot be imported')
    return loaded


def interval_safety_axis_first(q_path: Any, link_lengths: Any, scene: Any, margin: float = 0.0,
                               subdivisions: int = 0, second_look: bool = True) -> Any:
    """
    :func:`trajga_ros.core.collision.interval_safety_axis_first`, compiled (the same result).

    For two-link arms; falls back to the reference when the kernels are not :func:`available`
    or the arm has another number of links.

    :param q_path: joint angles (rad), shape ``(2, ..., steps + 1)``.
    :return: certified intervals, shape ``(..., steps)``.
    """
    import numpy as np
    from trajga_ros.core import collision

    q_path = np.asarray(q_path, dtype=float)
    lengths = np.ascontiguousarray(link_lengths, dtype=float).reshape(-1)
    if not available() or len(lengths) != 2 or q_path.ndim < 2 or len(q_path) != 2 \
            or q_path.shape[-1] < 1:
        return collision.interval_safety_axis_first(q_path, link_lengths, scene, margin,
                                                    subdivisions, second_look)
    # The kernels' one signature: C-contiguous, writable float64 (module docstring).
    obstacles = np.require(np.reshape(scene.obstacles, (-1, 2)), np.float64, ['C', 'W', 'A'])
    lengths = np.require(lengths, np.float64, ['C', 'W', 'A'])
    batch = q_path.shape[1:-1]
    flat = np.require(q_path.reshape(2, -1, q_path.shape[-1]), np.float64, ['C', 'W', 'A'])
    safe = kernels().certify_paths(flat, lengths, obstacles,
                                   np.hypot(obstacles[:, 0], obstacles[:, 1]),
                                   float(scene.clearance), float(margin), int(subdivisions),
                                   bool(second_look))
    return safe.reshape(batch + (q_path.shape[-1] - 1,))


def cache_directory() -> str:
    """
    Where numba keeps the compiled kernels (see the module docstring), without importing it.

    :return: a directory path, created if missing.
    """
    name = f'numba-{_source_hash()}'
    if os.environ.get('NUMBA_CACHE_DIR'):
        return os.path.join(os.environ['NUMBA_CACHE_DIR'], f'trajga_ros-{name}')
    home = os.environ.get('XDG_CACHE_HOME') or os.path.join(os.path.expanduser('~'), '.cache')
    candidates = (os.path.join(_here, '__pycache__', name),
                  os.path.join(home, 'trajga_ros', name),
                  os.path.join(tempfile.gettempdir(), f'trajga_ros-{os.getuid()}', name))
    for candidate in candidates:
        if _writable(candidate):
            return candidate
    return candidates[0]


def cache_is_warm() -> bool:
    """Tell (best effort, from the files present) whether :func:`warm_up` only loads kernels."""
    names = [name for _, _, files in os.walk(cache_directory()) for name in files]
    return all(any(name.startswith(module + '.') and name.endswith('.nbi') for name in names)
               for module in _kernel_modules())


def warm_up(log: Callable[[str], None] | None = None) -> float:
    """
    Compile, or load from numba's on-disk cache, every kernel the planner calls.

    :param log: told ``'compiling the planner's kernels (once per machine) ...'`` when the cache
        is cold, before the compilation starts (which takes some seconds).
    :return: seconds spent; 0.0 when the kernels are not :func:`available`.
    """
    started = time.perf_counter()
    if not available():
        return 0.0
    cold = not cache_is_warm()
    if log is not None and cold:
        log(f"compiling the planner's kernels (once per machine, cached in "
            f'{cache_directory()}) ...')
    from trajga_ros.fast import warm
    warm.run_all()
    if cold:
        _remove_stale_caches(cache_directory())
    return time.perf_counter() - started


def _remove_stale_caches(current: str, age: float = 3600.0) -> None:
    """
    Remove the caches of other sources beside ``current`` (best effort: a few MB each).

    Only those untouched for ``age`` seconds: a process of an older checkout may still use it.
    """
    parent, name = os.path.split(current)
    prefix = name.rsplit('-', 1)[0] + '-'
    for other in os.listdir(parent):
        path = os.path.join(parent, other)
        try:
            stale = time.time() - os.path.getmtime(path) > age
        except OSError:
            continue
        if other.startswith(prefix) and other != name and stale:
            shutil.rmtree(path, ignore_errors=True)


def _writable(directory: str) -> bool:
    """Tell whether ``directory`` exists or can be made, and can be written."""
    try:
        os.makedirs(directory, exist_ok=True)
    except OSError:
        return False
    return os.access(directory, os.W_OK | os.X_OK)


def _kernel_modules() -> tuple[str, ...]:
    """Name the modules of this package that hold kernels (the optional ones if present)."""
    return KERNEL_MODULES + tuple(name for name in OPTIONAL_MODULES
                                  if os.path.exists(os.path.join(_here, f'{name}.py')))


@functools.lru_cache(maxsize=1)
def _source_hash() -> str:
    """Hash the kernel modules' sources and numba's version (16 hex digits)."""
    digest = hashlib.sha256()
    for name in _kernel_modules():
        with open(os.path.join(_here, f'{name}.py'), 'rb') as source:
            digest.update(source.read())
    try:
        digest.update(importlib.metadata.version('numba').encode())
    except importlib.metadata.PackageNotFoundError:
        pass
    return digest.hexdigest()[:16]


@functools.lru_cache(maxsize=1)
def _loaded() -> ModuleType | None:
    """Import numba, point its cache (module docstring), import the kernels; None on failure."""
    try:
        from numba.core import config
    except Exception:  # noqa: BLE001 - a broken numba (or llvmlite) means: use numpy
        return None
    config.CACHE_DIR = cache_directory()
    try:
        for name in KERNEL_MODULES:
            importlib.import_module(f'trajga_ros.fast.{name}')
        return importlib.import_module('trajga_ros.fast.population')
    except Exception:  # noqa: BLE001 - no usable cache locator, or a numba bug: use numpy
        return None
