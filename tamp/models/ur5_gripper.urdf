<?xml version="1.0"?>
<!--
  UR5 (CB3) with a parallel-jaw gripper, primitive geometry only (cylinders and boxes),
  written for this project. Joint origins, axes, limits and link masses follow the classic
  ros-industrial ur5_robot URDF, so forward kinematics equals the UR5 DH parameters
  (d1=0.089159, a2=-0.425, a3=-0.39225, d4=0.10915, d5=0.09465, d6=0.0823) up to a constant
  base rotation; tests/tamp/test_kinematics.py checks this to 1e-6 m.

  Gripper: palm on tool0 (z = approach direction), two fingers on prismatic joints along the
  palm's y axis (opening = 2 x joint position, 0..0.085 m), and a TCP frame `tool_tcp` 0.11 m
  along the approach axis, between the finger pads.
-->
<robot name="ur5_gripper">
  <material name="ur_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="ur_blue"><color rgba="0.30 0.45 0.70 1"/></material>
  <material name="gripper_black"><color rgba="0.15 0.15 0.15 1"/></material>

  <link name="base_link">
    <inertial><mass value="4.0"/><origin xyz="0 0 0.045"/>
      <inertia ixx="0.00443" ixy="0" ixz="0" iyy="0.00443" iyz="0" izz="0.0072"/></inertial>
    <visual><origin xyz="0 0 0.045"/><geometry><cylinder radius="0.075" length="0.08"/></geometry><material name="ur_grey"/></visual>
    <collision><origin xyz="0 0 0.045"/><geometry><cylinder radius="0.075" length="0.08"/></geometry></collision>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="shoulder_link">
    <inertial><mass value="3.7"/><origin xyz="0 0 0"/>
      <inertia ixx="0.010267" ixy="0" ixz="0" iyy="0.010267" iyz="0" izz="0.00666"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry><material name="ur_blue"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry></collision>
    <visual><origin xyz="0 0.075 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.06" length="0.11"/></geometry><material name="ur_blue"/></visual>
    <collision><origin xyz="0 0.075 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.06" length="0.11"/></geometry></collision>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0.13585 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="upper_arm_link">
    <inertial><mass value="8.393"/><origin xyz="0 0 0.28"/>
      <inertia ixx="0.22689" ixy="0" ixz="0" iyy="0.22689" iyz="0" izz="0.0151074"/></inertial>
    <visual><origin xyz="0 0 0.215"/><geometry><cylinder radius="0.05" length="0.31"/></geometry><material name="ur_grey"/></visual>
    <collision><origin xyz="0 0 0.215"/><geometry><cylinder radius="0.05" length="0.31"/></geometry></collision>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0 -0.1197 0.425" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="forearm_link">
    <inertial><mass value="2.275"/><origin xyz="0 0 0.25"/>
      <inertia ixx="0.049443" ixy="0" ixz="0" iyy="0.049443" iyz="0" izz="0.004095"/></inertial>
    <visual><origin xyz="0 0.06 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.055" length="0.2"/></geometry><material name="ur_blue"/></visual>
    <collision><origin xyz="0 0.06 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.055" length="0.2"/></geometry></collision>
    <visual><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.04" length="0.28"/></geometry><material name="ur_grey"/></visual>
    <collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.04" length="0.28"/></geometry></collision>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="0 0 0.39225" rpy="0 1.5707963267948966 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_1_link">
    <inertial><mass value="1.219"/><origin xyz="0 0.093 0"/>
      <inertia ixx="0.00225" ixy="0" ixz="0" iyy="0.00225" iyz="0" izz="0.00219"/></inertial>
    <visual><origin xyz="0 0.04 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.04" length="0.12"/></geometry><material name="ur_blue"/></visual>
    <collision><origin xyz="0 0.04 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.04" length="0.12"/></geometry></collision>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0.093 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_2_link">
    <inertial><mass value="1.219"/><origin xyz="0 0 0.09465"/>
      <inertia ixx="0.00225" ixy="0" ixz="0" iyy="0.00225" iyz="0" izz="0.00219"/></inertial>
    <visual><origin xyz="0 0 0.045"/><geometry><cylinder radius="0.04" length="0.1"/></geometry><material name="ur_blue"/></visual>
    <collision><origin xyz="0 0 0.045"/><geometry><cylinder radius="0.04" length="0.1"/></geometry></collision>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.09465" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_3_link">
    <inertial><mass value="0.1879"/><origin xyz="0 0.0823 0"/>
      <inertia ixx="0.000132" ixy="0" ixz="0" iyy="0.000132" iyz="0" izz="0.000192"/></inertial>
    <visual><origin xyz="0 0.045 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.04" length="0.075"/></geometry><material name="ur_grey"/></visual>
    <collision><origin xyz="0 0.045 0" rpy="1.5707963267948966 0 0"/><geometry><cylinder radius="0.04" length="0.075"/></geometry></collision>
  </link>

  <!-- tool0: the UR flange frame, z out of the flange (approach direction). -->
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/><child link="tool0"/>
    <origin xyz="0 0.0823 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="tool0"/>

  <!-- Parallel-jaw gripper, about the size of a Robotiq 2F-85. -->
  <joint name="tool0-gripper_fixed_joint" type="fixed">
    <parent link="tool0"/><child link="gripper_palm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="gripper_palm">
    <inertial><mass value="0.6"/><origin xyz="0 0 0.035"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0008"/></inertial>
    <visual><origin xyz="0 0 0.01"/><geometry><cylinder radius="0.035" length="0.02"/></geometry><material name="gripper_black"/></visual>
    <collision><origin xyz="0 0 0.01"/><geometry><cylinder radius="0.035" length="0.02"/></geometry></collision>
    <visual><origin xyz="0 0 0.04"/><geometry><box size="0.04 0.13 0.04"/></geometry><material name="gripper_black"/></visual>
    <collision><origin xyz="0 0 0.04"/><geometry><box size="0.04 0.13 0.04"/></geometry></collision>
  </link>

  <joint name="left_finger_joint" type="prismatic">
    <parent link="gripper_palm"/><child link="left_finger"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0425" effort="100" velocity="0.1"/>
  </joint>
  <link name="left_finger">
    <inertial><mass value="0.05"/><origin xyz="0 0.005 0.09"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.000005"/></inertial>
    <visual><origin xyz="0 0.006 0.09"/><geometry><box size="0.022 0.012 0.06"/></geometry><material name="gripper_black"/></visual>
    <collision><origin xyz="0 0.006 0.09"/><geometry><box size="0.022 0.012 0.06"/></geometry></collision>
  </link>

  <joint name="right_finger_joint" type="prismatic">
    <parent link="gripper_palm"/><child link="right_finger"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0425" effort="100" velocity="0.1"/>
  </joint>
  <link name="right_finger">
    <inertial><mass value="0.05"/><origin xyz="0 -0.005 0.09"/>
      <inertia ixx="0.00002" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.000005"/></inertial>
    <visual><origin xyz="0 -0.006 0.09"/><geometry><box size="0.022 0.012 0.06"/></geometry><material name="gripper_black"/></visual>
    <collision><origin xyz="0 -0.006 0.09"/><geometry><box size="0.022 0.012 0.06"/></geometry></collision>
  </link>

  <!-- Tool centre point: between the finger pads, 1 cm above the fingertips. -->
  <joint name="gripper-tcp_fixed_joint" type="fixed">
    <parent link="gripper_palm"/><child link="tool_tcp"/>
    <origin xyz="0 0 0.11" rpy="0 0 0"/>
  </joint>
  <link name="tool_tcp"/>
</robot>
