"""
Compiled hot paths (numba): paths, kinematics, collision certificate, objective, GA loop.

Path sampling, inverse kinematics, the continuous collision certificate, the objective, the
GA's generation loop, the time parameterisation, the memetic polish and the joint-space grid.
This package is the lowest layer: its kernels take plain arrays (their bundles and the
constants they share with the numpy reference are :mod:`trajga_ros.fast.interface`'s) and it
imports no other part of trajga_ros.

The numpy code in :mod:`trajga_ros.core`, :mod:`trajga_ros.robot.two_link`,
:mod:`trajga_ros.planning` and :mod:`trajga_ros.ga` stays the reference (the tests' oracle);
the kernels here compute the same results (same feasibility, costs within rounding). Which of
the two runs is decided explicitly: an object that can use the kernels asks :func:`available`
once, when it is built, and keeps the answer (``PathModel.compiled``; ``run_ga``'s ``kernel``).

**Nothing falls back silently.** ``TRAJGA_NO_COMPILE=1`` is the one quiet way to the numpy
reference. When numba, or a kernel module, cannot be imported, :func:`available` raises
:class:`KernelsUnavailable` naming the exception, until an entry point that can go on without
the kernels has said so (:func:`choose` reports the reason, then accepts the reference);
:func:`status` says in one line which kernels run, and why.

**Compilation happens once per machine.** Every kernel is ``numba.njit(cache=True)``: the first
process compiles it (some seconds) and writes the machine code to numba's on-disk cache; later
processes load it (tens of milliseconds). :func:`trajga_ros.planning.warm.warm_up` compiles or
loads every kernel, so that no plan pays for it; the planner node calls it before it reports
ready. numba keys a cached kernel on its own source file only, not on the files of the kernels
it calls, so the cache lives in a directory named for a hash of all the kernels' sources and
numba's version (:func:`cache_directory`): a changed kernel anywhere is compiled afresh, never
loaded stale. The directory is ``__pycache__/numba-<hash>`` beside this package's sources; when
that is not writable (a system-wide install) it is ``$XDG_CACHE_HOME/trajga_ros/numba-<hash>``
(default ``~/.cache/trajga_ros/...``), and when that is not writable either, under the system's
temporary directory; ``NUMBA_CACHE_DIR``, when set, replaces the base of these. A cache numba
cannot use (another CPU, say) is recompiled over, never used wrongly. A warm-up that compiles
removes the directories of other hashes beside its own (untouched for an hour).
"""

from __future__ import annotations

import enum
import functools
import hashlib
import importlib
import importlib.metadata
import os
import shutil
import tempfile
import time
from types import ModuleType
from typing import Callable

#: The environment variable that, set to ``1``, selects the numpy reference everywhere.
DISABLE_VARIABLE = 'TRAJGA_NO_COMPILE'
#: The modules holding the kernels, imported by :func:`kernels` (numba caches each one).
KERNEL_MODULES = ('paths', 'certify', 'population', 'ga_kernel', 'ga_loop', 'timing_kernels',
                  'polish_kernel', 'grid_kernel', 'chain_mesh', 'chain_geometry', 'chain_kernels')
#: Modules whose source the kernels read (constants): hashed with them, never compiled.
SHARED_SOURCES = ('interface', 'quintic')

_here = os.path.dirname(os.path.abspath(__file__))


class KernelsUnavailable(RuntimeError):
    """
    The compiled kernels cannot be loaded: numba, llvmlite or a kernel module failed to import.

    :ivar reason: one line naming the exception (``"ModuleNotFoundError: No module named
        'numba'"``).
    """

    def __init__(self, reason: str) -> None:
        super().__init__(f'the compiled kernels cannot be loaded ({reason}); numba is a '
                         f'dependency: install it, or set {DISABLE_VARIABLE}=1 to run the '
                         f'numpy reference')
        self.reason = reason


class Backend(enum.Enum):
    """Which implementation runs the hot paths."""

    COMPILED = 'compiled'
    REFERENCE = 'numpy reference'


# The reason an entry point accepted the reference without the kernels (None: not accepted).
_accepted: list[str] = []


def disabled() -> bool:
    """Tell whether ``TRAJGA_NO_COMPILE=1`` asks for the numpy reference."""
    return os.environ.get(DISABLE_VARIABLE, '').strip() == '1'


def failure() -> str | None:
    """
    Say why the kernels cannot be loaded: the exception, in one line; None when they can.

    The first call imports numba and the kernel modules (about 0.5 s; no compilation).
    """
    loaded = _loaded()
    return loaded if isinstance(loaded, str) else None


def backend() -> Backend:
    """
    Decide which implementation runs: compiled, unless disabled (or accepted, :func:`choose`).

    :raises KernelsUnavailable: when the kernels cannot be loaded and neither
        ``TRAJGA_NO_COMPILE=1`` nor :func:`choose` chose the reference.
    """
    if disabled():
        return Backend.REFERENCE
    reason = failure()
    if reason is None:
        return Backend.COMPILED
    if _accepted:
        return Backend.REFERENCE
    raise KernelsUnavailable(reason)


def available() -> bool:
    """
    Tell whether the compiled kernels are used (:func:`backend` is :attr:`Backend.COMPILED`).

    :raises KernelsUnavailable: as :func:`backend`.
    """
    return backend() is Backend.COMPILED


def choose(report: Callable[[str], None]) -> Backend:
    """
    Decide the backend for an entry point that can go on without the kernels, saying why.

    When the kernels cannot be loaded (and ``TRAJGA_NO_COMPILE=1`` is not set), ``report`` is
    told one line with the reason and the rest of the process runs the numpy reference.

    :param report: a logger's ``warning``, or a line printer to stderr.
    :return: the backend that runs from now on.
    """
    try:
        return backend()
    except KernelsUnavailable as error:
        report(f'running the numpy reference (several times slower): compiled kernels '
               f'unavailable: {error.reason}')
        _accepted.append(error.reason)
        return Backend.REFERENCE


def status() -> str:
    """
    Say in one line which implementation runs and why (never raises; for logs and reports).

    :return: ``'compiled (numba)'``, ``'numpy reference (TRAJGA_NO_COMPILE=1)'`` or
        ``'numpy reference: compiled kernels unavailable: <exception>'``.
    """
    if disabled():
        return f'numpy reference ({DISABLE_VARIABLE}=1)'
    reason = failure()
    if reason is None:
        return 'compiled (numba)'
    return f'numpy reference: compiled kernels unavailable: {reason}'


def kernels() -> ModuleType:
    """
    Return the module of fused entry points (:mod:`trajga_ros.fast.population`).

    Whether to use them is decided by :func:`available` when an object is built (a model made
    before ``TRAJGA_NO_COMPILE=1`` was set keeps its kernels).

    :raises KernelsUnavailable: when numba (or a kernel module) cannot be imported.
    """
    loaded = _loaded()
    if isinstance(loaded, str):
        raise KernelsUnavailable(loaded)
    return loaded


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
    """
    Tell (best effort, from the files present) whether a warm-up only loads kernels.

    (:func:`trajga_ros.planning.warm.warm_up`.)
    """
    names = [name for _, _, files in os.walk(cache_directory()) for name in files]
    return all(any(name.startswith(module + '.') and name.endswith('.nbi') for name in names)
               for module in KERNEL_MODULES)


def remove_stale_caches(current: str, age: float = 3600.0) -> None:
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
    """Name the modules of this package whose sources the compiled kernels depend on."""
    return KERNEL_MODULES + SHARED_SOURCES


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
def _loaded() -> ModuleType | str:
    """
    Import numba, point its cache (module docstring), import the kernels.

    :return: :mod:`trajga_ros.fast.population`, or the reason (the exception, one line) why
        numba or a kernel module could not be imported.
    """
    try:
        from numba.core import config
    except Exception as error:  # noqa: BLE001 - any failure here is reported, with its type
        return f'numba cannot be imported: {type(error).__name__}: {error}'
    config.CACHE_DIR = cache_directory()
    for name in KERNEL_MODULES:
        try:
            importlib.import_module(f'trajga_ros.fast.{name}')
        except Exception as error:  # noqa: BLE001 - reported, with its type
            return f'kernel module trajga_ros.fast.{name} failed: {type(error).__name__}: {error}'
    return importlib.import_module('trajga_ros.fast.population')
