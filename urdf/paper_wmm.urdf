<?xml version="1.0"?>
<!--
  The wheeled mobile manipulator of Solea & co. (trajectory tracking of mobile manipulators,
  section 4): a differential-drive base carrying a planar two-link arm.

  Parameters (the single source for the whole code base; everything else reads them from here):
    D  = 0.25 m  axle centre to arm mount           (joint arm_mount, x)
    L1 = 0.20 m  first link                          (joint joint2, x)
    L2 = 0.40 m  second link                         (joint ee_joint, x)
    b  = 0.04 m  half the wheel separation           (wheel joints, +-y)
    r  = 0.04 m  wheel radius                        (wheel collision cylinders)

  base_link sits on the ground under the centre of the wheel axle, x forward, z up, so a planar
  root joint at base_link is the pose (x_R, y_R, phi_R) of the paper.
-->
<robot name="paper_wmm">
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

  <link name="arm_base">
    <visual>
      <origin xyz="0 0 0.01"/>
      <geometry><cylinder radius="0.025" length="0.02"/></geometry>
      <material name="arm_blue"/>
    </visual>
    <inertial>
      <mass value="0.2"/>
      <inertia ixx="0.00004" ixy="0" ixz="0" iyy="0.00004" iyz="0" izz="0.00006"/>
    </inertial>
  </link>
  <joint name="arm_mount" type="fixed">
    <parent link="base_link"/>
    <child link="arm_base"/>
    <origin xyz="0.25 0 0.10"/>
  </joint>

  <link name="link1">
    <visual>
      <origin xyz="0.10 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.012" length="0.20"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <inertial>
      <origin xyz="0.10 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00003" ixy="0" ixz="0" iyy="0.0014" iyz="0" izz="0.0014"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="arm_base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.03"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="10" velocity="3.0"/>
  </joint>

  <link name="link2">
    <visual>
      <origin xyz="0.20 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.010" length="0.40"/></geometry>
      <material name="arm_blue"/>
    </visual>
    <inertial>
      <origin xyz="0.20 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00003" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.20 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="10" velocity="3.0"/>
  </joint>

  <link name="ee_link">
    <visual>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="tool_red"/>
    </visual>
  </link>
  <joint name="ee_joint" type="fixed">
    <parent link="link2"/>
    <child link="ee_link"/>
    <origin xyz="0.40 0 0"/>
  </joint>
</robot>
