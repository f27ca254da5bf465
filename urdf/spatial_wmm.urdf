<?xml version="1.0"?>
<!--
  A test and example robot: the differential-drive base of diff_drive_base.urdf (b = 0.04 m,
  r = 0.04 m) carrying a small spatial 4-joint arm (yaw, shoulder pitch, elbow pitch, wrist roll)
  with a lateral elbow offset, so that its kinematics are not planar. End effector: "tool".
  Arm: shoulder 0.12 m above the yaw joint, upper arm 0.30 m, elbow offset 0.03 m along y,
  forearm 0.25 m, tool 0.08 m ahead and 0.02 m up of the wrist.
-->
<robot name="spatial_wmm">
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
  <material name="arm_green"><color rgba="0.20 0.60 0.30 1"/></material>
  <link name="arm_link0">
    <visual><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.03" length="0.05"/></geometry><material name="arm_green"/></visual>
    <inertial><mass value="0.5"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial>
  </link>
  <joint name="arm_yaw" type="revolute">
    <parent link="arm_mount"/><child link="arm_link0"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="20" velocity="2.0"/>
  </joint>
  <link name="arm_link1">
    <visual><origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.02" length="0.30"/></geometry><material name="arm_green"/></visual>
    <inertial><origin xyz="0.15 0 0"/><mass value="0.8"/><inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
  </link>
  <joint name="arm_shoulder" type="revolute">
    <parent link="arm_link0"/><child link="arm_link1"/>
    <origin xyz="0 0 0.12"/><axis xyz="0 1 0"/>
    <limit lower="-1.8" upper="1.8" effort="20" velocity="2.0"/>
  </joint>
  <link name="arm_link2">
    <visual><origin xyz="0.125 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.015" length="0.25"/></geometry><material name="arm_green"/></visual>
    <inertial><origin xyz="0.125 0 0"/><mass value="0.5"/><inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
  </link>
  <joint name="arm_elbow" type="revolute">
    <parent link="arm_link1"/><child link="arm_link2"/>
    <origin xyz="0.30 0.03 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2.5"/>
  </joint>
  <link name="arm_link3">
    <visual><origin xyz="0.04 0 0.01"/><geometry><box size="0.08 0.03 0.03"/></geometry><material name="arm_green"/></visual>
    <inertial><mass value="0.2"/><inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.00005"/></inertial>
  </link>
  <joint name="arm_wrist" type="revolute">
    <parent link="arm_link2"/><child link="arm_link3"/>
    <origin xyz="0.25 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3.0" upper="3.0" effort="5" velocity="3.0"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_joint" type="fixed">
    <parent link="arm_link3"/><child link="tool"/>
    <origin xyz="0.08 0 0.02" rpy="0 0.3 0"/>
  </joint>
</robot>
