<?xml version="1.0"?>
<!--

  finger_on_arm.urdf : a planar arm carrying the Utah/MIT finger, for the
  postural Jacobian of section 3.6.3,
    dM/dtheta_arm = (dM/dx) fR_arm (dX/dtheta_arm),
  where the arm moves the finger base (frame palm) while the finger holds
  the fingertip fixed. Everything is planar in the world x-y plane.

  Arm (OUR design; the chapter gives no arm):
    * arm_joint1 at the base origin, arm link 1 of 0.30 m, arm_joint2,
      arm link 2 of 0.25 m, arm_joint3 (the wrist), then a palm link of
      0.08 m (arm_link3). All axes +z, links along +x at q = 0.
      The lengths give a finger-sized arm (reach 0.63 m to the finger base)
      so the arm and finger workspaces are comparable in the figures.
    * Arm limits [-pi, pi]; effort 20 N m, velocity 2 rad/s (nominal).
    * The link palm is the finger mount, fixed at x = 0.08 m on arm_link3
      (the end of the palm, same orientation). The finger frame of the
      postural Jacobian is palm; fR_arm is the rotation of palm.
  Finger: exactly as in utah_mit_finger.urdf:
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
      The arm is a layered planar chain like planar_3r (its links pass over
      one another and under the finger: User in finger_on_arm.srdf); the
      finger curls into its own palm (arm_link3, palm), and those pairs stay
      checked.

  Joint order (q): arm_joint1, arm_joint2, arm_joint3,
                   finger_joint1, finger_joint2, finger_joint3
  Named frames: base_link, arm_link1, arm_link2, arm_link3 (palm body),
    palm (finger base / mount), phalanx1, phalanx2, phalanx3,
    fingertip (default end-effector frame)
-->
<robot name="finger_on_arm">

  <!-- materials (rgba) -->
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="link_blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="link_orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="link_green"><color rgba="0.25 0.7 0.35 1"/></material>
  <material name="joint_black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="phalanx_skin"><color rgba="0.93 0.78 0.65 1"/></material>
  <material name="fingertip_red"><color rgba="0.9 0.15 0.15 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.00151667" ixy="0" ixz="0" iyy="0.00151667" iyz="0" izz="0.0025"/>
    </inertial>
    <visual name="base_link_visual">
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.04"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision name="base_link_collision">
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><cylinder radius="0.053" length="0.046"/></geometry>
    </collision>
  </link>

  <joint name="arm_joint1" type="revolute">
    <parent link="base_link"/>
    <child link="arm_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="20" velocity="2"/>
  </joint>

  <link name="arm_link1">
    <inertial>
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00011125" ixy="0" ixz="0" iyy="0.00453125" iyz="0" izz="0.00458"/>
    </inertial>
    <visual name="arm_link1_visual_0">
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.04 0.025"/></geometry>
      <material name="link_blue"/>
    </visual>
    <visual name="arm_link1_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.035"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="arm_link1_collision_0">
      <origin xyz="0.15 0 0" rpy="0 0 0"/>
      <geometry><box size="0.306 0.046 0.031"/></geometry>
    </collision>
    <collision name="arm_link1_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.028" length="0.041"/></geometry>
    </collision>
  </link>

  <joint name="arm_joint2" type="revolute">
    <parent link="arm_link1"/>
    <child link="arm_link2"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="20" velocity="2"/>
  </joint>

  <link name="arm_link2">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="7.12083e-05" ixy="0" ixz="0" iyy="0.00262433" iyz="0" izz="0.00265521"/>
    </inertial>
    <visual name="arm_link2_visual_0">
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.035 0.022"/></geometry>
      <material name="link_orange"/>
    </visual>
    <visual name="arm_link2_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.022" length="0.032"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="arm_link2_collision_0">
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.256 0.041 0.028"/></geometry>
    </collision>
    <collision name="arm_link2_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.038"/></geometry>
    </collision>
  </link>

  <joint name="arm_joint3" type="revolute">
    <parent link="arm_link2"/>
    <child link="arm_link3"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="20" velocity="2"/>
  </joint>

  <link name="arm_link3">
    <inertial>
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="8.5e-05" iyz="0" izz="0.000125"/>
    </inertial>
    <visual name="arm_link3_visual_0">
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.06 0.02"/></geometry>
      <material name="link_green"/>
    </visual>
    <visual name="arm_link3_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.03"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="arm_link3_collision_0">
      <origin xyz="0.04 0 0" rpy="0 0 0"/>
      <geometry><box size="0.086 0.066 0.026"/></geometry>
    </collision>
    <collision name="arm_link3_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.023" length="0.036"/></geometry>
    </collision>
  </link>

  <joint name="palm_joint" type="fixed">
    <parent link="arm_link3"/>
    <child link="palm"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>

  <link name="palm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.02"/>
      <inertia ixx="1.70833e-06" ixy="0" ixz="0" iyy="9.06667e-07" iyz="0" izz="1.28167e-06"/>
    </inertial>
    <visual name="palm_visual">
      <origin xyz="-0.006 0 0" rpy="0 0 0"/>
      <geometry><box size="0.012 0.025 0.02"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision name="palm_collision">
      <origin xyz="-0.006 0 0" rpy="0 0 0"/>
      <geometry><box size="0.018 0.031 0.026"/></geometry>
    </collision>
  </link>

  <joint name="finger_joint1" type="revolute">
    <parent link="palm"/>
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
