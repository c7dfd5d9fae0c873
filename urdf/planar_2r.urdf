<?xml version="1.0"?>
<!--

  planar_2r.urdf : the two degree of freedom, planar 2R robot of
  Figure 3.6 (section 3.3 forward kinematics; also used in 3.4 workspace,
  Fig. 3.7; 3.5 inverse kinematics, Figs. 3.8/3.9; 3.6 Jacobian, Figs. 3.10/
  3.11) and Figure 3.15 (homework 2).

  Chapter frames -> URDF frames:
    frame 0 (base)          = base_link (world x-y plane is the robot plane)
    frame 1 (on link 1)     = link1 (origin on the joint 1 axis)
    frame 2 (elbow)         = link2 (origin on the joint 2 axis, x = l1 on link1)
    frame 3 (endpoint)      = tool  (fixed, x = l2 on link2)

  Forward kinematics (chapter eq. for Fig. 3.6):
    x = l1 c1 + l2 c12,  y = l1 s1 + l2 s12,  z = 0,  R(tool) = Rz(theta1 + theta2)

  Design choices the chapter leaves open:
    * l1 = l2 = 1.0 m: homework 2(c) uses l1 = l2 = 1; with l1 = l2 the origin
      is reachable and is the (single point) dextrous workspace (section 3.4).
    * Both axes +z, so positive angles are counter-clockwise seen from +z,
      as in the chapter's figures; at q = 0 both links lie along +x
      (theta2 = 0 is the outer workspace boundary / singular posture).
    * Limits [-pi, pi] on both joints: the full circle of the textbook model
      (revolute, not continuous, so the configuration space is bounded and
      theta2 = +/-pi, the inner boundary, is still reachable).
    * effort 50 N m, velocity 2 rad/s: nominal values, not used by kinematics.
    * Visuals: boxes along the links, black hub cylinders on the joint axes,
      a grey base puck below the plane, a red sphere at the tool point.
      Masses 1 kg per link (box inertia), base 2 kg, tool 0.01 kg.
    * Collision: each visual's box, cylinder or sphere again, 3 mm larger on
      every face (urdf/README.md, "Collision geometry"). The links are drawn
      in one plane, but a real planar arm stacks them at different heights
      so that each passes over the ones before it, as the full-circle ranges
      and the workspace assume (theta2 = +/-pi folds link2 over link1 and
      brings the tool over the base): planar_2r.srdf disables every pair of
      the chain (Adjacent, Never, or User = layered).

  Joint order (q): joint1, joint2
  Named frames: base_link, link1, link2, tool (default end-effector frame)
-->
<robot name="planar_2r">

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

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50" velocity="2"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.000208333" ixy="0" ixz="0" iyy="0.0834083" iyz="0" izz="0.0834667"/>
    </inertial>
    <visual name="link2_visual_0">
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1 0.04 0.03"/></geometry>
      <material name="link_orange"/>
    </visual>
    <visual name="link2_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="link2_collision_0">
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry><box size="1.006 0.046 0.036"/></geometry>
    </collision>
    <collision name="link2_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.056"/></geometry>
    </collision>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link2"/>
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
