<?xml version="1.0"?>
<!--

  two_dof.urdf : the simple 2 DOF manipulator of homework 6 (section 3.8).
  The homework figure is MISSING from the text, so the design is ours: a
  revolute-prismatic (RP) planar arm, which makes the 3x2 Jacobian of
  part (c) (dx, dy, dphi) non-trivial and the workspace an annulus.

    * joint1: revolute about +z at the base origin, limits [-pi, pi].
    * link1: a fixed boom of length 0.25 m along its +x axis (plus a thin
      guide rail drawn from 0.25 m to 1.0 m, visual only).
    * joint2: PRISMATIC along link1's +x axis, origin at x = 0.25 m on link1,
      limits d in [0.0, 0.75] m (so the tool radius is 0.25 .. 1.0 m).
    * link2: the slider (carriage); the tool frame sits at the slider origin
      (offset 0.0), with the same orientation as link1.
    * At q = 0 the boom lies along +x and the slider is fully retracted.
    * effort 50 N m / 100 N, velocity 2 rad/s / 0.5 m/s: nominal.
    * Collision: each visual's box, cylinder or sphere again, 3 mm larger on
      every face (urdf/README.md, "Collision geometry").
      The slider never comes near the base puck; two_dof.srdf disables every
      pair (Adjacent, Never), as a layered planar chain would anyway.

  Forward kinematics (q = (theta1, d)):
    p = (0.25 + d) (cos theta1, sin theta1, 0),  phi = theta1,
    0T_tool = Rz(theta1) Tx(0.25 + d)
  Reachable workspace: the annulus 0.25 m <= r <= 1.0 m; orientation
  phi = theta1 (the tool always points radially outward).
  Jacobian (x, y, phi):
    [[-(0.25 + d) s1, c1], [(0.25 + d) c1, s1], [1, 0]]

  Joint order (q): joint1, joint2
  Named frames: base_link, link1, link2, tool (default end-effector frame)
-->
<robot name="two_dof">

  <!-- materials (rgba) -->
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="link_blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="link_orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="link_green"><color rgba="0.25 0.7 0.35 1"/></material>
  <material name="joint_black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="tool_red"><color rgba="0.9 0.15 0.15 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0038" ixy="0" ixz="0" iyy="0.0038" iyz="0" izz="0.0064"/>
    </inertial>
    <visual name="base_link_visual">
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.06"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision name="base_link_collision">
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.083" length="0.066"/></geometry>
    </collision>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50" velocity="2"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000141667" ixy="0" ixz="0" iyy="0.00264167" iyz="0" izz="0.00270833"/>
    </inertial>
    <visual name="link1_visual_0">
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.05 0.03"/></geometry>
      <material name="link_blue"/>
    </visual>
    <visual name="link1_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="joint_black"/>
    </visual>
    <visual name="link1_visual_2">
      <origin xyz="0.625 0 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.75 0.02 0.01"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision name="link1_collision_0">
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.256 0.056 0.036"/></geometry>
    </collision>
    <collision name="link1_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.056"/></geometry>
    </collision>
    <collision name="link1_collision_2">
      <origin xyz="0.625 0 -0.02" rpy="0 0 0"/>
      <geometry><box size="0.756 0.026 0.016"/></geometry>
    </collision>
  </link>

  <joint name="joint2" type="prismatic">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.75" effort="100" velocity="0.5"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00013" ixy="0" ixz="0" iyy="0.00013" iyz="0" izz="0.00018"/>
    </inertial>
    <visual name="link2_visual">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.04"/></geometry>
      <material name="link_orange"/>
    </visual>
    <collision name="link2_collision">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.066 0.066 0.046"/></geometry>
    </collision>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
    <child link="tool"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.5e-06" ixy="0" ixz="0" iyy="2.5e-06" iyz="0" izz="2.5e-06"/>
    </inertial>
    <visual name="tool_visual">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
      <material name="tool_red"/>
    </visual>
    <collision name="tool_collision">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.028"/></geometry>
    </collision>
  </link>

</robot>
