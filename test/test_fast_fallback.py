"""
The compiled kernels never disappear without a word (trajga_ros.fast).

numba is a declared dependency: when it, or a kernel module, cannot be imported, asking for the
kernels raises KernelsUnavailable naming the exception, and an entry point that goes on with
the numpy reference says so on stderr. Only TRAJGA_NO_COMPILE=1 selects the reference quietly.
The broken imports are made in child processes (``sys.modules[name] = None`` makes an import
of ``name`` fail), so this process keeps its kernels.
"""

import os
from pathlib import Path
import subprocess
import sys

import pytest
from trajga_ros import fast

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / 'config' / 'scenarios' / 'paper_one_obstacle_pos.yaml'


def _run(code, blocked=(), disabled=False, timeout=120):
    """Run ``code`` in a child Python with the modules ``blocked`` unimportable."""
    prelude = 'import sys\n' + ''.join(f'sys.modules[{name!r}] = None\n' for name in blocked)
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join([str(ROOT), str(ROOT / 'test')])}
    env.pop(fast.DISABLE_VARIABLE, None)
    if disabled:
        env[fast.DISABLE_VARIABLE] = '1'
    return subprocess.run([sys.executable, '-c', prelude + code], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_the_kernels_load_unless_disabled():
    """A run without working kernels fails here (not a skip), unless it asked for numpy."""
    if fast.disabled():
        assert fast.backend() is fast.Backend.REFERENCE
        assert fast.status() == f'numpy reference ({fast.DISABLE_VARIABLE}=1)'
        return
    assert fast.failure() is None, fast.status()
    assert fast.available() and fast.status() == 'compiled (numba)'


CHECK = """
from trajga_ros import fast
try:
    fast.available()
except fast.KernelsUnavailable as error:
    print('raised:', error.reason)
    print('message:', error)
print('status:', fast.status())
print('chosen:', fast.choose(lambda line: print('report:', line)).name)
print('then:', fast.available(), fast.backend().name)
"""


@pytest.mark.parametrize('blocked, named', [
    ('numba', 'numba cannot be imported: ModuleNotFoundError'),
    ('trajga_ros.fast.grid_kernel', 'kernel module trajga_ros.fast.grid_kernel failed: '
                                    'ModuleNotFoundError'),
])
def test_missing_kernels_raise_naming_the_exception_until_an_entry_point_accepts(blocked,
                                                                                  named):
    lines = dict(line.split(': ', 1) for line in _run(CHECK, [blocked]).stdout.splitlines())
    assert lines['raised'].startswith(named)
    assert f'{fast.DISABLE_VARIABLE}=1' in lines['message']
    assert lines['status'].startswith('numpy reference: compiled kernels unavailable: ' + named)
    assert lines['report'].startswith('running the numpy reference')
    assert named in lines['report']
    assert lines['chosen'] == 'REFERENCE' and lines['then'] == 'False REFERENCE'


def test_disabled_is_quiet():
    lines = dict(line.split(': ', 1) for line in _run(CHECK, ['numba'], True).stdout.splitlines())
    assert 'raised' not in lines and 'report' not in lines
    assert lines['status'] == f'numpy reference ({fast.DISABLE_VARIABLE}=1)'
    assert lines['chosen'] == 'REFERENCE'


PLAN = f"""
from trajga_ros.cli.main import main
sys.exit(main(['plan', {str(SCENARIO)!r}, '--preset', 'default', '--seed', '3']))
"""


def test_trajga_plan_without_numba_plans_and_says_why_on_stderr():
    run = _run(PLAN, ['numba'])
    assert run.returncode == 0, run.stderr
    assert 'succeeded' in run.stdout
    said = [line for line in run.stderr.splitlines() if 'numpy reference' in line]
    assert len(said) == 1 and 'numba cannot be imported: ModuleNotFoundError' in said[0]
    quiet = _run(PLAN, ['numba'], disabled=True)
    assert quiet.returncode == 0 and 'numpy reference' not in quiet.stderr
    # The same numpy reference either way: the same seed gives the same path.
    cost = [[line for line in out.splitlines() if line.strip().startswith(('T =', 'interior'))]
            for out in (run.stdout, quiet.stdout)]
    assert cost[0] == cost[1] and len(cost[0]) == 2
