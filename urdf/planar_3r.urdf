<?xml version="1.0"?>
<!--

  planar_3r.urdf : the redundant planar 3R manipulator of section 3.7,
  Figures 3.13 (configurations on the same self-motion) and 3.14 (a trace
  along the self-motion manifold).

  Forward kinematics (section 3.7):
    x = l1 c1 + l2 c12 + l3 c123,  y = l1 s1 + l2 s12 + l3 s123,
    R(tool) = Rz(theta1 + theta2 + theta3)
  Null space (chapter): [l2 l3 s3, -l2 l3 s3 - l1 l3 s23, l1 l2 s2 + l1 l3 s23]

  Design choices the chapter leaves open:
    * Link lengths l1 = 1.0 m, l2 = 0.8 m, l3 = 0.6 m: OUR choice (the chapter
      gives no numbers). Unequal, decreasing lengths give an annular reachable
      workspace (inner radius 0 since l1 < l2 + l3, outer radius 2.4 m) and
      non-degenerate self-motion manifolds, like the figures.
    * All axes +z; at q = 0 all links lie along +x (fully stretched, singular).
    * Limits [-pi, pi] on all joints (full circle, revolute not continuous).
    * effort 50 N m, velocity 2 rad/s: nominal.
    * Visuals: boxes along links, hub cylinders, base puck, red tool sphere.
      Masses 1.0 / 0.8 / 0.6 kg (about 1 kg per metre), base 2 kg.
    * Collision: each visual's box, cylinder or sphere again, 3 mm larger on
      every face (urdf/README.md, "Collision geometry"). The links are drawn
      in one plane, but a real planar arm stacks them at different heights
      so that each passes over the ones before it, as the full-circle ranges
      and the workspace assume (reaching the origin brings link3 and the
      tool back over link1 and the base): planar_3r.srdf disables every pair of
      the chain (Adjacent, Never, or User = layered).

  Joint order (q): joint1, joint2, joint3
  Named frames: base_link, link1, link2, link3, tool (default end-effector,
  at x = l3 on link3)
-->
<robot name="planar_3r">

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
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000195" ixy="0" ixz="0" iyy="0.0427267" iyz="0" izz="0.0428017"/>
    </inertial>
    <visual name="link2_visual_0">
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <geometry><box size="0.8 0.045 0.03"/></geometry>
      <material name="link_orange"/>
    </visual>
    <visual name="link2_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="link2_collision_0">
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <geometry><box size="0.806 0.051 0.036"/></geometry>
    </collision>
    <collision name="link2_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.056"/></geometry>
    </collision>
  </link>

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50" velocity="2"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.000125" ixy="0" ixz="0" iyy="0.018045" iyz="0" izz="0.01808"/>
    </inertial>
    <visual name="link3_visual_0">
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <geometry><box size="0.6 0.04 0.03"/></geometry>
      <material name="link_green"/>
    </visual>
    <visual name="link3_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="link3_collision_0">
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <geometry><box size="0.606 0.046 0.036"/></geometry>
    </collision>
    <collision name="link3_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.056"/></geometry>
    </collision>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="link3"/>
    <child link="tool"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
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
