<?xml version="1.0"?>
<!-- Written for dimsym's tests: a four-joint arm whose second and third joints turn about an
     axis tilted 10 degrees from y, and whose joint origins carry rpy triples of three non-zero
     angles, as CAD exports write them. -->
<robot name="rpy_arm">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.01 0.02 0.1"/><mass value="2.0"/><inertia ixx="0.02" ixy="0.001" ixz="0.002" iyy="0.03" iyz="0.003" izz="0.01"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 0.01 0.02"/><mass value="1.5"/><inertia ixx="0.01" ixy="0.001" ixz="0.001" iyy="0.02" iyz="0.002" izz="0.015"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.1 0.02 0.01"/><mass value="1.0"/><inertia ixx="0.005" ixy="0.0005" ixz="0.0004" iyy="0.006" iyz="0.0003" izz="0.004"/></inertial></link>
  <link name="l4"><inertial><origin xyz="0.05 0.01 0.02"/><mass value="0.5"/><inertia ixx="0.002" ixy="0.0001" ixz="0.0002" iyy="0.003" iyz="0.0001" izz="0.001"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.05 0.02 0.2" rpy="0.3 0.2 0.1"/><axis xyz="0 0.984808 0.173648"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.4 0.03 0.01" rpy="-0.2 0.1 0.25"/><axis xyz="0 0.984808 0.173648"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0.3 0.01 0.02" rpy="0.15 -0.1 0.2"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
</robot>
