<?xml version="1.0"?>
<!--

  rhino_xr.urdf : the Rhino XR-3 five degree-of-freedom educational arm with
  servoed gripper, homework 9 (section 3.8, "Rhino Interface").
  Geometry from hardware/PROTOCOL.md, section "Geometry of the
  XR-3 (Denavit-Hartenberg, standard convention)":

    joint           theta   d [m]    a [m]    alpha
    1 waist         th1     0.2604   0        -pi/2
    2 shoulder      th2     0        0.2286    0
    3 elbow         th3     0        0.2286    0
    4 wrist pitch   th4     0        0.0095   -pi/2
    5 wrist roll    th5     0.1683   0         0
    (10.25 in, 9 in, 9 in, 0.375 in, 6.63 in)

  Standard DH: T_i = Rz(th_i) Tz(d_i) Tx(a_i) Rx(alpha_i), and
  0T5 = T1 T2 T3 T4 T5. Encoding (each URDF joint origin holds the constant
  part Tz(d) Tx(a) Rx(alpha) of the PREVIOUS row, the joint axis is the
  DH z axis):
    waist        base_link -> waist_link  xyz 0 0 0        rpy 0 0 0      axis z
    shoulder     waist_link -> upper_arm  xyz 0 0 0.2604   rpy -pi/2 0 0  axis z
    elbow        upper_arm -> forearm     xyz 0.2286 0 0   rpy 0 0 0      axis z
    wrist_pitch  forearm -> wrist_link    xyz 0.2286 0 0   rpy 0 0 0      axis z
    wrist_roll   wrist_link -> hand_link  xyz 0.0095 0 0   rpy -pi/2 0 0  axis z
    tool (fixed) hand_link -> tool        xyz 0 0 0.1683   rpy 0 0 0
  so link frame waist_link..hand_link = DH frame 0..4 rotated by its joint
  angle, and tool = DH frame 5 exactly (z5 = approach axis; the tool point is
  at the end of d5, PROTOCOL.md). Joint zero = DH zero (theta_i = 0).

  Zero posture (q = 0): upper arm and forearm horizontal along +x, the hand
  pointing straight DOWN; tool at (0.4667, 0, 0.0921) with tool z = -z0.

  Sign of the shoulder: z1 = +y0 at waist = 0, so a POSITIVE shoulder angle
  rotates the upper arm from +x toward -z, i.e. +shoulder LOWERS the upper
  arm and -shoulder RAISES it (same for elbow and wrist_pitch, whose axes
  are parallel to the shoulder's).

  Joint ranges (PROTOCOL.md: "Joint ranges are not published: choose
  conservative ranges"). OUR choice, to be mirrored in the calibration file:
    waist        [-2.97, 2.97]  (+-170 deg: a margin short of a full turn, the
                                 real stops being unknown)
    shoulder     [-2.36, 0.79]  (raise up to 135 deg above horizontal, lower
                                 up to 45 deg below; negative = up, see above)
    elbow        [-2.36, 2.36]  (+-135 deg: stops well short of folding the
                                 forearm back onto the upper arm)
    wrist_pitch  [-2.36, 2.36]  (+-135 deg, same reasoning)
    wrist_roll   [-pi, pi]      (half a turn either way from home; the real
                                 roll travel is unknown, so revolute with a
                                 bounded range rather than continuous)
  effort / velocity are nominal placeholders (not in PROTOCOL.md):
  waist 20, shoulder 30, elbow 20, wrist_pitch 10, wrist_roll 5 N m;
  0.5 rad/s for waist..wrist_pitch, 1.0 rad/s for wrist_roll.

  Gripper (motor A): one PRISMATIC joint gripper on hand_link, moving the
  jaw link gripper_jaw along the hand's local +y, range 0.0 (closed, jaws
  touching) .. 0.03 m (open). PROTOCOL.md gives motor A about 70 to 80 counts
  of travel; we map that full travel linearly onto 0 .. 0.03 m (about
  0.4 mm per count; the exact scale belongs in the calibration file). A
  fixed jaw is drawn on hand_link. The gripper joint does not affect the
  tool frame (tool is a child of hand_link, not of gripper_jaw).
  effort 20 N, velocity 0.02 m/s (nominal).

  Visuals: grey base plate, waist column cylinder, shoulder housing, boxes
  along the upper arm and forearm, joint hubs on the pitch axes, a wrist
  roll cylinder along the approach axis, palm box and two jaws.
  Collision: each visual's box, cylinder or sphere again, 3 mm larger on
  every face (urdf/README.md, "Collision geometry"), except the base plate,
  whose box keeps its bottom face on the table top (0.306 x 0.256 x 0.043 m,
  z 0 .. 0.043) so that a table plane at z = 0 touches only base_link.
  rhino_xr.srdf disables the adjacent pairs, three that never come within
  1 cm, and forearm / hand_link (in contact at the wrist as drawn; the SRDF
  says why).
  Masses (plausible, total about 6.6 kg): base 3.0, waist_link 1.5,
  upper_arm 0.8, forearm 0.6, wrist_link 0.2, hand_link 0.35,
  gripper_jaw 0.05, tool 0.01 kg.

  Joint order (q): waist, shoulder, elbow, wrist_pitch, wrist_roll, gripper
  Named frames: base_link, waist_link, upper_arm, forearm, wrist_link,
    hand_link, gripper_jaw, tool (default end-effector = DH frame 5)
-->
<robot name="rhino_xr">

  <!-- materials (rgba) -->
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="link_blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="link_orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <material name="link_green"><color rgba="0.25 0.7 0.35 1"/></material>
  <material name="joint_black"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="tool_red"><color rgba="0.9 0.15 0.15 1"/></material>
  <material name="rhino_yellow"><color rgba="0.95 0.8 0.2 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="3"/>
      <inertia ixx="0.016025" ixy="0" ixz="0" iyy="0.0229" iyz="0" izz="0.038125"/>
    </inertial>
    <visual name="base_link_visual">
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.3 0.25 0.04"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision name="base_link_collision">
      <origin xyz="0 0 0.0215" rpy="0 0 0"/>
      <geometry><box size="0.306 0.256 0.043"/></geometry>
    </collision>
  </link>

  <joint name="waist" type="revolute">
    <parent link="base_link"/>
    <child link="waist_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.97" upper="2.97" effort="20" velocity="0.5"/>
  </joint>

  <link name="waist_link">
    <inertial>
      <origin xyz="0 0 0.1352" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00588152" ixy="0" ixz="0" iyy="0.00588152" iyz="0" izz="0.0027"/>
    </inertial>
    <visual name="waist_link_visual_0">
      <origin xyz="0 0 0.1352" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1904"/></geometry>
      <material name="rhino_yellow"/>
    </visual>
    <visual name="waist_link_visual_1">
      <origin xyz="0 0 0.2604" rpy="0 0 0"/>
      <geometry><box size="0.08 0.12 0.06"/></geometry>
      <material name="rhino_yellow"/>
    </visual>
    <collision name="waist_link_collision_0">
      <origin xyz="0 0 0.1352" rpy="0 0 0"/>
      <geometry><cylinder radius="0.063" length="0.1964"/></geometry>
    </collision>
    <collision name="waist_link_collision_1">
      <origin xyz="0 0 0.2604" rpy="0 0 0"/>
      <geometry><box size="0.086 0.126 0.066"/></geometry>
    </collision>
  </link>

  <joint name="shoulder" type="revolute">
    <parent link="waist_link"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.2604" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.36" upper="0.79" effort="30" velocity="0.5"/>
  </joint>

  <link name="upper_arm">
    <inertial>
      <origin xyz="0.1143 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.000493333" ixy="0" ixz="0" iyy="0.00381053" iyz="0" izz="0.00365053"/>
    </inertial>
    <visual name="upper_arm_visual_0">
      <origin xyz="0.1143 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2286 0.05 0.07"/></geometry>
      <material name="link_blue"/>
    </visual>
    <visual name="upper_arm_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.14"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="upper_arm_collision_0">
      <origin xyz="0.1143 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2346 0.056 0.076"/></geometry>
    </collision>
    <collision name="upper_arm_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.038" length="0.146"/></geometry>
    </collision>
  </link>

  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.2286 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.36" upper="2.36" effort="20" velocity="0.5"/>
  </joint>

  <link name="forearm">
    <inertial>
      <origin xyz="0.1143 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00026" ixy="0" ixz="0" iyy="0.0027929" iyz="0" izz="0.0026929"/>
    </inertial>
    <visual name="forearm_visual_0">
      <origin xyz="0.1143 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2286 0.04 0.06"/></geometry>
      <material name="link_orange"/>
    </visual>
    <visual name="forearm_visual_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.1"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="forearm_collision_0">
      <origin xyz="0.1143 0 0" rpy="0 0 0"/>
      <geometry><box size="0.2346 0.046 0.066"/></geometry>
    </collision>
    <collision name="forearm_collision_1">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.033" length="0.106"/></geometry>
    </collision>
  </link>

  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_link"/>
    <origin xyz="0.2286 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.36" upper="2.36" effort="10" velocity="0.5"/>
  </joint>

  <link name="wrist_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.000137917" ixy="0" ixz="0" iyy="0.000137917" iyz="0" izz="6.25e-05"/>
    </inertial>
    <visual name="wrist_link_visual">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.08"/></geometry>
      <material name="joint_black"/>
    </visual>
    <collision name="wrist_link_collision">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.028" length="0.086"/></geometry>
    </collision>
  </link>

  <joint name="wrist_roll" type="revolute">
    <parent link="wrist_link"/>
    <child link="hand_link"/>
    <origin xyz="0.0095 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="5" velocity="1"/>
  </joint>

  <link name="hand_link">
    <inertial>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.000650417" ixy="0" ixz="0" iyy="0.000650417" iyz="0" izz="0.0001575"/>
    </inertial>
    <visual name="hand_link_visual_0">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.022" length="0.1"/></geometry>
      <material name="link_green"/>
    </visual>
    <visual name="hand_link_visual_1">
      <origin xyz="0 0 0.115" rpy="0 0 0"/>
      <geometry><box size="0.03 0.07 0.03"/></geometry>
      <material name="link_green"/>
    </visual>
    <visual name="hand_link_visual_2">
      <origin xyz="0 -0.003 0.1495" rpy="0 0 0"/>
      <geometry><box size="0.02 0.006 0.039"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision name="hand_link_collision_0">
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.106"/></geometry>
    </collision>
    <collision name="hand_link_collision_1">
      <origin xyz="0 0 0.115" rpy="0 0 0"/>
      <geometry><box size="0.036 0.076 0.036"/></geometry>
    </collision>
    <collision name="hand_link_collision_2">
      <origin xyz="0 -0.003 0.1495" rpy="0 0 0"/>
      <geometry><box size="0.026 0.012 0.045"/></geometry>
    </collision>
  </link>

  <joint name="gripper" type="prismatic">
    <parent link="hand_link"/>
    <child link="gripper_jaw"/>
    <origin xyz="0 0 0.1495" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.03" effort="20" velocity="0.02"/>
  </joint>

  <link name="gripper_jaw">
    <inertial>
      <origin xyz="0 0.003 0" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="6.4875e-06" ixy="0" ixz="0" iyy="8.00417e-06" iyz="0" izz="1.81667e-06"/>
    </inertial>
    <visual name="gripper_jaw_visual">
      <origin xyz="0 0.003 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.006 0.039"/></geometry>
      <material name="tool_red"/>
    </visual>
    <collision name="gripper_jaw_collision">
      <origin xyz="0 0.003 0" rpy="0 0 0"/>
      <geometry><box size="0.026 0.012 0.045"/></geometry>
    </collision>
  </link>

  <joint name="tool_joint" type="fixed">
    <parent link="hand_link"/>
    <child link="tool"/>
    <origin xyz="0 0 0.1683" rpy="0 0 0"/>
  </joint>

  <link name="tool">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="2.56e-07" ixy="0" ixz="0" iyy="2.56e-07" iyz="0" izz="2.56e-07"/>
    </inertial>
    <visual name="tool_visual">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.008"/></geometry>
      <material name="tool_red"/>
    </visual>
    <collision name="tool_collision">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.011"/></geometry>
    </collision>
  </link>

</robot>
