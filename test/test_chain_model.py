"""URDF -> chain model: parsing the shared robots, refusals with reasons, FK against Pinocchio."""

from __future__ import annotations

import os

import numpy as np
import pytest
from trajga_ros.io.paths import config_path
from trajga_ros.robot import Robot
from trajga_ros.robot.chain import kinematics, model, urdf
from trajga_ros.robot.chain.robot import ChainRobot

ROBOTS = str(config_path('robots'))
PLANAR = str(config_path('scenarios', 'planar_chains', 'robots'))
PANDA = (f'{ROBOTS}/panda/panda.urdf', 'panda_link0', 'panda_hand')
UR5 = (f'{ROBOTS}/ur5/ur5.urdf', 'offset_link', 'ee_link')
PANDA_JOINTS = tuple(f'panda_joint{i}' for i in range(1, 8))
UR5_JOINTS = ('shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint', 'wrist_1_joint',
              'wrist_2_joint', 'wrist_3_joint')

TINY = """<robot name="tiny">
  <link name="base"/>
  <link name="a"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="b"><collision><geometry>{geometry}</geometry></collision></link>
  <joint name="j1" type="{kind}"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1"/></joint>
</robot>"""


def chain_of(source: str, base: str, tip: str, **options) -> model.ChainModel:
    return model.build(urdf.read_urdf(source), base, tip, **options)


def test_panda_chain():
    chain = chain_of(*PANDA, fixed_joints={'panda_finger_joint1': 0.04})
    assert chain.joint_names == PANDA_JOINTS
    assert np.allclose(chain.limits[0], [-2.9671, 2.9671])
    assert np.allclose(chain.velocity[-1], 2.61) or chain.velocity[-1] > 0
    names = {part.name for part in chain.links}
    # The fingers hang off the hand through fixed joints: they are part of the last segment.
    assert {'panda_hand', 'panda_leftfinger', 'panda_rightfinger', 'panda_link0'} <= names
    segment = {part.name: part.segment for part in chain.links}
    assert segment['panda_link0'] == -1 and segment['panda_leftfinger'] == 6
    pairs = {frozenset((chain.links[i].name, chain.links[j].name))
             for i, j in chain.self_pairs()}
    assert frozenset(('panda_link1', 'panda_link2')) not in pairs  # adjacent
    assert frozenset(('panda_hand', 'panda_link7')) not in pairs  # one segment


def test_ur5_chain_and_srdf():
    disabled = urdf.read_srdf_disabled(f'{ROBOTS}/ur5/ur5.srdf')
    chain = chain_of(*UR5, disabled=disabled)
    assert chain.joint_names == UR5_JOINTS
    names = [chain.links[i].name + ' ' + chain.links[j].name for i, j in chain.self_pairs()]
    for pair in disabled:
        assert ' '.join(sorted(pair)) not in {' '.join(sorted(n.split())) for n in names}


def test_planar_chain():
    chain = chain_of(f'{PLANAR}/example_planar3_000.urdf', 'base_link', 'tool0')
    assert chain.joint_names == ('joint1', 'joint2', 'joint3')
    position, _ = kinematics.tip_pose(chain, np.zeros(3))
    assert np.allclose(position, [0.631 + 0.446 + 0.501, 0, 0])
    position, _ = kinematics.tip_pose(chain, np.array([np.pi / 2, 0, 0]))
    assert np.allclose(position, [0, 1.578, 0], atol=1e-12)


def test_planned_subset_and_reorder():
    chain = chain_of(*PANDA, joints=list(reversed(PANDA_JOINTS[:6])),
                     fixed_joints={'panda_joint7': 0.3})
    assert chain.joint_names == PANDA_JOINTS[:6]
    full = chain_of(*PANDA)
    q = np.array([0.1, -0.2, 0.3, -1.5, 0.2, 1.0])
    assert np.allclose(kinematics.tip_pose(chain, q)[0],
                       kinematics.tip_pose(full, np.r_[q, 0.3])[0], atol=1e-12)


@pytest.mark.parametrize('change, reason', [
    ({'tip': 'nowhere'}, "tip_link 'nowhere' is not a link"),
    ({'base': 'b', 'tip': 'a'}, 'no chain from base_link'),
    ({'kind': 'floating'}, 'is floating'),
    ({'kind': 'planar'}, 'is planar'),
    ({'geometry': '<mesh filename="/nonexistent/x.stl"/>'}, 'cannot be read'),
    ({'geometry': '<mesh filename="relative.stl"/>'}, 'relative but the URDF was given as a '
                                                     'string'),
    ({'geometry': '<torus radius="1"/>'}, 'unknown geometry'),
    ({'joints': ['j9']}, "unknown joint 'j9'"),
])
def test_refusals_say_why(change, reason):
    text = TINY.format(geometry=change.get('geometry', '<sphere radius="0.05"/>'),
                       kind=change.get('kind', 'revolute'))
    with pytest.raises(ValueError, match=reason):
        ChainRobot.from_urdf(text, change.get('base', 'base'), change.get('tip', 'b'),
                             joints=change.get('joints'), compiled=False)


def test_refusal_is_a_value_error_subclass(tmp_path):
    bad = tmp_path / 'broken.stl'
    bad.write_text('this is not a mesh')
    text = TINY.format(geometry=f'<mesh filename="file://{bad}"/>', kind='revolute')
    with pytest.raises(urdf.URDFError, match='cannot be read|holds no triangle'):
        ChainRobot.from_urdf(text, 'base', 'b', compiled=False)
    assert issubclass(urdf.URDFError, ValueError)
    with pytest.raises(ValueError, match='not well-formed'):
        urdf.read_urdf('<robot><link name="a"></robot>')


def test_package_uri_without_index_says_so():
    try:
        import ament_index_python  # noqa: F401
    except ImportError:
        with pytest.raises(ValueError, match='ament'):
            urdf.resolve_mesh('package://nope/meshes/a.stl', None)
    else:
        with pytest.raises(ValueError, match="package 'nope_h4_missing'"):
            urdf.resolve_mesh('package://nope_h4_missing/meshes/a.stl', None)


def test_relative_and_file_uris(tmp_path):
    assert urdf.resolve_mesh('m/a.stl', str(tmp_path)) == os.path.join(tmp_path, 'm/a.stl')
    assert urdf.resolve_mesh('file:///x/y.stl', None) == '/x/y.stl'


def test_chain_robot_is_a_robot():
    robot = ChainRobot.from_urdf(f'{PLANAR}/example_planar3_000.urdf', 'base_link', 'tool0',
                                 compiled=False)
    assert isinstance(robot, Robot)
    assert robot.dof == 3 and robot.within_limits(np.zeros(3))
    assert not robot.within_limits(np.array([0.0, 3.0, 0.0]))


@pytest.mark.parametrize('robot', [PANDA, UR5])
def test_forward_kinematics_matches_pinocchio(robot):
    pinocchio = pytest.importorskip('pinocchio')
    source, base, tip = robot
    chain = chain_of(source, base, tip)
    pin_model = pinocchio.buildModelFromUrdf(source)
    data = pin_model.createData()
    base_id, tip_id = pin_model.getFrameId(base), pin_model.getFrameId(tip)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = rng.uniform(chain.limits[:, 0], chain.limits[:, 1])
        full = pinocchio.neutral(pin_model)
        for name, value in zip(chain.joint_names, q):
            joint = pin_model.joints[pin_model.getJointId(name)]
            full[joint.idx_q] = value
        pinocchio.framesForwardKinematics(pin_model, data, full)
        relative = data.oMf[base_id].inverse() * data.oMf[tip_id]
        position, quaternion = kinematics.tip_pose(chain, q)
        assert np.allclose(position, relative.translation, atol=1e-9)
        rotation = kinematics.axis_rotation(np.array([1.0, 0, 0]), 0.0)
        expected = pinocchio.Quaternion(relative.rotation).coeffs()  # x, y, z, w
        assert np.allclose(np.abs(np.dot(quaternion, expected)), 1.0, atol=1e-9)
        assert rotation.shape == (3, 3)


def test_joint_frames_give_the_jacobian():
    chain = chain_of(*PANDA)
    rng = np.random.default_rng(3)
    q = rng.uniform(chain.limits[:, 0], chain.limits[:, 1])
    axes, origins = kinematics.joint_frames(chain, q)
    tip = kinematics.tip_pose(chain, q)[0]
    jacobian = np.cross(axes, tip - origins).T
    step = 1e-6
    numeric = np.stack([(kinematics.tip_pose(chain, q + step * e)[0]
                         - kinematics.tip_pose(chain, q - step * e)[0]) / (2 * step)
                        for e in np.eye(7)], axis=1)
    assert np.allclose(jacobian, numeric, atol=1e-7)
    assert np.allclose(np.linalg.norm(axes, axis=-1), 1.0)


def test_quaternion_roundtrip():
    from scipy.spatial.transform import Rotation
    rotations = Rotation.random(50, random_state=5)
    ours = kinematics.quaternion(rotations.as_matrix())
    theirs = rotations.as_quat()
    assert np.allclose(np.abs(np.sum(ours * theirs, axis=1)), 1.0, atol=1e-12)


HELD = """<robot name="held">
  <link name="base"/>
  <link name="a"/>
  <link name="b"/>
  <link name="finger"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="twin"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0.3 0 0"/><axis xyz="1 0 0"/><limit lower="0" upper="0.2" velocity="0.5"/>
  </joint>
  <joint name="grip" type="prismatic"><parent link="b"/><child link="finger"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" velocity="0.1"/></joint>
  <joint name="grip2" type="prismatic"><parent link="b"/><child link="twin"/>
    <axis xyz="0 1 0"/><limit lower="-0.04" upper="0" velocity="0.1"/>
    <mimic joint="grip" multiplier="-1"/></joint>
</robot>"""


def test_held_and_mimic_joints_and_prismatic():
    chain = chain_of(HELD, 'base', 'b', fixed_joints={'grip': 0.03})
    assert chain.joint_names == ('j1', 'slide')
    assert list(chain.prismatic) == [False, True]
    assert np.allclose(chain.limits[0], [-2 * np.pi, 2 * np.pi])  # continuous: a turn each way
    parts = {part.name: part for part in chain.links}
    assert np.allclose(parts['finger'].pose[:3, 3], [0, 0.03, 0])
    assert np.allclose(parts['twin'].pose[:3, 3], [0, -0.03, 0])  # mimics grip, times -1
    position, _ = kinematics.tip_pose(chain, np.array([np.pi / 2, 0.1]))
    assert np.allclose(position, [0, 0.4, 0], atol=1e-12)
    with pytest.raises(ValueError, match='outside its limits'):
        chain_of(HELD, 'base', 'b', fixed_joints={'grip': 0.5})
    with pytest.raises(ValueError, match='mimics the planned joint'):
        chain_of(HELD.replace('<parent link="b"/><child link="twin"/>',
                              '<parent link="a"/><child link="twin"/>')
                 .replace('mimic joint="grip"', 'mimic joint="slide"'), 'base', 'b')
