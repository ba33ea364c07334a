"""
Where the compiled kernels are cached, and what warm-up says (trajga_ros.fast).

No test compiles anything: a cold compilation takes tens of seconds; the kernels the other
tests use are warmed once per machine like any other run's.
"""

import os

from support.kernels import COMPILED
from trajga_ros import fast
from trajga_ros.planning import warm


def test_the_cache_is_beside_the_sources_when_writable(monkeypatch):
    monkeypatch.delenv('NUMBA_CACHE_DIR', raising=False)
    directory = fast.cache_directory()
    assert os.path.dirname(directory) == os.path.join(os.path.dirname(fast.__file__),
                                                      '__pycache__')
    # Named for the sources: a changed kernel is compiled afresh, never loaded stale.
    assert os.path.basename(directory) == f'numba-{fast._source_hash()}'


def test_the_cache_moves_to_the_user_cache_when_the_tree_is_read_only(monkeypatch, tmp_path):
    monkeypatch.delenv('NUMBA_CACHE_DIR', raising=False)
    monkeypatch.setenv('XDG_CACHE_HOME', str(tmp_path))
    in_tree = os.path.join(os.path.dirname(fast.__file__), '__pycache__')
    writable = fast._writable
    monkeypatch.setattr(fast, '_writable',
                        lambda path: not path.startswith(in_tree) and writable(path))
    directory = fast.cache_directory()
    assert directory.startswith(str(tmp_path / 'trajga_ros'))
    assert os.path.isdir(directory)


def test_numba_cache_dir_replaces_the_base(monkeypatch, tmp_path):
    monkeypatch.setenv('NUMBA_CACHE_DIR', str(tmp_path))
    assert fast.cache_directory().startswith(str(tmp_path / 'trajga_ros-numba-'))


@COMPILED
def test_warm_up_says_so_only_when_it_compiles(monkeypatch):
    messages = []
    warm.warm_up(messages.append)
    assert fast.cache_is_warm() and messages == []
    monkeypatch.setattr(fast, 'cache_is_warm', lambda: False)
    seconds = warm.warm_up(messages.append)
    assert seconds > 0.0 and len(messages) == 1 and 'once per machine' in messages[0]


def test_the_environment_disables_the_kernels(monkeypatch):
    monkeypatch.setenv(fast.DISABLE_VARIABLE, '1')
    assert not fast.available() and warm.warm_up() == 0.0
