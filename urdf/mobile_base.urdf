<?xml version="1.0"?>
<!--
  A differential-drive base of a real mobile manipulator's class (about the size of the bases
  that carry a 7-joint arm in service robotics), the default base of WMM.mount.

  Parameters (read from here by the library; written down nowhere else):
    r  = 0.10 m   wheel radius                      (wheel collision cylinders)
    b  = 0.20 m   half the wheel separation         (wheel joints, +-y; track 0.40 m)
    wheel speed limit 10 rad/s (1 m/s), wheel torque limit 15 N m (joint <limit effort>)
    chassis 0.56 x 0.34 x 0.20 m, 0.06 m above the ground, 26 kg; wheels 1.5 kg each;
    four casters (frictionless in physics) of 0.03 m radius at x = +-0.22 m, y = +-0.13 m,
    0.1 kg each: 29.4 kg in all.
    arm_mount: 0.18 m ahead of the axle on top of the chassis (z = 0.26 m).

  base_link sits on the ground under the centre of the wheel axle, x forward, z up. The chassis
  box is also its collision box; each caster is a link of its own (name containing "caster")
  with a collision sphere touching the ground.
-->
<robot name="mobile_base">
  <material name="chassis_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="tyre_black"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="caster_grey"><color rgba="0.30 0.30 0.32 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.16"/>
      <geometry><box size="0.56 0.34 0.20"/></geometry>
      <material name="chassis_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.16"/>
      <geometry><box size="0.56 0.34 0.20"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.16"/>
      <mass value="26.0"/>
      <inertia ixx="0.3371" ixy="0" ixz="0" iyy="0.7661" iyz="0" izz="0.9299"/>
    </inertial>
  </link>

  <link name="left_wheel">
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.10" length="0.04"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.10" length="0.04"/></geometry>
    </collision>
    <inertial>
      <mass value="1.5"/>
      <inertia ixx="0.00395" ixy="0" ixz="0" iyy="0.0075" iyz="0" izz="0.00395"/>
    </inertial>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.20 0.10"/>
    <axis xyz="0 1 0"/>
    <limit effort="15" velocity="10"/>
  </joint>

  <link name="right_wheel">
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.10" length="0.04"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.10" length="0.04"/></geometry>
    </collision>
    <inertial>
      <mass value="1.5"/>
      <inertia ixx="0.00395" ixy="0" ixz="0" iyy="0.0075" iyz="0" izz="0.00395"/>
    </inertial>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.20 0.10"/>
    <axis xyz="0 1 0"/>
    <limit effort="15" velocity="10"/>
  </joint>

  <link name="caster_front_left">
    <visual><geometry><sphere radius="0.03"/></geometry><material name="caster_grey"/></visual>
    <collision><geometry><sphere radius="0.03"/></geometry></collision>
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="0.000036" ixy="0" ixz="0" iyy="0.000036" iyz="0" izz="0.000036"/>
    </inertial>
  </link>
  <joint name="caster_front_left_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster_front_left"/>
    <origin xyz="0.22 0.13 0.03"/>
  </joint>

  <link name="caster_front_right">
    <visual><geometry><sphere radius="0.03"/></geometry><material name="caster_grey"/></visual>
    <collision><geometry><sphere radius="0.03"/></geometry></collision>
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="0.000036" ixy="0" ixz="0" iyy="0.000036" iyz="0" izz="0.000036"/>
    </inertial>
  </link>
  <joint name="caster_front_right_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster_front_right"/>
    <origin xyz="0.22 -0.13 0.03"/>
  </joint>

  <link name="caster_rear_left">
    <visual><geometry><sphere radius="0.03"/></geometry><material name="caster_grey"/></visual>
    <collision><geometry><sphere radius="0.03"/></geometry></collision>
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="0.000036" ixy="0" ixz="0" iyy="0.000036" iyz="0" izz="0.000036"/>
    </inertial>
  </link>
  <joint name="caster_rear_left_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster_rear_left"/>
    <origin xyz="-0.22 0.13 0.03"/>
  </joint>

  <link name="caster_rear_right">
    <visual><geometry><sphere radius="0.03"/></geometry><material name="caster_grey"/></visual>
    <collision><geometry><sphere radius="0.03"/></geometry></collision>
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="0.000036" ixy="0" ixz="0" iyy="0.000036" iyz="0" izz="0.000036"/>
    </inertial>
  </link>
  <joint name="caster_rear_right_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster_rear_right"/>
    <origin xyz="-0.22 -0.13 0.03"/>
  </joint>

  <link name="arm_mount"/>
  <joint name="arm_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="arm_mount"/>
    <origin xyz="0.18 0 0.26"/>
  </joint>
</robot>
