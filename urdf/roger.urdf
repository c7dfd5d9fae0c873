<?xml version="1.0"?>
<!--

  roger.urdf : Roger-the-Crab, homework 8 (section 3.8). Figure 3.16 ("The
  Anatomy of Roger-the-Crab") is MISSING from the text; the model follows
  the layout of Grupen's Roger simulator as described in the homework: a
  body with two eyes that pan on a known baseline (depth from vergence) and
  two planar 2-link arms, everything in the world x-y plane. Roger faces +x;
  left is +y. Dimensions are OUR choice.

  Eyes:
    * left_eye_pan at (0, +0.10, 0), right_eye_pan at (0, -0.10, 0) in
      base_link: baseline b = 0.20 m. Axes +z (positive pan = toward +y).
    * Eye links left_eye / right_eye: local +x is the gaze direction;
      at q = 0 both eyes look straight ahead (+x). Visual: a white eyeball
      sphere, a black pupil on +x, and a thin gaze-line cylinder along +x
      (0.4 m, visual only).
    * Limits [-pi/2, pi/2]: an eye cannot look behind the body, and the
      vergence triangulation needs gaze rays pointing forward.
      effort 1 N m, velocity 6 rad/s (nominal, fast saccades).
    * Vergence: a feature at angles phi_L, phi_R (gaze angles in base_link)
      lies at the intersection of the rays from (0, +-0.10).
  Arms:
    * left_shoulder at (0, +0.30, 0), right_shoulder at (0, -0.30, 0);
      upper arm 0.5 m, forearm 0.5 m, both along +x at q = 0; elbows
      left_elbow / right_elbow at x = 0.5 m on the upper arms; all axes +z.
    * Limits: shoulders [-pi, pi], elbows [-pi, pi]: the textbook arm is a
      full-circle planar 2R; revolute (not continuous) keeps a bounded
      configuration space; the two elbow-up/down IK branches both stay
      reachable. effort 50 N m, velocity 3 rad/s (nominal).
    * Hand (tip) links left_hand / right_hand at x = 0.5 m on the forearms.
  Body: a box (0.2 x 0.6 x 0.08 m) behind the y axis (front face at x = 0).
  Collision: each visual's box, cylinder or sphere again, 3 mm larger on
    every face (urdf/README.md, "Collision geometry"), except the gaze lines
    (drawn rays, not matter). The arms move inside the body's thickness, so
    arm / arm, arm / body and arm / eye pairs stay checked; roger.srdf
    disables the adjacent pairs and those that never come within 1 cm.
  Head: the eye joints hang from a link head, fixed to base_link by
    head_joint with the IDENTITY transform (so the eye positions above are
    also positions in base_link). Reason: urdfdom sorts sibling joints by
    name and Pinocchio numbers joints depth first, so with the eyes directly
    on base_link Pinocchio would order q as left_eye_pan, left_shoulder,
    left_elbow, right_eye_pan, ... ; the head subtree (head_joint sorts
    before left_shoulder) gives the joint order below in Pinocchio and in
    file order (yourdfpy) alike. The head is drawn as a thin bar above
    the eyes.
  Masses: body 5 kg, head 0.2 kg, upper arms 1.0 kg, forearms 0.8 kg,
  eyes 0.05 kg, hands 0.05 kg.

  Joint order (q): left_eye_pan, right_eye_pan, left_shoulder, left_elbow,
                   right_shoulder, right_elbow
  Named frames: base_link, head, left_eye, right_eye, left_upper_arm,
    left_forearm, left_hand (default end-effector), right_upper_arm,
    right_forearm, right_hand
-->
<robot name="roger">

  <!-- materials (rgba) -->
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="link_blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="link_orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="link_green"><color rgba="0.25 0.7 0.35 1"/></material>
  <material name="joint_black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="tool_red"><color rgba="0.9 0.15 0.15 1"/></material>
  <material name="eye_white"><color rgba="0.97 0.97 0.97 1"/></material>
  <material name="gaze_yellow"><color rgba="1 0.85 0.1 0.6"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="-0.1 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.152667" ixy="0" ixz="0" iyy="0.0193333" iyz="0" izz="0.166667"/>
    </inertial>
    <visual name="base_link_visual">
      <origin xyz="-0.1 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2 0.6 0.08"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision name="base_link_collision">
      <origin xyz="-0.1 0 0" rpy="0 0 0"/>
      <geometry><box size="0.206 0.606 0.086"/></geometry>
    </collision>
  </link>

  <joint name="head_joint" type="fixed">
    <parent link="base_link"/>
    <child link="head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="head">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.00150667" ixy="0" ixz="0" iyy="6.66667e-05" iyz="0" izz="0.00156"/>
    </inertial>
    <visual name="head_visual">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.06 0.3 0.02"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="head_collision">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.066 0.306 0.026"/></geometry>
    </collision>
  </link>

  <joint name="left_eye_pan" type="revolute">
    <parent link="head"/>
    <child link="left_eye"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1" velocity="6"/>
  </joint>

  <link name="left_eye">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="3.2e-05" ixy="0" ixz="0" iyy="3.2e-05" iyz="0" izz="3.2e-05"/>
    </inertial>
    <visual name="left_eye_visual_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="eye_white"/>
    </visual>
    <visual name="left_eye_visual_1">
      <origin xyz="0.035 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
      <material name="joint_black"/>
    </visual>
    <visual name="left_eye_visual_2">
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.003" length="0.4"/></geometry>
      <material name="gaze_yellow"/>
    </visual>
    <collision name="left_eye_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.043"/></geometry>
    </collision>
    <collision name="left_eye_collision_1">
      <origin xyz="0.035 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.015"/></geometry>
    </collision>
  </link>

  <joint name="right_eye_pan" type="revolute">
    <parent link="head"/>
    <child link="right_eye"/>
    <origin xyz="0 -0.1 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1" velocity="6"/>
  </joint>

  <link name="right_eye">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="3.2e-05" ixy="0" ixz="0" iyy="3.2e-05" iyz="0" izz="3.2e-05"/>
    </inertial>
    <visual name="right_eye_visual_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="eye_white"/>
    </visual>
    <visual name="right_eye_visual_1">
      <origin xyz="0.035 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.012"/></geometry>
      <material name="joint_black"/>
    </visual>
    <visual name="right_eye_visual_2">
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.003" length="0.4"/></geometry>
      <material name="gaze_yellow"/>
    </visual>
    <collision name="right_eye_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.043"/></geometry>
    </collision>
    <collision name="right_eye_collision_1">
      <origin xyz="0.035 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.015"/></geometry>
    </collision>
  </link>

  <joint name="left_shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="left_upper_arm"/>
    <origin xyz="0 0.3 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50" velocity="3"/>
  </joint>

  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.000341667" ixy="0" ixz="0" iyy="0.0209667" iyz="0" izz="0.0210417"/>
    </inertial>
    <visual name="left_upper_arm_visual_0">
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.05 0.04"/></geometry>
      <material name="link_blue"/>
    </visual>
    <visual name="left_upper_arm_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="left_upper_arm_collision_0">
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.506 0.056 0.046"/></geometry>
    </collision>
    <collision name="left_upper_arm_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.056"/></geometry>
    </collision>
  </link>

  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_forearm"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50" velocity="3"/>
  </joint>

  <link name="left_forearm">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000188333" ixy="0" ixz="0" iyy="0.0167483" iyz="0" izz="0.0167733"/>
    </inertial>
    <visual name="left_forearm_visual_0">
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.04 0.035"/></geometry>
      <material name="link_orange"/>
    </visual>
    <visual name="left_forearm_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="left_forearm_collision_0">
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.506 0.046 0.041"/></geometry>
    </collision>
    <collision name="left_forearm_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.056"/></geometry>
    </collision>
  </link>

  <joint name="left_hand_joint" type="fixed">
    <parent link="left_forearm"/>
    <child link="left_hand"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>

  <link name="left_hand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.8e-05" ixy="0" ixz="0" iyy="1.8e-05" iyz="0" izz="1.8e-05"/>
    </inertial>
    <visual name="left_hand_visual">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="tool_red"/>
    </visual>
    <collision name="left_hand_collision">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
    </collision>
  </link>

  <joint name="right_shoulder" type="revolute">
    <parent link="base_link"/>
    <child link="right_upper_arm"/>
    <origin xyz="0 -0.3 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50" velocity="3"/>
  </joint>

  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.000341667" ixy="0" ixz="0" iyy="0.0209667" iyz="0" izz="0.0210417"/>
    </inertial>
    <visual name="right_upper_arm_visual_0">
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.05 0.04"/></geometry>
      <material name="link_blue"/>
    </visual>
    <visual name="right_upper_arm_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="right_upper_arm_collision_0">
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.506 0.056 0.046"/></geometry>
    </collision>
    <collision name="right_upper_arm_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.056"/></geometry>
    </collision>
  </link>

  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_forearm"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="50" velocity="3"/>
  </joint>

  <link name="right_forearm">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000188333" ixy="0" ixz="0" iyy="0.0167483" iyz="0" izz="0.0167733"/>
    </inertial>
    <visual name="right_forearm_visual_0">
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.5 0.04 0.035"/></geometry>
      <material name="link_orange"/>
    </visual>
    <visual name="right_forearm_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.05"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="right_forearm_collision_0">
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <geometry><box size="0.506 0.046 0.041"/></geometry>
    </collision>
    <collision name="right_forearm_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.056"/></geometry>
    </collision>
  </link>

  <joint name="right_hand_joint" type="fixed">
    <parent link="right_forearm"/>
    <child link="right_hand"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
  </joint>

  <link name="right_hand">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.8e-05" ixy="0" ixz="0" iyy="1.8e-05" iyz="0" izz="1.8e-05"/>
    </inertial>
    <visual name="right_hand_visual">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="tool_red"/>
    </visual>
    <collision name="right_hand_collision">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.033"/></geometry>
    </collision>
  </link>

</robot>
