"""
Tests of ``trajga demo --robot panda``: a Panda among a MotionBenchMaker scene, end to end.

The installed ``trajga`` runs the demo as a user does (the planner and the fake arm as
processes); the recorded execution is then held against the scene by the independent checker,
as ``make demo ROBOT=panda`` does: the box scene sent as collision objects (once the planner
reads them: skipped, saying why, before), and the same problem without obstacles (self-collision
only). Bad demo arguments end with status 2 before any node starts.
"""

from __future__ import annotations

import importlib.util
import json
import os
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest
from trajga_ros.io.chain_scenario import load_any_scenario
from trajga_ros.io.paths import config_path
import yaml

from benchmarks.chain_check import check_path

pytestmark = pytest.mark.timeout(400)

TRAJGA = str(Path(sys.executable).parent / 'trajga')
PANDA_BOX = str(config_path('scenarios', 'arms', 'panda', 'box', '0001.yaml'))


def trajga(*args: str, timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run([TRAJGA, 'demo', *args], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL, env=os.environ.copy())


def scene_inputs_available() -> bool:
    """Tell whether the planner reads collision_objects (the scene inputs' module is there)."""
    return importlib.util.find_spec('trajga_ros.ros.requests.scene_inputs') is not None


def free_panda(tmp_path: Path) -> str:
    """Write the box scene's Panda problem without its obstacles; return the file."""
    data = yaml.safe_load(Path(PANDA_BOX).read_text(encoding='utf-8'))
    for key in ('urdf', 'srdf'):
        data['robot'][key] = str((Path(PANDA_BOX).parent / data['robot'][key]).resolve())
    data['obstacles'] = {}
    data['name'] = 'panda_free'
    path = tmp_path / 'panda_free.yaml'
    path.write_text(yaml.safe_dump(data), encoding='utf-8')
    return str(path)


@pytest.mark.parametrize('scene', [
    'free',
    pytest.param('box', marks=pytest.mark.skipif(
        not scene_inputs_available(), reason='the planner does not read collision_objects on '
        'this branch (ros/requests/scene_inputs comes with the scene branch)')),
])
def test_the_panda_demo_executes_a_goal_and_the_checker_passes_every_sample(
        tmp_path: Path, scene: str) -> None:
    source = PANDA_BOX if scene == 'box' else free_panda(tmp_path)
    record_file = tmp_path / 'demo.json'
    done = trajga('--robot', 'panda', '--scenario', source, '--time-scale', '2', '--seed', '1',
                  '--record', str(record_file), timeout=380.0)
    assert done.returncode == 0, done.stdout + done.stderr
    scenario = load_any_scenario(source)
    objects = 7 if scene == 'box' else 0
    assert 'planner ready: serial arm panda: 7 joints' in done.stdout
    assert f'scene {scenario.name}: {objects} collision objects published on ' \
        'collision_objects' in done.stdout
    assert 'trajga demo: result: SUCCEEDED [request 1]' in done.stdout
    assert 'stopped planner_node (exit 0) and fake_arm_node (exit 0)' in done.stdout
    record = json.loads(record_file.read_text(encoding='utf-8'))
    path = np.array(record['joint_path'])
    assert record['joint_names'] == list(scenario.robot.joints)
    assert np.max(np.abs(path[0] - scenario.start)) < 1e-3
    assert np.max(np.abs(path[-1] - scenario.target_joints)) < 1e-3
    assert len(path) > 20
    spec = scenario.robot
    verdict = check_path(str(spec.urdf), str(spec.srdf), record['joint_names'], {},
                         spec.base_link, scenario.obstacles, path, scenario.clearance)
    assert verdict.ok, (verdict.reason, verdict.segment)


@pytest.mark.parametrize('words, message', [
    (['--robot', 'panda', '--scenario', str(config_path('scenarios',
                                                        'paper_one_obstacle_neg.yaml'))],
     'is a two-link scenario: run it without --robot'),
    (['--record', 'x.json'], '--record needs --robot'),
    (['--robot', 'pr2'], "invalid choice: 'pr2'"),
])
def test_bad_demo_arguments_end_with_status_2(words: list[str], message: str) -> None:
    done = trajga(*words, timeout=60.0)
    assert done.returncode == 2
    assert message in done.stderr
    assert 'started planner_node' not in done.stdout
