"""Tests of ros.requests.chain_arm and ros.planner.chain_loader: a chain read, built, held."""

from __future__ import annotations

import re
import threading
from typing import Any

import numpy as np
import pytest
from support.waiting import wait_for
from trajga_ros.io.paths import config_path
from trajga_ros.robot.chain.urdf import URDFError
from trajga_ros.ros.planner import chain_loader
from trajga_ros.ros.planner.chain_loader import ChainLoader
from trajga_ros.ros.requests.chain_arm import build_arm, held_values, read_chain

PANDA = config_path('robots', 'panda')
JOINTS = tuple(f'panda_joint{i}' for i in range(1, 8))


def panda_xml() -> str:
    text = (PANDA / 'panda.urdf').read_text(encoding='utf-8')
    return re.sub(r'filename="(?!/|file://|package://)([^"]+)"',
                  lambda m: f'filename="file://{(PANDA / m.group(1)).resolve()}"', text)


def test_a_chain_is_read_with_its_planned_and_held_joints() -> None:
    source = read_chain(panda_xml(), 'panda_link0', 'panda_hand', JOINTS[:5])
    assert source.joint_names == JOINTS[:5]
    assert source.held_joints[:2] == JOINTS[5:]
    assert 'panda: 5 joints' in source.summary() and 'no SRDF' in source.summary()
    everything = read_chain(panda_xml(), 'panda_link0', 'panda_hand',
                            srdf=(PANDA / 'panda.srdf').read_text(encoding='utf-8'))
    assert everything.joint_names == JOINTS and everything.disabled
    assert held_values(source, {'panda_joint7': 0.5, 'other': 1.0}) == {'panda_joint7': 0.5}


@pytest.mark.parametrize('xml, base, tip, joints, reason', [
    ('/etc/hostname', 'panda_link0', 'panda_hand', (), 'robot_description is not XML'),
    ('<robot', 'panda_link0', 'panda_hand', (), 'not well-formed XML'),
    (None, 'base_link', 'panda_hand', (), "'base_link'"),
    (None, 'panda_link0', 'tool0', (), "'tool0'"),
    (None, 'panda_link0', 'panda_hand', ('nope',), "unknown joint 'nope'"),
])
def test_a_urdf_without_the_chain_is_refused_with_the_reason(xml: Any, base: str, tip: str,
                                                             joints: tuple, reason: str) -> None:
    with pytest.raises(URDFError, match=re.escape(reason)):
        read_chain(panda_xml() if xml is None else xml, base, tip, joints)


def test_mesh_names_a_topic_cannot_resolve_are_refused_with_the_reason() -> None:
    relative = (PANDA / 'panda.urdf').read_text(encoding='utf-8')
    with pytest.raises(URDFError, match='is relative but the URDF was given as a string'):
        read_chain(relative, 'panda_link0', 'panda_hand')
    packaged = relative.replace('filename="meshes/', 'filename="package://no_such_package/')
    # Without ament_index_python: refused saying so; with it: the package is not there.
    with pytest.raises(URDFError, match='ament'):
        read_chain(packaged, 'panda_link0', 'panda_hand')


def test_holding_rebuilds_only_for_other_values() -> None:
    source = read_chain(panda_xml(), 'panda_link0', 'panda_hand', JOINTS[:6])
    arm = build_arm(source)
    assert arm.holding({}) is arm and arm.holding({'panda_joint7': 0.0}) is arm
    moved = arm.holding({'panda_joint7': 1.0})
    assert moved.holding({'panda_joint7': 1.0 + 1e-9}) is moved
    assert arm.holding({'panda_joint7': 1.0}) is moved  # kept, not rebuilt
    q = np.zeros(6)
    assert not np.allclose(moved.robot.tip_pose(q)[1], arm.robot.tip_pose(q)[1])
    with pytest.raises(URDFError, match='outside its limits'):
        arm.holding({'panda_joint7': 10.0})


class Events:
    def __init__(self) -> None:
        self.ready: list[Any] = []
        self.failed: list[tuple[Any, str]] = []

    def on_ready(self, arm: Any, seconds: float) -> None:
        self.ready.append(arm)

    def on_failed(self, source: Any, reason: str) -> None:
        self.failed.append((source, reason))


def test_a_newer_source_supersedes_a_build_and_a_failure_keeps_the_arm(
        monkeypatch: pytest.MonkeyPatch) -> None:
    gates: dict[int, threading.Event] = {}
    real = chain_loader.build_arm

    def gated(source: Any, held: Any = None) -> Any:
        assert gates[len(source.joint_names)].wait(30.0)
        if len(source.joint_names) == 5:
            raise URDFError('mesh missing')
        return real(source, held)
    monkeypatch.setattr(chain_loader, 'build_arm', gated)
    events = Events()
    loader = ChainLoader(events.on_ready, events.on_failed)
    seven = read_chain(panda_xml(), 'panda_link0', 'panda_hand')
    six = read_chain(panda_xml(), 'panda_link0', 'panda_hand', JOINTS[:6])
    five = read_chain(panda_xml(), 'panda_link0', 'panda_hand', JOINTS[:5])
    gates.update({7: threading.Event(), 6: threading.Event(), 5: threading.Event()})
    loader.load(seven)
    loader.load(six)  # supersedes seven, whose result is dropped
    assert loader.pending is six and loader.arm is None
    gates[7].set()
    gates[6].set()
    assert wait_for(lambda: loader.arm is not None)
    assert loader.arm.joint_names == JOINTS[:6] and loader.pending is None
    assert [arm.joint_names for arm in events.ready] == [JOINTS[:6]]
    kept = loader.arm
    loader.load(five)
    gates[5].set()
    assert wait_for(lambda: events.failed)
    assert events.failed[0][1] == 'mesh missing'
    assert loader.arm is kept and loader.pending is None
    loader.drop()
    assert loader.arm is None
    loader.stop()
