<?xml version="1.0"?>
<!--
  A compact 6-joint arm of wmm-pin's own, to mount on a base (WMM.mount("urdf/compact_arm.urdf"))
  and as the custom-arm example. Yaw, shoulder pitch, elbow pitch, wrist pitch, wrist yaw,
  wrist roll; a 0.02 m shoulder offset so it is not planar in any posture. A two-finger gripper
  (prismatic, locked when mounted) hangs below the wrist; the end-effector frame is "tool".
  Root link "pedestal", z up. Lengths: pedestal 0.08 m, shoulder 0.06 m above the yaw joint,
  upper arm 0.28 m, forearm 0.24 m, wrist 0.06 m, tool 0.07 m beyond the roll joint.
-->
<robot name="compact_arm">
  <material name="compact_grey"><color rgba="0.70 0.72 0.75 1"/></material>
  <material name="compact_green"><color rgba="0.20 0.60 0.35 1"/></material>

  <link name="pedestal">
    <visual>
      <origin xyz="0 0 0.04"/>
      <geometry><cylinder radius="0.05" length="0.08"/></geometry>
      <material name="compact_grey"/>
    </visual>
    <inertial><origin xyz="0 0 0.04"/><mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>

  <link name="turret">
    <visual>
      <origin xyz="0 0 0.03"/>
      <geometry><cylinder radius="0.04" length="0.06"/></geometry>
      <material name="compact_green"/>
    </visual>
    <inertial><origin xyz="0 0 0.03"/><mass value="0.8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="turret_yaw" type="revolute">
    <parent link="pedestal"/>
    <child link="turret"/>
    <origin xyz="0 0 0.08"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" velocity="2.0" effort="40"/>
  </joint>

  <link name="upper_arm">
    <visual>
      <origin xyz="0.14 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.025" length="0.28"/></geometry>
      <material name="compact_grey"/>
    </visual>
    <inertial><origin xyz="0.14 0 0"/><mass value="0.9"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.006" iyz="0" izz="0.006"/></inertial>
  </link>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0 0.02 0.06"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="2.0" velocity="2.0" effort="40"/>
  </joint>

  <link name="forearm">
    <visual>
      <origin xyz="0.12 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.02" length="0.24"/></geometry>
      <material name="compact_green"/>
    </visual>
    <inertial><origin xyz="0.12 0 0"/><mass value="0.6"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/></inertial>
  </link>
  <joint name="elbow_pitch" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.28 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6" upper="0.2" velocity="2.5" effort="20"/>
  </joint>

  <link name="wrist">
    <visual>
      <origin xyz="0.03 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.018" length="0.06"/></geometry>
      <material name="compact_grey"/>
    </visual>
    <inertial><origin xyz="0.03 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm"/>
    <child link="wrist"/>
    <origin xyz="0.24 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.8" upper="1.8" velocity="3.0" effort="10"/>
  </joint>

  <link name="wrist_yaw_link">
    <visual>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="compact_green"/>
    </visual>
    <inertial><mass value="0.1"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.00005"/></inertial>
  </link>
  <joint name="wrist_yaw" type="revolute">
    <parent link="wrist"/>
    <child link="wrist_yaw_link"/>
    <origin xyz="0.06 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" velocity="3.0" effort="10"/>
  </joint>

  <link name="flange">
    <visual>
      <origin xyz="0.01 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.022" length="0.02"/></geometry>
      <material name="compact_grey"/>
    </visual>
    <inertial><mass value="0.1"/>
      <inertia ixx="0.00005" ixy="0" ixz="0" iyy="0.00005" iyz="0" izz="0.00005"/></inertial>
  </link>
  <joint name="wrist_roll" type="continuous">
    <parent link="wrist_yaw_link"/>
    <child link="flange"/>
    <origin xyz="0.0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit velocity="4.0" effort="5"/>
  </joint>

  <link name="tool"/>
  <joint name="tool_fixed" type="fixed">
    <parent link="flange"/>
    <child link="tool"/>
    <origin xyz="0.07 0 0"/>
  </joint>

  <link name="finger_left">
    <visual>
      <origin xyz="0.03 0 0"/>
      <geometry><box size="0.05 0.008 0.015"/></geometry>
      <material name="compact_green"/>
    </visual>
    <inertial><mass value="0.02"/>
      <inertia ixx="0.000001" ixy="0" ixz="0" iyy="0.000001" iyz="0" izz="0.000001"/></inertial>
  </link>
  <joint name="finger_left_slide" type="prismatic">
    <parent link="flange"/>
    <child link="finger_left"/>
    <origin xyz="0.02 0.01 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.03" velocity="0.1" effort="5"/>
  </joint>

  <link name="finger_right">
    <visual>
      <origin xyz="0.03 0 0"/>
      <geometry><box size="0.05 0.008 0.015"/></geometry>
      <material name="compact_green"/>
    </visual>
    <inertial><mass value="0.02"/>
      <inertia ixx="0.000001" ixy="0" ixz="0" iyy="0.000001" iyz="0" izz="0.000001"/></inertial>
  </link>
  <joint name="finger_right_slide" type="prismatic">
    <parent link="flange"/>
    <child link="finger_right"/>
    <origin xyz="0.02 -0.01 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.03" velocity="0.1" effort="5"/>
  </joint>
</robot>
