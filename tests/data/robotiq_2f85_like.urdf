<?xml version="1.0"?>
<!-- A two-finger parallel gripper with the joint structure of the Robotiq 2F-85 description:
     one actuated joint (finger_joint) and five mimic joints that close the four-bar linkages as
     a tree. Geometry is simplified to boxes; kinematic dimensions follow the 2F-85 closely
     enough for kinematics tests (finger travel about 0.8 rad). -->
<robot name="robotiq_2f85_like">
  <link name="robotiq_base_link">
    <visual><geometry><box size="0.08 0.08 0.06"/></geometry></visual>
  </link>
  <link name="left_outer_knuckle"><visual><geometry><box size="0.01 0.02 0.03"/></geometry></visual></link>
  <link name="left_outer_finger"><visual><geometry><box size="0.01 0.02 0.04"/></geometry></visual></link>
  <link name="left_inner_knuckle"><visual><geometry><box size="0.01 0.02 0.05"/></geometry></visual></link>
  <link name="left_inner_finger"><visual><geometry><box size="0.01 0.02 0.04"/></geometry></visual></link>
  <link name="right_outer_knuckle"><visual><geometry><box size="0.01 0.02 0.03"/></geometry></visual></link>
  <link name="right_outer_finger"><visual><geometry><box size="0.01 0.02 0.04"/></geometry></visual></link>
  <link name="right_inner_knuckle"><visual><geometry><box size="0.01 0.02 0.05"/></geometry></visual></link>
  <link name="right_inner_finger"><visual><geometry><box size="0.01 0.02 0.04"/></geometry></visual></link>
  <link name="left_fingertip"/>
  <link name="right_fingertip"/>

  <joint name="finger_joint" type="revolute">
    <parent link="robotiq_base_link"/><child link="left_outer_knuckle"/>
    <origin xyz="0 -0.0306 0.0549" rpy="0 0 3.14159265359"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8" effort="1000" velocity="2.0"/>
  </joint>
  <joint name="left_outer_finger_joint" type="fixed">
    <parent link="left_outer_knuckle"/><child link="left_outer_finger"/>
    <origin xyz="0 0.0315 -0.0041" rpy="0 0 0"/>
  </joint>
  <joint name="left_inner_knuckle_joint" type="revolute">
    <parent link="robotiq_base_link"/><child link="left_inner_knuckle"/>
    <origin xyz="0 -0.0127 0.0614" rpy="0 0 3.14159265359"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8757" effort="1000" velocity="2.0"/>
    <mimic joint="finger_joint" multiplier="1" offset="0"/>
  </joint>
  <joint name="left_inner_finger_joint" type="revolute">
    <parent link="left_outer_finger"/><child link="left_inner_finger"/>
    <origin xyz="0 0.0061 0.0471" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8757" upper="0" effort="1000" velocity="2.0"/>
    <mimic joint="finger_joint" multiplier="-1" offset="0"/>
  </joint>
  <joint name="right_outer_knuckle_joint" type="revolute">
    <parent link="robotiq_base_link"/><child link="right_outer_knuckle"/>
    <origin xyz="0 0.0306 0.0549" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.81" effort="1000" velocity="2.0"/>
    <mimic joint="finger_joint" multiplier="1" offset="0"/>
  </joint>
  <joint name="right_outer_finger_joint" type="fixed">
    <parent link="right_outer_knuckle"/><child link="right_outer_finger"/>
    <origin xyz="0 0.0315 -0.0041" rpy="0 0 0"/>
  </joint>
  <joint name="right_inner_knuckle_joint" type="revolute">
    <parent link="robotiq_base_link"/><child link="right_inner_knuckle"/>
    <origin xyz="0 0.0127 0.0614" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.8757" effort="1000" velocity="2.0"/>
    <mimic joint="finger_joint" multiplier="1" offset="0"/>
  </joint>
  <joint name="right_inner_finger_joint" type="revolute">
    <parent link="right_outer_finger"/><child link="right_inner_finger"/>
    <origin xyz="0 0.0061 0.0471" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8757" upper="0" effort="1000" velocity="2.0"/>
    <mimic joint="finger_joint" multiplier="-1" offset="0"/>
  </joint>
  <joint name="left_fingertip_joint" type="fixed">
    <parent link="left_inner_finger"/><child link="left_fingertip"/>
    <origin xyz="0 -0.018 0.035" rpy="0 0 0"/>
  </joint>
  <joint name="right_fingertip_joint" type="fixed">
    <parent link="right_inner_finger"/><child link="right_fingertip"/>
    <origin xyz="0 -0.018 0.035" rpy="0 0 0"/>
  </joint>
</robot>
