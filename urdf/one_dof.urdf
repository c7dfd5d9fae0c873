<?xml version="1.0"?>
<!--

  one_dof.urdf : the simple 1 DOF manipulator of homework 5 (section 3.8).
  The homework figure is MISSING from the text, so the design is ours:

    * One revolute joint joint1 about +z at the base origin (frame 0 =
      base_link), one link link1 of length 1.0 m along its +x axis, and the
      endpoint frame tool at x = 1.0 m on link1 (the "defined coordinate
      systems" of the exercise are taken as: frame 0 = base_link,
      frame 1 = link1, endpoint frame = tool, all z axes = +z).
    * At q = 0 the link lies along +x.
    * Limit [-pi, pi] (full turn; revolute, not continuous).
    * effort 50 N m, velocity 2 rad/s: nominal.
    * Collision: each visual's box, cylinder or sphere again, 3 mm larger on
      every face (urdf/README.md, "Collision geometry").
      one_dof.srdf disables the only pairs, base / link1 / tool (adjacent).

  Forward kinematics: 0T_tool = Rz(theta) Tx(1.0), i.e.
    p = (cos theta, sin theta, 0), orientation Rz(theta).
  Reachable workspace: the circle of radius 1.0 m about the base origin.
  Jacobian J(2x1) = [-sin theta, cos theta]^T.

  Joint order (q): joint1
  Named frames: base_link, link1, tool (default end-effector frame)
-->
<robot name="one_dof">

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
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.000283333" ixy="0" ixz="0" iyy="0.0834083" iyz="0" izz="0.0835417"/>
    </inertial>
    <visual name="link1_visual_0">
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1 0.05 0.03"/></geometry>
      <material name="link_blue"/>
    </visual>
    <visual name="link1_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="link1_collision_0">
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.006 0.056 0.036"/></geometry>
    </collision>
    <collision name="link1_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.056"/></geometry>
    </collision>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link1"/>
    <child link="tool"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>

  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="1.6e-06" ixy="0" ixz="0" iyy="1.6e-06" iyz="0" izz="1.6e-06"/>
    </inertial>
    <visual name="tool_visual">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.02"/></geometry>
      <material name="tool_red"/>
    </visual>
    <collision name="tool_collision">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.023"/></geometry>
    </collision>
  </link>

</robot>
