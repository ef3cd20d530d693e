<?xml version="1.0"?>
<!-- NICOL for nicol_drake. Written by tools/make_nicol_urdf.py: edit that script, not this file. -->
<robot name="nicol" xmlns:drake="http://drake.mit.edu">
  <link name="world"/>
  <link name="base_link">
    <visual name="base_link_visual_0"><origin xyz="-0.0225 0 0.5" rpy="0 0 0"/><geometry><box size="0.045 0.1 1"/></geometry><material name="base_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="base_link_collision_0"><origin xyz="-0.0225 0 0.5" rpy="0 0 0"/><geometry><box size="0.045 0.1 1"/></geometry></collision>
  </link>
  <joint name="joint_base_link" type="fixed"><parent link="world"/><child link="base_link"/><origin xyz="0 0 0.8" rpy="0 0 0"/></joint>
  <link name="chest_collision_link">
    <visual name="chest_collision_link_visual_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.1 0.14"/></geometry><material name="chest_collision_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="chest_collision_link_collision_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.02 0.1 0.14"/></geometry></collision>
  </link>
  <joint name="joint_chest_collision_link" type="fixed"><parent link="base_link"/><child link="chest_collision_link"/><origin xyz="0.011 0 0.4" rpy="0 0 0"/></joint>
  <link name="frame_link">
  </link>
  <joint name="joint_frame_link" type="fixed"><parent link="base_link"/><child link="frame_link"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <link name="plate_link">
    <visual name="plate_link_visual_0"><origin xyz="0.5 0 -0.01" rpy="0 0 0"/><geometry><box size="1 2 0.02"/></geometry><material name="plate_link_color"><color rgba="0.55 0.42 0.3 1"/></material></visual>
    <collision name="plate_link_collision_0"><origin xyz="0.5 0 -0.01" rpy="0 0 0"/><geometry><box size="1 2 0.02"/></geometry></collision>
  </link>
  <joint name="joint_plate_link" type="fixed"><parent link="frame_link"/><child link="plate_link"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <link name="front_left_collision_link">
    <visual name="front_left_collision_link_visual_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.045 1"/></geometry><material name="front_left_collision_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="front_left_collision_link_collision_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.045 1"/></geometry></collision>
  </link>
  <joint name="joint_front_left_collision_link" type="fixed"><parent link="frame_link"/><child link="front_left_collision_link"/><origin xyz="0.0225 -0.9775 0.5" rpy="0 0 0"/></joint>
  <link name="front_right_collision_link">
    <visual name="front_right_collision_link_visual_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.045 1"/></geometry><material name="front_right_collision_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="front_right_collision_link_collision_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.045 1"/></geometry></collision>
  </link>
  <joint name="joint_front_right_collision_link" type="fixed"><parent link="frame_link"/><child link="front_right_collision_link"/><origin xyz="0.0225 0.9775 0.5" rpy="0 0 0"/></joint>
  <link name="rear_left_collision_link">
    <visual name="rear_left_collision_link_visual_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.045 1"/></geometry><material name="rear_left_collision_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="rear_left_collision_link_collision_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.045 1"/></geometry></collision>
  </link>
  <joint name="joint_rear_left_collision_link" type="fixed"><parent link="frame_link"/><child link="rear_left_collision_link"/><origin xyz="0.9775 -0.9775 0.5" rpy="0 0 0"/></joint>
  <link name="rear_right_collision_link">
    <visual name="rear_right_collision_link_visual_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.045 1"/></geometry><material name="rear_right_collision_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="rear_right_collision_link_collision_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 0.045 1"/></geometry></collision>
  </link>
  <joint name="joint_rear_right_collision_link" type="fixed"><parent link="frame_link"/><child link="rear_right_collision_link"/><origin xyz="0.9775 0.9775 0.5" rpy="0 0 0"/></joint>
  <link name="front_collision_link">
    <visual name="front_collision_link_visual_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 1.91 0.045"/></geometry><material name="front_collision_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="front_collision_link_collision_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 1.91 0.045"/></geometry></collision>
  </link>
  <joint name="joint_front_collision_link" type="fixed"><parent link="frame_link"/><child link="front_collision_link"/><origin xyz="0.0225 0 0.92" rpy="0 0 0"/></joint>
  <link name="rear_collision_link">
    <visual name="rear_collision_link_visual_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 1.91 0.045"/></geometry><material name="rear_collision_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="rear_collision_link_collision_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.045 1.91 0.045"/></geometry></collision>
  </link>
  <joint name="joint_rear_collision_link" type="fixed"><parent link="frame_link"/><child link="rear_collision_link"/><origin xyz="0.9775 0 0.92" rpy="0 0 0"/></joint>
  <link name="left_collision_link">
    <visual name="left_collision_link_visual_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.91 0.045 0.045"/></geometry><material name="left_collision_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="left_collision_link_collision_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.91 0.045 0.045"/></geometry></collision>
  </link>
  <joint name="joint_left_collision_link" type="fixed"><parent link="frame_link"/><child link="left_collision_link"/><origin xyz="0.5 -0.9775 0.92" rpy="0 0 0"/></joint>
  <link name="right_collision_link">
    <visual name="right_collision_link_visual_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.91 0.045 0.045"/></geometry><material name="right_collision_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="right_collision_link_collision_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.91 0.045 0.045"/></geometry></collision>
  </link>
  <joint name="joint_right_collision_link" type="fixed"><parent link="frame_link"/><child link="right_collision_link"/><origin xyz="0.5 0.9775 0.92" rpy="0 0 0"/></joint>
  <link name="camera_holder_link">
  </link>
  <joint name="joint_camera_holder_link" type="fixed"><parent link="base_link"/><child link="camera_holder_link"/><origin xyz="0.9 0 1.17" rpy="0 -2.890265241 0"/></joint>
  <link name="camera_link">
  </link>
  <joint name="joint_camera_link" type="fixed"><parent link="camera_holder_link"/><child link="camera_link"/><origin xyz="0.035 0 0.04" rpy="0 -1.570796327 0"/></joint>
  <link name="realsense_link">
    <visual name="realsense_link_visual_0"><origin xyz="0 -0.02 0" rpy="0 0 0"/><geometry><box size="0.02005 0.099 0.023"/></geometry><material name="realsense_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="realsense_link_collision_0"><origin xyz="0 -0.02 0" rpy="0 0 0"/><geometry><box size="0.02005 0.099 0.023"/></geometry></collision>
  </link>
  <joint name="joint_realsense_link" type="fixed"><parent link="camera_link"/><child link="realsense_link"/><origin xyz="-0.01 0.02 0" rpy="0 0 0"/></joint>
  <link name="neck_link">
    <visual name="neck_link_visual_0"><origin xyz="0.09 0 0.07" rpy="0 0.7853981634 0"/><geometry><cylinder radius="0.038" length="0.13"/></geometry><material name="neck_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="neck_link_collision_0"><origin xyz="0.09 0 0.07" rpy="0 0.7853981634 0"/><geometry><cylinder radius="0.038" length="0.13"/></geometry></collision>
  </link>
  <joint name="joint_neck_link" type="fixed"><parent link="base_link"/><child link="neck_link"/><origin xyz="0 0 0.425" rpy="0 0 0"/></joint>
  <link name="tilt_link">
    <visual name="tilt_link_visual_0"><origin xyz="0 0 -0.005" rpy="0 0 0"/><geometry><box size="0.04 0.042 0.08"/></geometry><material name="tilt_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="tilt_link_collision_0"><origin xyz="0 0 -0.005" rpy="0 0 0"/><geometry><box size="0.04 0.042 0.08"/></geometry></collision>
  </link>
  <joint name="joint_tilt_link" type="fixed"><parent link="neck_link"/><child link="tilt_link"/><origin xyz="0.187 -0.001 0.1415" rpy="0 0 0"/></joint>
  <link name="face_link">
    <visual name="face_link_visual_0"><origin xyz="0.017 0 0.115" rpy="0 0 0"/><geometry><cylinder radius="0.128" length="0.24"/></geometry><material name="face_link_color"><color rgba="0.3 0.3 0.32 1"/></material></visual>
    <collision name="face_link_collision_0"><origin xyz="0.017 0 0.115" rpy="0 0 0"/><geometry><cylinder radius="0.128" length="0.24"/></geometry></collision>
  </link>
  <joint name="joint_face_link" type="fixed"><parent link="tilt_link"/><child link="face_link"/><origin xyz="0.007 0 0.0605" rpy="0 0 0"/></joint>
  <link name="r_link1">
    <inertial>
      <origin xyz="1e-06 0 0.06092" rpy="0 0 0"/>
      <mass value="0.902296"/>
      <inertia ixx="0.001343" ixy="0" ixz="0" iyy="0.001345" iyz="0" izz="0.000397"/>
    </inertial>
    <visual name="r_link1_visual_0"><origin xyz="0 0 0.063" rpy="0 0 0"/><geometry><box size="0.056 0.056 0.128"/></geometry><material name="r_link1_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link1_collision_0"><origin xyz="0 0 0.063" rpy="0 0 0"/><geometry><box size="0.056 0.056 0.128"/></geometry></collision>
  </link>
  <joint name="r_joint_mount" type="fixed"><parent link="base_link"/><child link="r_link1"/><origin xyz="-0.027 -0.0605 0.373" rpy="1.570796327 0 0"/></joint>
  <link name="r_link2">
    <inertial>
      <origin xyz="0 0.000436 0.032021" rpy="0 0 0"/>
      <mass value="0.985121"/>
      <inertia ixx="0.001611" ixy="0" ixz="0" iyy="0.000473" iyz="0" izz="0.001599"/>
    </inertial>
    <visual name="r_link2_visual_0"><origin xyz="0 0 0.003" rpy="0 0 0"/><geometry><box size="0.062 0.056 0.008"/></geometry><material name="r_link2_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link2_collision_0"><origin xyz="0 0 0.003" rpy="0 0 0"/><geometry><box size="0.062 0.056 0.008"/></geometry></collision>
    <visual name="r_link2_visual_1"><origin xyz="0 0 0.033" rpy="0 0 0"/><geometry><box size="0.062 0.1401 0.056"/></geometry><material name="r_link2_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link2_collision_1"><origin xyz="0 0 0.033" rpy="0 0 0"/><geometry><box size="0.062 0.1401 0.056"/></geometry></collision>
  </link>
  <joint name="r_joint1" type="revolute"><parent link="r_link1"/><child link="r_link2"/><origin xyz="0 0 0.126" rpy="0 0 -1.570796327"/><axis xyz="0 0 1"/><limit lower="0" upper="2.5" velocity="6.5" effort="1000"/></joint>
  <link name="r_link3">
    <inertial>
      <origin xyz="0.015706 -0.07034 0.199125" rpy="0 0 0"/>
      <mass value="1.50141"/>
      <inertia ixx="0.013723" ixy="0" ixz="0" iyy="0.012824" iyz="0" izz="0.002524"/>
    </inertial>
    <visual name="r_link3_visual_0"><origin xyz="0.0001 -0.1395 0.0091" rpy="0 0 0"/><geometry><box size="0.0547 0.0051 0.0503"/></geometry><material name="r_link3_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link3_collision_0"><origin xyz="0.0001 -0.1395 0.0091" rpy="0 0 0"/><geometry><box size="0.0547 0.0051 0.0503"/></geometry></collision>
    <visual name="r_link3_visual_1"><origin xyz="0 -0.0004 0" rpy="1.570796327 0 0"/><geometry><cylinder radius="0.0429" length="0.0088"/></geometry><material name="r_link3_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link3_collision_1"><origin xyz="0 -0.0004 0" rpy="1.570796327 0 0"/><geometry><cylinder radius="0.0429" length="0.0088"/></geometry></collision>
    <visual name="r_link3_visual_2"><origin xyz="0 -0.069 0.0454" rpy="0 0 0"/><geometry><box size="0.0601 0.1461 0.0263"/></geometry><material name="r_link3_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link3_collision_2"><origin xyz="0 -0.069 0.0454" rpy="0 0 0"/><geometry><box size="0.0601 0.1461 0.0263"/></geometry></collision>
    <visual name="r_link3_visual_3"><origin xyz="0 -0.069 0.1386" rpy="0 0 0"/><geometry><box size="0.0601 0.0842 0.1642"/></geometry><material name="r_link3_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link3_collision_3"><origin xyz="0 -0.069 0.1386" rpy="0 0 0"/><geometry><box size="0.0601 0.0842 0.1642"/></geometry></collision>
    <visual name="r_link3_visual_4"><origin xyz="0.0189 -0.069 0.2602" rpy="0 0 0"/><geometry><box size="0.0978 0.116 0.0831"/></geometry><material name="r_link3_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link3_collision_4"><origin xyz="0.0189 -0.069 0.2602" rpy="0 0 0"/><geometry><box size="0.0978 0.116 0.0831"/></geometry></collision>
  </link>
  <joint name="r_joint2" type="revolute"><parent link="r_link2"/><child link="r_link3"/><origin xyz="0 0.069 0.033" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1.5" upper="1.8" velocity="6.5" effort="1000"/></joint>
  <link name="r_link4">
    <inertial>
      <origin xyz="0.120352 -0.057519 0.029683" rpy="0 0 0"/>
      <mass value="1.3309"/>
      <inertia ixx="0.001287" ixy="0" ixz="0" iyy="0.004298" iyz="0" izz="0.00473"/>
    </inertial>
    <visual name="r_link4_visual_0"><origin xyz="0.0012 -0.116 0.0167" rpy="0 0 0"/><geometry><box size="0.0514 0.0051 0.0825"/></geometry><material name="r_link4_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link4_collision_0"><origin xyz="0.0012 -0.116 0.0167" rpy="0 0 0"/><geometry><box size="0.0514 0.0051 0.0825"/></geometry></collision>
    <visual name="r_link4_visual_1"><origin xyz="0.0012 -0.0009 0.0167" rpy="0 0 0"/><geometry><box size="0.0514 0.0089 0.0825"/></geometry><material name="r_link4_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link4_collision_1"><origin xyz="0.0012 -0.0009 0.0167" rpy="0 0 0"/><geometry><box size="0.0514 0.0089 0.0825"/></geometry></collision>
    <visual name="r_link4_visual_2"><origin xyz="0.0413 -0.0575 0.0259" rpy="0 0 0"/><geometry><box size="0.0329 0.122 0.0683"/></geometry><material name="r_link4_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link4_collision_2"><origin xyz="0.0413 -0.0575 0.0259" rpy="0 0 0"/><geometry><box size="0.0329 0.122 0.0683"/></geometry></collision>
    <visual name="r_link4_visual_3"><origin xyz="0.1401 -0.0575 0.03" rpy="0 0 0"/><geometry><box size="0.1688 0.0842 0.0601"/></geometry><material name="r_link4_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link4_collision_3"><origin xyz="0.1401 -0.0575 0.03" rpy="0 0 0"/><geometry><box size="0.1688 0.0842 0.0601"/></geometry></collision>
  </link>
  <joint name="r_joint3" type="revolute"><parent link="r_link3"/><child link="r_link4"/><origin xyz="0.03 -0.0115 0.264" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.25" upper="1.5" velocity="6.5" effort="1000"/></joint>
  <link name="r_link5">
    <inertial>
      <origin xyz="0.057143 -0.002069 0" rpy="0 0 0"/>
      <mass value="0.449696"/>
      <inertia ixx="0.000306" ixy="0" ixz="0" iyy="0.000212" iyz="0" izz="0.00039"/>
    </inertial>
    <visual name="r_link5_visual_0"><origin xyz="0.0141 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0235" length="0.0343"/></geometry><material name="r_link5_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link5_collision_0"><origin xyz="0.0141 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0235" length="0.0343"/></geometry></collision>
    <visual name="r_link5_visual_1"><origin xyz="0.0356 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0329" length="0.0128"/></geometry><material name="r_link5_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link5_collision_1"><origin xyz="0.0356 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0329" length="0.0128"/></geometry></collision>
    <visual name="r_link5_visual_2"><origin xyz="0.0625 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0501" length="0.045"/></geometry><material name="r_link5_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link5_collision_2"><origin xyz="0.0625 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0501" length="0.045"/></geometry></collision>
  </link>
  <joint name="r_joint4" type="revolute"><parent link="r_link4"/><child link="r_link5"/><origin xyz="0.195 -0.0575 0.03" rpy="0 0 0"/><axis xyz="1 0 0"/><limit lower="-2.9" upper="2.9" velocity="6.5" effort="1000"/></joint>
  <link name="r_link6">
    <inertial>
      <origin xyz="0.068686 -0.044988 -3.4e-05" rpy="0 0 0"/>
      <mass value="0.444892"/>
      <inertia ixx="0.000215" ixy="0" ixz="0" iyy="0.000443" iyz="0" izz="0.000529"/>
    </inertial>
    <visual name="r_link6_visual_0"><origin xyz="0.0073 -0.0915 0" rpy="0 0 0"/><geometry><box size="0.0367 0.0051 0.0434"/></geometry><material name="r_link6_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link6_collision_0"><origin xyz="0.0073 -0.0915 0" rpy="0 0 0"/><geometry><box size="0.0367 0.0051 0.0434"/></geometry></collision>
    <visual name="r_link6_visual_1"><origin xyz="0 -0.0004 0" rpy="1.570796327 0 0"/><geometry><cylinder radius="0.0331" length="0.0088"/></geometry><material name="r_link6_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link6_collision_1"><origin xyz="0 -0.0004 0" rpy="1.570796327 0 0"/><geometry><cylinder radius="0.0331" length="0.0088"/></geometry></collision>
    <visual name="r_link6_visual_2"><origin xyz="0.0334 -0.045 0" rpy="0 0 0"/><geometry><box size="0.0196 0.098 0.0441"/></geometry><material name="r_link6_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link6_collision_2"><origin xyz="0.0334 -0.045 0" rpy="0 0 0"/><geometry><box size="0.0196 0.098 0.0441"/></geometry></collision>
    <visual name="r_link6_visual_3"><origin xyz="0.0826 -0.045 0" rpy="0 0 0"/><geometry><box size="0.0828 0.0441 0.0441"/></geometry><material name="r_link6_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_link6_collision_3"><origin xyz="0.0826 -0.045 0" rpy="0 0 0"/><geometry><box size="0.0828 0.0441 0.0441"/></geometry></collision>
  </link>
  <joint name="r_joint5" type="revolute"><parent link="r_link5"/><child link="r_link6"/><origin xyz="0.063 0.045 0" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1.570796327" upper="1.570796327" velocity="6.5" effort="1000"/></joint>
  <link name="r_forearm">
    <inertial>
      <origin xyz="0 0.002514 0.080266" rpy="0 0 0"/>
      <mass value="0.785975"/>
      <inertia ixx="0.001561" ixy="0" ixz="0" iyy="0.001714" iyz="0" izz="0.000693"/>
    </inertial>
    <visual name="r_forearm_visual_0"><origin xyz="0 0 0.092" rpy="0 0 0"/><geometry><cylinder radius="0.043" length="0.19"/></geometry><material name="r_forearm_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_forearm_collision_0"><origin xyz="0 0 0.092" rpy="0 0 0"/><geometry><cylinder radius="0.043" length="0.19"/></geometry></collision>
  </link>
  <joint name="r_joint6" type="revolute"><parent link="r_link6"/><child link="r_forearm"/><origin xyz="0.123 -0.045 0" rpy="1.570796327 0 1.570796327"/><axis xyz="0 0 1"/><limit lower="-3.141592654" upper="3.141592654" velocity="6.5" effort="1000"/></joint>
  <link name="r_palm_axis">
    <inertial>
      <origin xyz="0 -0.009032 0" rpy="0 0 0"/>
      <mass value="0.048274"/>
      <inertia ixx="9.3e-06" ixy="0" ixz="0" iyy="1.22e-05" iyz="0" izz="1.7e-05"/>
    </inertial>
    <visual name="r_palm_axis_visual_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.032"/></geometry><material name="r_palm_axis_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_palm_axis_collision_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.032"/></geometry></collision>
  </link>
  <joint name="r_joint7" type="revolute"><parent link="r_forearm"/><child link="r_palm_axis"/><origin xyz="0 0 0.184" rpy="1.570796327 0 0"/><axis xyz="0 0 1"/><limit lower="-0.7853981634" upper="0.7853981634" velocity="10.0" effort="50"/></joint>
  <link name="r_palm">
    <inertial>
      <origin xyz="-0.01 0.05 0" rpy="0 0 0"/>
      <mass value="0.1226"/>
      <inertia ixx="0.00012" ixy="0" ixz="0" iyy="8e-05" iyz="0" izz="0.00012"/>
    </inertial>
    <visual name="r_palm_visual_0"><origin xyz="-0.0125 0.05 0" rpy="0 0 0"/><geometry><box size="0.065 0.104 0.1"/></geometry><material name="r_palm_color"><color rgba="0.85 0.85 0.88 1"/></material></visual>
    <collision name="r_palm_collision_0"><origin xyz="-0.0125 0.05 0" rpy="0 0 0"/><geometry><box size="0.065 0.104 0.1"/></geometry></collision>
  </link>
  <joint name="r_joint8" type="revolute"><parent link="r_palm_axis"/><child link="r_palm"/><origin xyz="0 0 0" rpy="0 1.570796327 0"/><axis xyz="0 0 1"/><limit lower="-0.7853981634" upper="0.7853981634" velocity="10.0" effort="50"/></joint>
  <link name="r_tool0"/>
  <joint name="r_joint_tool0" type="fixed"><parent link="r_palm"/><child link="r_tool0"/><origin xyz="-0.0011171786 0.0818708881 -0.0130285291" rpy="0.0838954 -0.08902792 -2.92922802"/></joint>
  <link name="r_laser"/>
  <joint name="r_joint_laser" type="fixed"><parent link="r_palm"/><child link="r_laser"/><origin xyz="-0.00030337 0.04498324 0" rpy="0 0 3.141592654"/></joint>
  <link name="l_link1">
    <inertial>
      <origin xyz="1e-06 0 0.06092" rpy="0 0 0"/>
      <mass value="0.902296"/>
      <inertia ixx="0.001343" ixy="0" ixz="0" iyy="0.001345" iyz="0" izz="0.000397"/>
    </inertial>
    <visual name="l_link1_visual_0"><origin xyz="0 0 0.063" rpy="0 0 0"/><geometry><box size="0.056 0.056 0.128"/></geometry><material name="l_link1_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link1_collision_0"><origin xyz="0 0 0.063" rpy="0 0 0"/><geometry><box size="0.056 0.056 0.128"/></geometry></collision>
  </link>
  <joint name="l_joint_mount" type="fixed"><parent link="base_link"/><child link="l_link1"/><origin xyz="-0.027 0.0605 0.373" rpy="-1.570796327 3.141592654 0"/></joint>
  <link name="l_link2">
    <inertial>
      <origin xyz="0 0.000436 0.032021" rpy="0 0 0"/>
      <mass value="0.985121"/>
      <inertia ixx="0.001611" ixy="0" ixz="0" iyy="0.000473" iyz="0" izz="0.001599"/>
    </inertial>
    <visual name="l_link2_visual_0"><origin xyz="0 0 0.003" rpy="0 0 0"/><geometry><box size="0.062 0.056 0.008"/></geometry><material name="l_link2_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link2_collision_0"><origin xyz="0 0 0.003" rpy="0 0 0"/><geometry><box size="0.062 0.056 0.008"/></geometry></collision>
    <visual name="l_link2_visual_1"><origin xyz="0 0 0.033" rpy="0 0 0"/><geometry><box size="0.062 0.1401 0.056"/></geometry><material name="l_link2_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link2_collision_1"><origin xyz="0 0 0.033" rpy="0 0 0"/><geometry><box size="0.062 0.1401 0.056"/></geometry></collision>
  </link>
  <joint name="l_joint1" type="fixed"><parent link="l_link1"/><child link="l_link2"/><origin xyz="0 0 0.126" rpy="0 -0 -3.140796327"/></joint>
  <link name="l_link3">
    <inertial>
      <origin xyz="0.015706 -0.07034 0.199125" rpy="0 0 0"/>
      <mass value="1.50141"/>
      <inertia ixx="0.013723" ixy="0" ixz="0" iyy="0.012824" iyz="0" izz="0.002524"/>
    </inertial>
    <visual name="l_link3_visual_0"><origin xyz="0.0001 -0.1395 0.0091" rpy="0 0 0"/><geometry><box size="0.0547 0.0051 0.0503"/></geometry><material name="l_link3_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link3_collision_0"><origin xyz="0.0001 -0.1395 0.0091" rpy="0 0 0"/><geometry><box size="0.0547 0.0051 0.0503"/></geometry></collision>
    <visual name="l_link3_visual_1"><origin xyz="0 -0.0004 0" rpy="1.570796327 0 0"/><geometry><cylinder radius="0.0429" length="0.0088"/></geometry><material name="l_link3_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link3_collision_1"><origin xyz="0 -0.0004 0" rpy="1.570796327 0 0"/><geometry><cylinder radius="0.0429" length="0.0088"/></geometry></collision>
    <visual name="l_link3_visual_2"><origin xyz="0 -0.069 0.0454" rpy="0 0 0"/><geometry><box size="0.0601 0.1461 0.0263"/></geometry><material name="l_link3_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link3_collision_2"><origin xyz="0 -0.069 0.0454" rpy="0 0 0"/><geometry><box size="0.0601 0.1461 0.0263"/></geometry></collision>
    <visual name="l_link3_visual_3"><origin xyz="0 -0.069 0.1386" rpy="0 0 0"/><geometry><box size="0.0601 0.0842 0.1642"/></geometry><material name="l_link3_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link3_collision_3"><origin xyz="0 -0.069 0.1386" rpy="0 0 0"/><geometry><box size="0.0601 0.0842 0.1642"/></geometry></collision>
    <visual name="l_link3_visual_4"><origin xyz="0.0189 -0.069 0.2602" rpy="0 0 0"/><geometry><box size="0.0978 0.116 0.0831"/></geometry><material name="l_link3_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link3_collision_4"><origin xyz="0.0189 -0.069 0.2602" rpy="0 0 0"/><geometry><box size="0.0978 0.116 0.0831"/></geometry></collision>
  </link>
  <joint name="l_joint2" type="fixed"><parent link="l_link2"/><child link="l_link3"/><origin xyz="0 0.069 0.033" rpy="0 -0 0"/></joint>
  <link name="l_link4">
    <inertial>
      <origin xyz="0.120352 -0.057519 0.029683" rpy="0 0 0"/>
      <mass value="1.3309"/>
      <inertia ixx="0.001287" ixy="0" ixz="0" iyy="0.004298" iyz="0" izz="0.00473"/>
    </inertial>
    <visual name="l_link4_visual_0"><origin xyz="0.0012 -0.116 0.0167" rpy="0 0 0"/><geometry><box size="0.0514 0.0051 0.0825"/></geometry><material name="l_link4_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link4_collision_0"><origin xyz="0.0012 -0.116 0.0167" rpy="0 0 0"/><geometry><box size="0.0514 0.0051 0.0825"/></geometry></collision>
    <visual name="l_link4_visual_1"><origin xyz="0.0012 -0.0009 0.0167" rpy="0 0 0"/><geometry><box size="0.0514 0.0089 0.0825"/></geometry><material name="l_link4_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link4_collision_1"><origin xyz="0.0012 -0.0009 0.0167" rpy="0 0 0"/><geometry><box size="0.0514 0.0089 0.0825"/></geometry></collision>
    <visual name="l_link4_visual_2"><origin xyz="0.0413 -0.0575 0.0259" rpy="0 0 0"/><geometry><box size="0.0329 0.122 0.0683"/></geometry><material name="l_link4_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link4_collision_2"><origin xyz="0.0413 -0.0575 0.0259" rpy="0 0 0"/><geometry><box size="0.0329 0.122 0.0683"/></geometry></collision>
    <visual name="l_link4_visual_3"><origin xyz="0.1401 -0.0575 0.03" rpy="0 0 0"/><geometry><box size="0.1688 0.0842 0.0601"/></geometry><material name="l_link4_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link4_collision_3"><origin xyz="0.1401 -0.0575 0.03" rpy="0 0 0"/><geometry><box size="0.1688 0.0842 0.0601"/></geometry></collision>
  </link>
  <joint name="l_joint3" type="fixed"><parent link="l_link3"/><child link="l_link4"/><origin xyz="0.03 -0.0115 0.264" rpy="0 -1 0"/></joint>
  <link name="l_link5">
    <inertial>
      <origin xyz="0.057143 -0.002069 0" rpy="0 0 0"/>
      <mass value="0.449696"/>
      <inertia ixx="0.000306" ixy="0" ixz="0" iyy="0.000212" iyz="0" izz="0.00039"/>
    </inertial>
    <visual name="l_link5_visual_0"><origin xyz="0.0141 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0235" length="0.0343"/></geometry><material name="l_link5_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link5_collision_0"><origin xyz="0.0141 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0235" length="0.0343"/></geometry></collision>
    <visual name="l_link5_visual_1"><origin xyz="0.0356 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0329" length="0.0128"/></geometry><material name="l_link5_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link5_collision_1"><origin xyz="0.0356 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0329" length="0.0128"/></geometry></collision>
    <visual name="l_link5_visual_2"><origin xyz="0.0625 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0501" length="0.045"/></geometry><material name="l_link5_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link5_collision_2"><origin xyz="0.0625 0 0" rpy="0 1.570796327 0"/><geometry><cylinder radius="0.0501" length="0.045"/></geometry></collision>
  </link>
  <joint name="l_joint4" type="fixed"><parent link="l_link4"/><child link="l_link5"/><origin xyz="0.195 -0.0575 0.03" rpy="0 -0 0"/></joint>
  <link name="l_link6">
    <inertial>
      <origin xyz="0.068686 -0.044988 -3.4e-05" rpy="0 0 0"/>
      <mass value="0.444892"/>
      <inertia ixx="0.000215" ixy="0" ixz="0" iyy="0.000443" iyz="0" izz="0.000529"/>
    </inertial>
    <visual name="l_link6_visual_0"><origin xyz="0.0073 -0.0915 0" rpy="0 0 0"/><geometry><box size="0.0367 0.0051 0.0434"/></geometry><material name="l_link6_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link6_collision_0"><origin xyz="0.0073 -0.0915 0" rpy="0 0 0"/><geometry><box size="0.0367 0.0051 0.0434"/></geometry></collision>
    <visual name="l_link6_visual_1"><origin xyz="0 -0.0004 0" rpy="1.570796327 0 0"/><geometry><cylinder radius="0.0331" length="0.0088"/></geometry><material name="l_link6_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link6_collision_1"><origin xyz="0 -0.0004 0" rpy="1.570796327 0 0"/><geometry><cylinder radius="0.0331" length="0.0088"/></geometry></collision>
    <visual name="l_link6_visual_2"><origin xyz="0.0334 -0.045 0" rpy="0 0 0"/><geometry><box size="0.0196 0.098 0.0441"/></geometry><material name="l_link6_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link6_collision_2"><origin xyz="0.0334 -0.045 0" rpy="0 0 0"/><geometry><box size="0.0196 0.098 0.0441"/></geometry></collision>
    <visual name="l_link6_visual_3"><origin xyz="0.0826 -0.045 0" rpy="0 0 0"/><geometry><box size="0.0828 0.0441 0.0441"/></geometry><material name="l_link6_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_link6_collision_3"><origin xyz="0.0826 -0.045 0" rpy="0 0 0"/><geometry><box size="0.0828 0.0441 0.0441"/></geometry></collision>
  </link>
  <joint name="l_joint5" type="fixed"><parent link="l_link5"/><child link="l_link6"/><origin xyz="0.063 0.045 0" rpy="0 -0 0"/></joint>
  <link name="l_forearm">
    <inertial>
      <origin xyz="0 0.002514 0.080266" rpy="0 0 0"/>
      <mass value="0.785975"/>
      <inertia ixx="0.001561" ixy="0" ixz="0" iyy="0.001714" iyz="0" izz="0.000693"/>
    </inertial>
    <visual name="l_forearm_visual_0"><origin xyz="0 0 0.092" rpy="0 0 0"/><geometry><cylinder radius="0.043" length="0.19"/></geometry><material name="l_forearm_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_forearm_collision_0"><origin xyz="0 0 0.092" rpy="0 0 0"/><geometry><cylinder radius="0.043" length="0.19"/></geometry></collision>
  </link>
  <joint name="l_joint6" type="fixed"><parent link="l_link6"/><child link="l_forearm"/><origin xyz="0.123 -0.045 0" rpy="1.570796327 -0 1.570796327"/></joint>
  <link name="l_palm_axis">
    <inertial>
      <origin xyz="0 -0.009032 0" rpy="0 0 0"/>
      <mass value="0.048274"/>
      <inertia ixx="9.3e-06" ixy="0" ixz="0" iyy="1.22e-05" iyz="0" izz="1.7e-05"/>
    </inertial>
    <visual name="l_palm_axis_visual_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.032"/></geometry><material name="l_palm_axis_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_palm_axis_collision_0"><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.032"/></geometry></collision>
  </link>
  <joint name="l_joint7" type="fixed"><parent link="l_forearm"/><child link="l_palm_axis"/><origin xyz="0 0 0.184" rpy="1.570796327 -0 0"/></joint>
  <link name="l_palm">
    <inertial>
      <origin xyz="-0.01 0.05 0" rpy="0 0 0"/>
      <mass value="0.1226"/>
      <inertia ixx="0.00012" ixy="0" ixz="0" iyy="8e-05" iyz="0" izz="0.00012"/>
    </inertial>
    <visual name="l_palm_visual_0"><origin xyz="-0.0125 0.05 0" rpy="0 0 0"/><geometry><box size="0.065 0.104 0.1"/></geometry><material name="l_palm_color"><color rgba="0.6 0.6 0.64 1"/></material></visual>
    <collision name="l_palm_collision_0"><origin xyz="-0.0125 0.05 0" rpy="0 0 0"/><geometry><box size="0.065 0.104 0.1"/></geometry></collision>
  </link>
  <joint name="l_joint8" type="fixed"><parent link="l_palm_axis"/><child link="l_palm"/><origin xyz="0 0 0" rpy="-0 1.570796327 0"/></joint>
  <link name="l_tool0"/>
  <joint name="l_joint_tool0" type="fixed"><parent link="l_palm"/><child link="l_tool0"/><origin xyz="-0.0011171786 0.0818708881 0.0130285291" rpy="-0.0838954 0.08902792 -2.92922802"/></joint>
  <link name="l_laser"/>
  <joint name="l_joint_laser" type="fixed"><parent link="l_palm"/><child link="l_laser"/><origin xyz="-0.00030337 0.04498324 0" rpy="0 0 3.141592654"/></joint>
  <drake:collision_filter_group name="filter_base_link">
    <drake:member link="base_link"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_chest_collision_link">
    <drake:member link="chest_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_face_link">
    <drake:member link="face_link"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_front_collision_link">
    <drake:member link="front_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
    <drake:ignored_collision_filter_group name="filter_r_link4"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_front_left_collision_link">
    <drake:member link="front_left_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
    <drake:ignored_collision_filter_group name="filter_r_link4"/>
    <drake:ignored_collision_filter_group name="filter_r_link5"/>
    <drake:ignored_collision_filter_group name="filter_r_link6"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_front_right_collision_link">
    <drake:member link="front_right_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_r_forearm"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
    <drake:ignored_collision_filter_group name="filter_r_link4"/>
    <drake:ignored_collision_filter_group name="filter_r_link5"/>
    <drake:ignored_collision_filter_group name="filter_r_link6"/>
    <drake:ignored_collision_filter_group name="filter_r_palm"/>
    <drake:ignored_collision_filter_group name="filter_r_palm_axis"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_l_link1">
    <drake:member link="l_link1"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
    <drake:ignored_collision_filter_group name="filter_r_link4"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_l_link2">
    <drake:member link="l_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
    <drake:ignored_collision_filter_group name="filter_r_link4"/>
    <drake:ignored_collision_filter_group name="filter_r_link5"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_l_link3">
    <drake:member link="l_link3"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
    <drake:ignored_collision_filter_group name="filter_r_link4"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_l_link4">
    <drake:member link="l_link4"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_l_link5">
    <drake:member link="l_link5"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_left_collision_link">
    <drake:member link="left_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_r_forearm"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
    <drake:ignored_collision_filter_group name="filter_r_link4"/>
    <drake:ignored_collision_filter_group name="filter_r_link5"/>
    <drake:ignored_collision_filter_group name="filter_r_link6"/>
    <drake:ignored_collision_filter_group name="filter_r_palm_axis"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_neck_link">
    <drake:member link="neck_link"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_plate_link">
    <drake:member link="plate_link"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_r_forearm">
    <drake:member link="r_forearm"/>
    <drake:ignored_collision_filter_group name="filter_r_link4"/>
    <drake:ignored_collision_filter_group name="filter_r_link5"/>
    <drake:ignored_collision_filter_group name="filter_r_link6"/>
    <drake:ignored_collision_filter_group name="filter_r_palm"/>
    <drake:ignored_collision_filter_group name="filter_r_palm_axis"/>
    <drake:ignored_collision_filter_group name="filter_realsense_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_left_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_right_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_right_collision_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_r_link1">
    <drake:member link="r_link1"/>
    <drake:ignored_collision_filter_group name="filter_r_link2"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_r_link2">
    <drake:member link="r_link2"/>
    <drake:ignored_collision_filter_group name="filter_r_link3"/>
    <drake:ignored_collision_filter_group name="filter_r_link4"/>
    <drake:ignored_collision_filter_group name="filter_r_palm"/>
    <drake:ignored_collision_filter_group name="filter_r_palm_axis"/>
    <drake:ignored_collision_filter_group name="filter_realsense_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_left_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_right_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_right_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_tilt_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_r_link3">
    <drake:member link="r_link3"/>
    <drake:ignored_collision_filter_group name="filter_r_link4"/>
    <drake:ignored_collision_filter_group name="filter_r_link5"/>
    <drake:ignored_collision_filter_group name="filter_r_palm"/>
    <drake:ignored_collision_filter_group name="filter_r_palm_axis"/>
    <drake:ignored_collision_filter_group name="filter_realsense_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_left_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_right_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_right_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_tilt_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_r_link4">
    <drake:member link="r_link4"/>
    <drake:ignored_collision_filter_group name="filter_r_link5"/>
    <drake:ignored_collision_filter_group name="filter_r_link6"/>
    <drake:ignored_collision_filter_group name="filter_r_palm"/>
    <drake:ignored_collision_filter_group name="filter_r_palm_axis"/>
    <drake:ignored_collision_filter_group name="filter_realsense_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_left_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_right_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_right_collision_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_r_link5">
    <drake:member link="r_link5"/>
    <drake:ignored_collision_filter_group name="filter_r_link6"/>
    <drake:ignored_collision_filter_group name="filter_r_palm"/>
    <drake:ignored_collision_filter_group name="filter_r_palm_axis"/>
    <drake:ignored_collision_filter_group name="filter_realsense_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_left_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_right_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_right_collision_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_r_link6">
    <drake:member link="r_link6"/>
    <drake:ignored_collision_filter_group name="filter_r_palm"/>
    <drake:ignored_collision_filter_group name="filter_r_palm_axis"/>
    <drake:ignored_collision_filter_group name="filter_realsense_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_left_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_right_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_right_collision_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_r_palm">
    <drake:member link="r_palm"/>
    <drake:ignored_collision_filter_group name="filter_r_palm_axis"/>
    <drake:ignored_collision_filter_group name="filter_realsense_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_left_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_right_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_right_collision_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_r_palm_axis">
    <drake:member link="r_palm_axis"/>
    <drake:ignored_collision_filter_group name="filter_realsense_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_left_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_rear_right_collision_link"/>
    <drake:ignored_collision_filter_group name="filter_right_collision_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_realsense_link">
    <drake:member link="realsense_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_rear_collision_link">
    <drake:member link="rear_collision_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_rear_left_collision_link">
    <drake:member link="rear_left_collision_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_rear_right_collision_link">
    <drake:member link="rear_right_collision_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_right_collision_link">
    <drake:member link="right_collision_link"/>
  </drake:collision_filter_group>
  <drake:collision_filter_group name="filter_tilt_link">
    <drake:member link="tilt_link"/>
  </drake:collision_filter_group>
</robot>
