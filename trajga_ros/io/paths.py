"""
Where the package's data (``config/``: parameter files and scenarios) is found.

In order: the ament index (a colcon or ROS install), ``<sys.prefix>/share/trajga_ros`` (a pip
install with data files), then the source checkout this module lives in (an editable pip
install, which does not install data files).
"""

from __future__ import annotations

from pathlib import Path
import sys

PACKAGE = 'trajga_ros'

#: The source checkout: the folder above the ``trajga_ros`` package.
_SOURCE_ROOT = Path(__file__).resolve().parents[2]


def _ament_share_directory() -> tuple[Path | None, str]:
    """Ask the ament index; return the folder (or None) and what was tried."""
    try:
        from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
    except ImportError:
        return None, 'the ament index (ament_index_python is not installed)'
    try:
        return Path(get_package_share_directory(PACKAGE)), 'the ament index'
    except (PackageNotFoundError, OSError, ValueError) as exc:
        # OSError: AMENT_PREFIX_PATH is not set, outside a sourced ROS environment.
        return None, f'the ament index ({exc})'


def share_directory() -> Path:
    """
    Locate the folder that holds the package's ``config/``.

    :return: the share directory (or the source checkout), which contains ``config/``.
    :raises FileNotFoundError: when no candidate has a ``config/`` folder; the message lists
        every place tried.
    """
    ament, tried_ament = _ament_share_directory()
    tried = [] if ament is not None else [tried_ament]
    for candidate in (ament, Path(sys.prefix) / 'share' / PACKAGE, _SOURCE_ROOT):
        if candidate is None:
            continue
        if (candidate / 'config').is_dir():
            return candidate
        tried.append(str(candidate))
    raise FileNotFoundError(f'cannot find the config/ folder of {PACKAGE}; tried: '
                            f'{"; ".join(tried)}')


def config_path(*parts: str) -> Path:
    """
    Return a path inside the package's ``config/`` folder, e.g. ``config_path('scenarios')``.

    :param parts: path components below ``config/``.
    :return: the path (not checked for existence).
    :raises FileNotFoundError: when the ``config/`` folder itself cannot be found.
    """
    return share_directory().joinpath('config', *parts)
