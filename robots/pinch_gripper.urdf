<?xml version="1.0"?>
<!--
  tactile_grasp pinch gripper: a two-finger parallel gripper with soft tactile pads,
  carried by a 6-DoF wrist, for tool pick-up.

  Frames and conventions (SI units: m, kg, kg m^2, N, N m, rad):
  - "mount" is the hand base frame (the flange of the arm that carries the gripper).
  - wrist_x, wrist_y, wrist_z: prismatic axes (+-0.15 m) standing in for the last
    centimetres of Cartesian motion of the carrying arm, so that the gripper can shift a
    grasp along a tool handle. wrist_yaw (about z), wrist_pitch (about y), wrist_roll
    (about x): a spherical wrist centred at the stage origin; z-y-x has its singularity at
    pitch = +-pi/2, outside the pitch limits.
  - palm: +z is the approach axis (wrist to fingertips), y the closing axis.
  - left_finger / right_finger: prismatic along +y / -y. q is the distance of the finger's
    pad surface from the palm's x-z mid plane, 0 to 0.030 m, so the opening between the pad
    surfaces is q_left + q_right in [0, 0.060] m (covers 3 mm hex keys to 40 mm handles).
  - Each finger link frame lies on its pad's undeformed elastomer surface; the pad itself
    (16 mm x 16 mm) is centred 0.045 m along the finger (see pinch_gripper.pads.json).
  Effort limits: 200 N on the Cartesian stage, 10 N m on the wrist, 40 N continuous grip
  force per finger (cf. commercial parallel grippers: 20-140 N).
  Inertias: solid boxes / cylinders of the stated size and mass, about their centre.
-->
<robot name="pinch_gripper">
  <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
  <material name="pad"><color rgba="0.95 0.75 0.3 1"/></material>

  <!-- flange: cylinder r 0.04 m, h 0.012 m, 0.25 kg -->
  <link name="mount">
    <visual>
      <origin xyz="0 0 -0.006" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.012"/></geometry>
      <material name="dark"/>
    </visual>
    <inertial>
      <origin xyz="0 0 -0.006" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="1.03e-4" ixy="0" ixz="0" iyy="1.03e-4" iyz="0" izz="2.0e-4"/>
    </inertial>
  </link>

  <!-- Cartesian stage carriages: boxes 0.06 m, 0.3 kg -->
  <link name="stage_x">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="1.8e-4" ixy="0" ixz="0" iyy="1.8e-4" iyz="0" izz="1.8e-4"/>
    </inertial>
  </link>
  <link name="stage_y">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="1.8e-4" ixy="0" ixz="0" iyy="1.8e-4" iyz="0" izz="1.8e-4"/>
    </inertial>
  </link>
  <link name="stage_z">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="1.8e-4" ixy="0" ixz="0" iyy="1.8e-4" iyz="0" izz="1.8e-4"/>
    </inertial>
  </link>

  <joint name="wrist_x" type="prismatic">
    <parent link="mount"/>
    <child link="stage_x"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.15" upper="0.15" effort="200" velocity="0.25"/>
  </joint>
  <joint name="wrist_y" type="prismatic">
    <parent link="stage_x"/>
    <child link="stage_y"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.15" upper="0.15" effort="200" velocity="0.25"/>
  </joint>
  <joint name="wrist_z" type="prismatic">
    <parent link="stage_y"/>
    <child link="stage_z"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.15" upper="0.15" effort="200" velocity="0.25"/>
  </joint>

  <!-- wrist bodies: cylinders r 0.03 m, h 0.03 m, 0.2 kg -->
  <link name="wrist_yaw_link">
    <visual>
      <geometry><cylinder radius="0.03" length="0.03"/></geometry>
      <material name="grey"/>
    </visual>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="6.0e-5" ixy="0" ixz="0" iyy="6.0e-5" iyz="0" izz="9.0e-5"/>
    </inertial>
  </link>
  <link name="wrist_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="6.0e-5" ixy="0" ixz="0" iyy="9.0e-5" iyz="0" izz="6.0e-5"/>
    </inertial>
  </link>

  <joint name="wrist_yaw" type="revolute">
    <parent link="stage_z"/>
    <child link="wrist_yaw_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="2.0"/>
  </joint>
  <joint name="wrist_pitch" type="revolute">
    <parent link="wrist_yaw_link"/>
    <child link="wrist_pitch_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="2.0"/>
  </joint>

  <!-- palm: box 0.05 x 0.10 x 0.06 m, 0.5 kg, from the wrist centre to the finger rails -->
  <link name="palm">
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.05 0.10 0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.05 0.10 0.06"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="5.667e-4" ixy="0" ixz="0" iyy="2.542e-4" iyz="0" izz="5.208e-4"/>
    </inertial>
  </link>
  <joint name="wrist_roll" type="revolute">
    <parent link="wrist_pitch_link"/>
    <child link="palm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="2.0"/>
  </joint>

  <!-- fingers: boxes 0.02 x 0.010 x 0.055 m, 0.06 kg, behind the pad surface (y >= 0 for
       the left finger, y <= 0 for the right one, in their own link frames) -->
  <link name="left_finger">
    <visual>
      <origin xyz="0 0.005 0.0275" rpy="0 0 0"/>
      <geometry><box size="0.02 0.010 0.055"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0 0.0015 0.045" rpy="0 0 0"/>
      <geometry><box size="0.016 0.003 0.016"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0 0.005 0.0275" rpy="0 0 0"/>
      <geometry><box size="0.02 0.010 0.055"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.005 0.0275" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1.5625e-5" ixy="0" ixz="0" iyy="1.7125e-5" iyz="0" izz="2.5e-6"/>
    </inertial>
  </link>
  <link name="right_finger">
    <visual>
      <origin xyz="0 -0.005 0.0275" rpy="0 0 0"/>
      <geometry><box size="0.02 0.010 0.055"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0 -0.0015 0.045" rpy="0 0 0"/>
      <geometry><box size="0.016 0.003 0.016"/></geometry>
      <material name="pad"/>
    </visual>
    <collision>
      <origin xyz="0 -0.005 0.0275" rpy="0 0 0"/>
      <geometry><box size="0.02 0.010 0.055"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.005 0.0275" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="1.5625e-5" ixy="0" ixz="0" iyy="1.7125e-5" iyz="0" izz="2.5e-6"/>
    </inertial>
  </link>

  <joint name="left_finger" type="prismatic">
    <parent link="palm"/>
    <child link="left_finger"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.030" effort="40" velocity="0.1"/>
  </joint>
  <joint name="right_finger" type="prismatic">
    <parent link="palm"/>
    <child link="right_finger"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.030" effort="40" velocity="0.1"/>
  </joint>
</robot>
