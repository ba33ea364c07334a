"""
``trajga plan --json`` on the shipped planar chains, in a fresh process, as a user runs it.

The robot is loaded by :func:`trajga_ros.cli.plan_chain.load_robot` (``ChainRobot.from_urdf``);
the kernels are warmed up before the planner's clock starts: no compiled function gains a
signature (is compiled or loaded from numba's cache) while the planner runs.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
import subprocess
import sys

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / 'config' / 'scenarios' / 'planar_chains'
#: The two-link arm's ``--json`` keys plus the chain's (docs/cli.md, "Serial arms").
CHAIN_KEYS = {'feasible', 'reason', 'cost', 'cost_deg', 'joint_names', 'joint_path', 'ee_path',
              'interior_points', 'trajectory', 'generations', 'evaluations', 'plan_time_s',
              'seed', 'outcome', 'outcome_name'}
MARK = 'SIGNATURES '
ENTRY_POINTS = ('chain_kernels.distances_many', 'chain_kernels.clearance_many',
                'chain_kernels.certify_paths')

#: Run ``trajga plan`` with the planner wrapped: the compiled functions' signature counts (every
#: numba dispatcher of trajga_ros) when it is called and when it returns, on stderr.
SCRIPT = f"""
import json, sys
from trajga_ros.cli import plan_chain
from trajga_ros.cli.main import main

def counts():
    found = {{}}
    for name, module in list(sys.modules.items()):
        if name.startswith('trajga_ros.'):
            for attribute, value in vars(module).items():
                if hasattr(value, 'signatures') and hasattr(value, 'py_func'):
                    found[f'{{name}}.{{attribute}}'] = len(value.signatures)
    return found

planner = plan_chain.plan

def wrapped(*args, **kwargs):
    before = counts()
    result = planner(*args, **kwargs)
    print({MARK!r} + json.dumps([before, counts()]), file=sys.stderr)
    return result

plan_chain.plan = wrapped
sys.exit(main(sys.argv[1:]))
"""


def _run(scene: str, *options: str) -> tuple[int, dict, tuple[dict, dict]]:
    env = dict(os.environ, PYTHONPATH=str(ROOT), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    done = subprocess.run([sys.executable, '-c', SCRIPT, 'plan', str(SCENES / scene), '--json',
                           *options], capture_output=True, text=True, env=env, timeout=600,
                          cwd=ROOT)
    lines = [line for line in done.stderr.splitlines() if line.startswith(MARK)]
    assert lines, done.stderr
    before, after = json.loads(lines[-1][len(MARK):])
    return done.returncode, json.loads(done.stdout), (before, after)


@pytest.mark.parametrize('scene', ['example_planar3_006.yaml', 'example_planar3_011.yaml'])
def test_a_shipped_planar_chain_plans_with_warm_kernels(scene):
    status, data, (before, after) = _run(scene, '--seed', '1')
    assert status == 0, data
    assert CHAIN_KEYS | {'base_link', 'tip_link', 'weights'} <= set(data)
    assert data['feasible'] and data['outcome_name'] == 'SUCCEEDED'
    n = len(data['joint_names'])
    assert n == 3 and all(len(q) == n for q in data['joint_path'])
    assert all(len(p) == 3 for p in data['ee_path'])
    assert all(len(point['positions']) == n for point in data['trajectory'])
    # The entry points the chain robot calls from Python (their helpers compile inside them).
    for name in ENTRY_POINTS:
        assert before[f'trajga_ros.fast.{name}'] >= 1, name
    # Nothing compiled (or loaded) inside the planner's budget.
    assert after == before
