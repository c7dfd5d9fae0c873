<?xml version="1.0"?>
<!--

  compound_frames.urdf : the compound transformation of Figure 3.4
  (section 3.2.3, EXAMPLE), as FIXED joints only (no degrees of freedom):

    0T4 = 0T1 1T2 2T3 3T4
    0T1 = translation(x0, 1.0)      joint t01  frame_0 -> frame_1
    1T2 = translation(y1, 1.0)      joint t12  frame_1 -> frame_2
    2T3 = translation(z2, 1.0)      joint t23  frame_2 -> frame_3
    3T4 = rotation(y3, -pi/4)       joint r34  frame_3 -> frame_4
                                    (rpy = 0 -0.785398163397448 0)
  Result (chapter):
    0T4 = [[0.707, 0, -0.707, 1], [0, 1, 0, 1], [0.707, 0, 0.707, 1], [0, 0, 0, 1]]
    CASE 1: (0, 0, 0) in frame 4 -> (1, 1, 1) in frame 0
    CASE 2: (1, 0, 0) in frame 4 -> (1.707, 1, 1.707) in frame 0

  Design choices: root link is frame_0 (not base_link) so that the link
  names match the chapter's frame numbers. Each frame link carries a small
  sphere at its origin and three thin axis cylinders (x red, y green,
  z blue, 0.2 m, visual only) and a tiny inertial (10 g sphere) so the tree
  loads in every parser. There are no joints to limit; nq = 0.

  Collision: each visual's sphere or cylinder again, 3 mm larger on every
  face (urdf/README.md, "Collision geometry"). The frames are one rigid body
  (fixed joints), so compound_frames.srdf disables every pair; the shapes
  only matter against a scene.

  Joint order (q): none (nq = 0)
  Named frames: frame_0, frame_1, frame_2, frame_3, frame_4 (default frame)
-->
<robot name="compound_frames">

  <!-- materials (rgba) -->
  <material name="origin_grey"><color rgba="0.4 0.4 0.4 1"/></material>
  <material name="axis_x_red"><color rgba="0.9 0.1 0.1 1"/></material>
  <material name="axis_y_green"><color rgba="0.1 0.8 0.1 1"/></material>
  <material name="axis_z_blue"><color rgba="0.1 0.2 0.9 1"/></material>

  <link name="frame_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="3.6e-06" ixy="0" ixz="0" iyy="3.6e-06" iyz="0" izz="3.6e-06"/>
    </inertial>
    <visual name="frame_0_visual_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="origin_grey"/>
    </visual>
    <visual name="frame_0_visual_1">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_x_red"/>
    </visual>
    <visual name="frame_0_visual_2">
      <origin xyz="0 0.1 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_y_green"/>
    </visual>
    <visual name="frame_0_visual_3">
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_z_blue"/>
    </visual>
    <collision name="frame_0_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
    </collision>
    <collision name="frame_0_collision_1">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
    <collision name="frame_0_collision_2">
      <origin xyz="0 0.1 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
    <collision name="frame_0_collision_3">
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
  </link>

  <joint name="t01" type="fixed">
    <parent link="frame_0"/>
    <child link="frame_1"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>

  <link name="frame_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="3.6e-06" ixy="0" ixz="0" iyy="3.6e-06" iyz="0" izz="3.6e-06"/>
    </inertial>
    <visual name="frame_1_visual_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="origin_grey"/>
    </visual>
    <visual name="frame_1_visual_1">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_x_red"/>
    </visual>
    <visual name="frame_1_visual_2">
      <origin xyz="0 0.1 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_y_green"/>
    </visual>
    <visual name="frame_1_visual_3">
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_z_blue"/>
    </visual>
    <collision name="frame_1_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
    </collision>
    <collision name="frame_1_collision_1">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
    <collision name="frame_1_collision_2">
      <origin xyz="0 0.1 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
    <collision name="frame_1_collision_3">
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
  </link>

  <joint name="t12" type="fixed">
    <parent link="frame_1"/>
    <child link="frame_2"/>
    <origin xyz="0 1 0" rpy="0 0 0"/>
  </joint>

  <link name="frame_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="3.6e-06" ixy="0" ixz="0" iyy="3.6e-06" iyz="0" izz="3.6e-06"/>
    </inertial>
    <visual name="frame_2_visual_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="origin_grey"/>
    </visual>
    <visual name="frame_2_visual_1">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_x_red"/>
    </visual>
    <visual name="frame_2_visual_2">
      <origin xyz="0 0.1 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_y_green"/>
    </visual>
    <visual name="frame_2_visual_3">
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_z_blue"/>
    </visual>
    <collision name="frame_2_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
    </collision>
    <collision name="frame_2_collision_1">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
    <collision name="frame_2_collision_2">
      <origin xyz="0 0.1 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
    <collision name="frame_2_collision_3">
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
  </link>

  <joint name="t23" type="fixed">
    <parent link="frame_2"/>
    <child link="frame_3"/>
    <origin xyz="0 0 1" rpy="0 0 0"/>
  </joint>

  <link name="frame_3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="3.6e-06" ixy="0" ixz="0" iyy="3.6e-06" iyz="0" izz="3.6e-06"/>
    </inertial>
    <visual name="frame_3_visual_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="origin_grey"/>
    </visual>
    <visual name="frame_3_visual_1">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_x_red"/>
    </visual>
    <visual name="frame_3_visual_2">
      <origin xyz="0 0.1 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_y_green"/>
    </visual>
    <visual name="frame_3_visual_3">
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_z_blue"/>
    </visual>
    <collision name="frame_3_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
    </collision>
    <collision name="frame_3_collision_1">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
    <collision name="frame_3_collision_2">
      <origin xyz="0 0.1 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
    <collision name="frame_3_collision_3">
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
  </link>

  <joint name="r34" type="fixed">
    <parent link="frame_3"/>
    <child link="frame_4"/>
    <origin xyz="0 0 0" rpy="0 -0.785398163397448 0"/>
  </joint>

  <link name="frame_4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="3.6e-06" ixy="0" ixz="0" iyy="3.6e-06" iyz="0" izz="3.6e-06"/>
    </inertial>
    <visual name="frame_4_visual_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="origin_grey"/>
    </visual>
    <visual name="frame_4_visual_1">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_x_red"/>
    </visual>
    <visual name="frame_4_visual_2">
      <origin xyz="0 0.1 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_y_green"/>
    </visual>
    <visual name="frame_4_visual_3">
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.006" length="0.2"/></geometry>
      <material name="axis_z_blue"/>
    </visual>
    <collision name="frame_4_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
    </collision>
    <collision name="frame_4_collision_1">
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
    <collision name="frame_4_collision_2">
      <origin xyz="0 0.1 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
    <collision name="frame_4_collision_3">
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.206"/></geometry>
    </collision>
  </link>

</robot>
