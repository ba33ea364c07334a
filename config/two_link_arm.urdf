<?xml version="1.0"?>
<!--
  The arm of Tian & Collins (2004): two revolute joints about +z in the x-y plane of base_link,
  links of 1.0 m, both joints limited to 0..pi rad, 1.0 rad/s. trajga_ros reads joint names,
  link lengths and limits from this (topic robot_description); the convention is in docs/ros.md ("The arm from a URDF").
  The links are stacked 5 cm apart in z so that they can cross over each other when drawn.
-->
<robot name="two_link_arm">
  <material name="grey"><color rgba="0.6 0.6 0.6 1.0"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1.0"/></material>

  <link name="base_link">
    <visual>
      <geometry><cylinder radius="0.08" length="0.05"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="3.141592653589793" velocity="1.0" effort="10.0"/>
  </joint>

  <link name="link1">
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="1.0"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="3.141592653589793" velocity="1.0" effort="10.0"/>
  </joint>

  <link name="link2">
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="1.0"/></geometry>
      <material name="blue"/>
    </visual>
  </link>

  <joint name="tool0_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool0"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tool0"/>
</robot>
