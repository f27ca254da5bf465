<?xml version="1.0"?>
<!--
  The differential-drive base of paper_wmm.urdf without its arm, for mounting other arms
  (WMM.mount). Same parameters: half track b = 0.04 m (wheel joints, +-y), wheel radius
  r = 0.04 m (wheel collision cylinders), wheel speed limit 30 rad/s. The frame "arm_mount" is
  D = 0.25 m ahead of the axle centre on top of the chassis (z = 0.10 m).
  base_link sits on the ground under the centre of the wheel axle, x forward, z up.
-->
<robot name="diff_drive_base">
  <material name="chassis_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="tyre_black"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="arm_orange"><color rgba="0.93 0.45 0.10 1"/></material>
  <material name="arm_blue"><color rgba="0.15 0.35 0.75 1"/></material>
  <material name="tool_red"><color rgba="0.85 0.10 0.10 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0.12 0 0.07"/>
      <geometry><box size="0.38 0.05 0.06"/></geometry>
      <material name="chassis_grey"/>
    </visual>
    <visual>
      <origin xyz="0.27 0 0.015"/>
      <geometry><sphere radius="0.015"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <inertial>
      <origin xyz="0.12 0 0.07"/>
      <mass value="9.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.11" iyz="0" izz="0.11"/>
    </inertial>
  </link>

  <link name="left_wheel">
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.015"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.015"/></geometry>
    </collision>
    <inertial>
      <mass value="0.3"/>
      <inertia ixx="0.00013" ixy="0" ixz="0" iyy="0.00024" iyz="0" izz="0.00013"/>
    </inertial>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.04 0.04"/>
    <axis xyz="0 1 0"/>
    <limit effort="5" velocity="30"/>
  </joint>

  <link name="right_wheel">
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.015"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.04" length="0.015"/></geometry>
    </collision>
    <inertial>
      <mass value="0.3"/>
      <inertia ixx="0.00013" ixy="0" ixz="0" iyy="0.00024" iyz="0" izz="0.00013"/>
    </inertial>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.04 0.04"/>
    <axis xyz="0 1 0"/>
    <limit effort="5" velocity="30"/>
  </joint>

  <link name="arm_mount"/>
  <joint name="arm_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="arm_mount"/>
    <origin xyz="0.25 0 0.10"/>
  </joint>
</robot>
