<?xml version="1.0"?>
<!--

  utah_mit_finger.urdf : the three distal joints of one finger of the
  Utah/MIT dextrous hand, section 3.6.3 (manipulability), Figure 3.1
  (maximum manipulability model) and Figure 3.12 (fingertip trajectories
  of the postural Jacobian). Planar in the world x-y plane.

  Design choices the chapter leaves open:
    * Phalanx lengths proximal 0.043 m, medial 0.033 m, distal 0.026 m:
      OUR choice. The chapter says the relative link lengths are shown in
      Figure 3.12, which is missing; these values are roughly those of a
      human index finger, which the anthropomorphic Utah/MIT finger
      approximates. They are not published Utah/MIT dimensions.
    * Only the three distal (flexion) joints are modelled, in the x-y plane
      ("the manipulability field was computed in the plane of the last three
      joints"); the abduction joint of the real finger is omitted.
    * Axes +z, flexion is POSITIVE rotation (the finger curls toward +y);
      at q = 0 the finger is straight along +x.
    * Limits (human-like ranges, OUR choice; the chapter ignores limits when
      computing manipulability):
        finger_joint1 (MCP-like) [-0.35, 1.57] rad  (-20 deg .. 90 deg)
        finger_joint2 (PIP-like) [ 0.00, 1.75] rad  (  0 deg .. 100 deg)
        finger_joint3 (DIP-like) [ 0.00, 1.57] rad  (  0 deg .. 90 deg)
    * effort 1 N m, velocity 5 rad/s: nominal.
    * Masses 25 / 15 / 10 g (box inertias), fingertip marker 2 g.
    * Collision: each visual's box, cylinder or sphere again, 3 mm larger on
      every face (urdf/README.md, "Collision geometry").
      The phalanges share one plane, as a real finger's do: the pairs that
      can touch within the limits (the curled distal phalanx and fingertip
      against the knuckle mount and the proximal phalanx) stay checked;
      utah_mit_finger.srdf disables the others.
    * base_link is the finger's base / knuckle mount (a small grey block
      behind the first joint); finger_joint1 is at its origin.

  Forward kinematics: with l = (0.043, 0.033, 0.026),
    x = l1 c1 + l2 c12 + l3 c123,  y = l1 s1 + l2 s12 + l3 s123.

  Joint order (q): finger_joint1, finger_joint2, finger_joint3
  Named frames: base_link, phalanx1, phalanx2, phalanx3,
    fingertip (default end-effector frame, x = 0.026 m on phalanx3)
-->
<robot name="utah_mit_finger">

  <!-- materials (rgba) -->
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="phalanx_skin"><color rgba="0.93 0.78 0.65 1"/></material>
  <material name="fingertip_red"><color rgba="0.9 0.15 0.15 1"/></material>
  <material name="joint_black"><color rgba="0.1 0.1 0.1 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="-0.015 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="4.27083e-06" ixy="0" ixz="0" iyy="5.41667e-06" iyz="0" izz="6.35417e-06"/>
    </inertial>
    <visual name="base_link_visual">
      <origin xyz="-0.015 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.025 0.02"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision name="base_link_collision">
      <origin xyz="-0.015 0 0" rpy="0 0 0"/>
      <geometry><box size="0.036 0.031 0.026"/></geometry>
    </collision>
  </link>

  <joint name="finger_joint1" type="revolute">
    <parent link="base_link"/>
    <child link="phalanx1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.35" upper="1.57" effort="1" velocity="5"/>
  </joint>

  <link name="phalanx1">
    <inertial>
      <origin xyz="0.0215 0 0" rpy="0 0 0"/>
      <mass value="0.025"/>
      <inertia ixx="1.20833e-06" ixy="0" ixz="0" iyy="4.38542e-06" iyz="0" izz="4.52708e-06"/>
    </inertial>
    <visual name="phalanx1_visual_0">
      <origin xyz="0.0215 0 0" rpy="0 0 0"/>
      <geometry><box size="0.043 0.018 0.016"/></geometry>
      <material name="phalanx_skin"/>
    </visual>
    <visual name="phalanx1_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.009" length="0.021"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="phalanx1_collision_0">
      <origin xyz="0.0215 0 0" rpy="0 0 0"/>
      <geometry><box size="0.049 0.024 0.022"/></geometry>
    </collision>
    <collision name="phalanx1_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.027"/></geometry>
    </collision>
  </link>

  <joint name="finger_joint2" type="revolute">
    <parent link="phalanx1"/>
    <child link="phalanx2"/>
    <origin xyz="0.043 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1.75" effort="1" velocity="5"/>
  </joint>

  <link name="phalanx2">
    <inertial>
      <origin xyz="0.0165 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="5.65e-07" ixy="0" ixz="0" iyy="1.60625e-06" iyz="0" izz="1.68125e-06"/>
    </inertial>
    <visual name="phalanx2_visual_0">
      <origin xyz="0.0165 0 0" rpy="0 0 0"/>
      <geometry><box size="0.033 0.016 0.014"/></geometry>
      <material name="phalanx_skin"/>
    </visual>
    <visual name="phalanx2_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.008" length="0.018"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="phalanx2_collision_0">
      <origin xyz="0.0165 0 0" rpy="0 0 0"/>
      <geometry><box size="0.039 0.022 0.02"/></geometry>
    </collision>
    <collision name="phalanx2_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.024"/></geometry>
    </collision>
  </link>

  <joint name="finger_joint3" type="revolute">
    <parent link="phalanx2"/>
    <child link="phalanx3"/>
    <origin xyz="0.033 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="1.57" effort="1" velocity="5"/>
  </joint>

  <link name="phalanx3">
    <inertial>
      <origin xyz="0.013 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.83333e-07" ixy="0" ixz="0" iyy="6.83333e-07" iyz="0" izz="7.26667e-07"/>
    </inertial>
    <visual name="phalanx3_visual_0">
      <origin xyz="0.013 0 0" rpy="0 0 0"/>
      <geometry><box size="0.026 0.014 0.012"/></geometry>
      <material name="phalanx_skin"/>
    </visual>
    <visual name="phalanx3_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.007" length="0.016"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="phalanx3_collision_0">
      <origin xyz="0.013 0 0" rpy="0 0 0"/>
      <geometry><box size="0.032 0.02 0.018"/></geometry>
    </collision>
    <collision name="phalanx3_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.022"/></geometry>
    </collision>
  </link>

  <joint name="fingertip_joint" type="fixed">
    <parent link="phalanx3"/>
    <child link="fingertip"/>
    <origin xyz="0.026 0 0" rpy="0 0 0"/>
  </joint>

  <link name="fingertip">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.002"/>
      <inertia ixx="3.92e-08" ixy="0" ixz="0" iyy="3.92e-08" iyz="0" izz="3.92e-08"/>
    </inertial>
    <visual name="fingertip_visual">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.007"/></geometry>
      <material name="fingertip_red"/>
    </visual>
    <collision name="fingertip_collision">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.01"/></geometry>
    </collision>
  </link>

</robot>
