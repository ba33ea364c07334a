"""The arm from a URDF: the shipped file, other geometries, and every refusal with its reason."""

import math

import pytest
from trajga_ros.io.paths import config_path
from trajga_ros.io.urdf import parse_arm, UrdfError


def arm_urdf(*, l1=0.7, l2=0.4, axis1='0 0 1', axis2='0 0 1', kind1='revolute',
             kind2='revolute', origin1='0 0 0.1', origin2=None, rpy2='0 0 0', tip_origin=None,
             limit1='<limit lower="-1.0" upper="2.0" velocity="1.5"/>',
             limit2='<limit lower="0.0" upper="3.0" velocity="2.5"/>', tip='tool0',
             extra=''):
    """Build a planar two-link URDF; every piece can be replaced to make a bad one."""
    origin2 = origin2 if origin2 is not None else f'{l1} 0 0.05'
    tip_origin = tip_origin if tip_origin is not None else f'{l2} 0 0'
    return f"""<?xml version="1.0"?>
<robot name="arm">
  <link name="base_link"/><link name="upper"/><link name="fore"/><link name="{tip}"/>
  <joint name="shoulder" type="{kind1}">
    <parent link="base_link"/><child link="upper"/>
    <origin xyz="{origin1}" rpy="0 0 0"/><axis xyz="{axis1}"/>{limit1}
  </joint>
  <joint name="elbow" type="{kind2}">
    <parent link="upper"/><child link="fore"/>
    <origin xyz="{origin2}" rpy="{rpy2}"/><axis xyz="{axis2}"/>{limit2}
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="fore"/><child link="{tip}"/><origin xyz="{tip_origin}"/>
  </joint>
  {extra}
</robot>"""


def test_the_shipped_urdf_describes_the_papers_arm():
    arm = parse_arm(config_path('two_link_arm.urdf').read_text(), 'base_link', 'tool0')
    assert arm.joint_names == ('joint1', 'joint2')
    assert arm.link_lengths == (1.0, 1.0)
    assert arm.joint_limits == ((0.0, math.pi), (0.0, math.pi))
    assert arm.max_velocity == (1.0, 1.0)
    assert arm.joint_signs == (1, 1)


@pytest.mark.parametrize('l1, l2', [(0.7, 0.4), (0.01, 0.02), (3.0, 3.0), (1.0, 0.999)])
def test_other_link_lengths_and_limits_are_read(l1, l2):
    arm = parse_arm(arm_urdf(l1=l1, l2=l2), 'base_link', 'tool0')
    assert arm.joint_names == ('shoulder', 'elbow')
    assert arm.link_lengths == pytest.approx((l1, l2))
    assert arm.joint_limits == ((-1.0, 2.0), (0.0, 3.0))
    assert arm.max_velocity == (1.5, 2.5)


def test_a_negative_axis_flips_the_joints_sign_and_limits():
    arm = parse_arm(arm_urdf(axis1='0 0 -1', axis2='0 0 -2'), 'base_link', 'tool0')
    assert arm.joint_signs == (-1, -1)
    assert arm.joint_limits == ((-2.0, 1.0), (-3.0, 0.0))


def test_a_continuous_joint_turns_a_full_circle():
    arm = parse_arm(arm_urdf(kind1='continuous', limit1='<limit velocity="1.0"/>'),
                    'base_link', 'tool0')
    assert arm.joint_limits[0] == (-math.pi, math.pi)


def test_fixed_links_elsewhere_are_ignored():
    camera = ('<link name="camera"/><joint name="camera_joint" type="fixed"><parent '
              'link="base_link"/><child link="camera"/><origin xyz="0.3 0.2 1.0" '
              'rpy="0 0.5 0"/></joint>')
    assert parse_arm(arm_urdf(extra=camera), 'base_link', 'tool0').link_lengths == (0.7, 0.4)


@pytest.mark.parametrize('urdf, base, tip, words', [
    ('<robot', 'base_link', 'tool0', 'not valid XML'),
    ('<sdf/>', 'base_link', 'tool0', 'not <robot>'),
    (arm_urdf(), 'base_link', 'gripper', "no joint has 'gripper'"),
    (arm_urdf(), 'world', 'tool0', "not connected to 'world'"),
    (arm_urdf(kind2='prismatic'), 'base_link', 'tool0', 'exactly two revolute'),
    (arm_urdf(axis1='0 1 0'), 'base_link', 'tool0', 'tilted'),
    (arm_urdf(axis2='0.1 0 1'), 'base_link', 'tool0', 'tilted'),
    (arm_urdf(axis1='0 0 0'), 'base_link', 'tool0', 'no direction'),
    (arm_urdf(rpy2='0 0 0.3'), 'base_link', 'tool0', 'rotated'),
    (arm_urdf(origin2='0.5 0.2 0'), 'base_link', 'tool0', r'must be \(L, 0, z\)'),
    (arm_urdf(origin1='0.2 0 0'), 'base_link', 'tool0', r'must be \(0, 0, z\)'),
    (arm_urdf(tip_origin='0 0 0.3'), 'base_link', 'tool0', r'must be \(L, 0, z\)'),
    (arm_urdf(limit1=''), 'base_link', 'tool0', 'no <limit>'),
    (arm_urdf(limit2='<limit lower="1" upper="1" velocity="1"/>'), 'base_link', 'tool0',
     'lower < upper'),
    (arm_urdf(limit2='<limit lower="0" upper="1" velocity="0"/>'), 'base_link', 'tool0',
     'must be > 0'),
    (arm_urdf(limit2='<limit lower="0" upper="nan" velocity="1"/>'), 'base_link', 'tool0',
     'not a finite number'),
    (arm_urdf(limit2='<limit lower="0" upper="1"/>'), 'base_link', 'tool0', 'no velocity'),
    (arm_urdf(origin2='1 zero 0'), 'base_link', 'tool0', 'not three finite numbers'),
], ids=['not-xml', 'not-robot', 'no-tip', 'other-base', 'prismatic', 'tilted-1', 'tilted-2',
        'zero-axis', 'rotated', 'y-offset', 'base-offset', 'tip-out-of-line', 'no-limit',
        'empty-range', 'zero-velocity', 'nan-limit', 'no-velocity', 'bad-number'])
def test_anything_else_is_refused_with_the_reason(urdf, base, tip, words):
    with pytest.raises(UrdfError, match=words):
        parse_arm(urdf, base, tip)


def test_a_third_revolute_joint_is_refused():
    wrist = ('<link name="hand"/><joint name="wrist" type="revolute"><parent link="tool0"/>'
             '<child link="hand"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>'
             '<limit lower="0" upper="1" velocity="1"/></joint>')
    with pytest.raises(UrdfError, match='wrist'):
        parse_arm(arm_urdf(extra=wrist), 'base_link', 'tool0')
    # With the wrist in the chain (tip = hand), the chain has three movable joints.
    with pytest.raises(UrdfError, match='exactly two revolute'):
        parse_arm(arm_urdf(extra=wrist), 'base_link', 'hand')
