<?xml version="1.0"?>
<!-- A 6R arm with a spherical wrist (axes 4, 5, 6 meet at one point) and parallel shoulder and
     elbow axes, proportioned like a small industrial arm: Pieper's class (section 3.5), which
     subproblem decomposition solves in closed form. Used by tests/ik/test_subproblem.py. -->
<robot name="spherical_wrist_6r">
  <link name="base_link"/>
  <link name="link1"/><link name="link2"/><link name="link3"/>
  <link name="link4"/><link name="link5"/><link name="link6"/><link name="tool"/>
  <joint name="joint1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 0 1"/><limit lower="-2.96" upper="2.96" effort="1" velocity="1"/></joint>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/>
    <origin xyz="0.025 0 0"/><axis xyz="0 1 0"/><limit lower="-2.0" upper="1.5" effort="1" velocity="1"/></joint>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/>
    <origin xyz="0 0 0.455"/><axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <joint name="joint4" type="revolute"><parent link="link3"/><child link="link4"/>
    <origin xyz="0.42 0 0.035"/><axis xyz="1 0 0"/><limit lower="-3.14159" upper="3.14159" effort="1" velocity="1"/></joint>
  <joint name="joint5" type="revolute"><parent link="link4"/><child link="link5"/>
    <origin xyz="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.1" upper="2.1" effort="1" velocity="1"/></joint>
  <joint name="joint6" type="revolute"><parent link="link5"/><child link="link6"/>
    <origin xyz="0 0 0"/><axis xyz="1 0 0"/><limit lower="-6.28" upper="6.28" effort="1" velocity="1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="link6"/><child link="tool"/>
    <origin xyz="0.08 0 0" rpy="0 1.5708 0"/></joint>
</robot>
