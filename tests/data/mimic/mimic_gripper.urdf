<?xml version="1.0"?>
<!-- A gripper written for tests/test_mimic.py: a drive on a palm that turns about y, then x, and
     fingers that follow the drive through <mimic> multipliers -0.5 (a parallel gripper:
     finger, two parallel links and a tip that turns back to stay parallel to the palm) and
     1.3 (a finger of its own). -->
<robot name="mimic_gripper">
  <link name="base"/>
  <link name="forearm"><inertial><origin xyz="0.05 0.01 0.02"/><mass value="1.5"/><inertia ixx="0.005" ixy="0.0002" ixz="0.0003" iyy="0.006" iyz="0.0001" izz="0.004"/></inertial></link>
  <link name="palm"><inertial><origin xyz="0.02 0.01 0.05"/><mass value="1.2"/><inertia ixx="0.004" ixy="0.0002" ixz="0.0003" iyy="0.005" iyz="0.0001" izz="0.003"/></inertial></link>
  <link name="drive"><inertial><origin xyz="0.004 0.002 0.01"/><mass value="0.3"/><inertia ixx="0.0001" ixy="0.00001" ixz="0.00001" iyy="0.00012" iyz="0.00001" izz="0.00015"/></inertial></link>
  <link name="l_finger"><inertial><origin xyz="0.03 0.004 0.002"/><mass value="0.2"/><inertia ixx="0.0002" ixy="0.00001" ixz="0.00002" iyy="0.0003" iyz="0.00001" izz="0.00025"/></inertial></link>
  <link name="l_parallel"><inertial><origin xyz="0.028 0.005 0.001"/><mass value="0.15"/><inertia ixx="0.00018" ixy="0.00002" ixz="0.00001" iyy="0.00028" iyz="0.00002" izz="0.00022"/></inertial></link>
  <link name="r_parallel"><inertial><origin xyz="0.027 -0.006 0.001"/><mass value="0.16"/><inertia ixx="0.00017" ixy="0.00002" ixz="0.00001" iyy="0.00027" iyz="0.00002" izz="0.00021"/></inertial></link>
  <link name="l_tip"><inertial><origin xyz="0.012 0.003 0.001"/><mass value="0.05"/><inertia ixx="0.00002" ixy="0.000001" ixz="0.000002" iyy="0.00003" iyz="0.000001" izz="0.000025"/></inertial></link>
  <link name="r_finger"><inertial><origin xyz="0.03 -0.004 0.002"/><mass value="0.21"/><inertia ixx="0.0002" ixy="0.00001" ixz="0.00002" iyy="0.0003" iyz="0.00001" izz="0.00026"/></inertial></link>
  <joint name="wrist_flex" type="revolute"><parent link="base"/><child link="forearm"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="wrist_roll" type="revolute"><parent link="forearm"/><child link="palm"/><origin xyz="0.1 0 0"/><axis xyz="1 0 0"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="drive" type="revolute"><parent link="palm"/><child link="drive"/><origin xyz="0.03 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/></joint>
  <joint name="l_finger" type="revolute"><parent link="palm"/><child link="l_finger"/><origin xyz="0.08 0.02 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/><mimic joint="drive" multiplier="-0.5" offset="0"/></joint>
  <joint name="l_parallel" type="revolute"><parent link="palm"/><child link="l_parallel"/><origin xyz="0.06 0.035 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/><mimic joint="drive" multiplier="-0.5" offset="0"/></joint>
  <joint name="r_parallel" type="revolute"><parent link="palm"/><child link="r_parallel"/><origin xyz="0.055 -0.03 0"/><axis xyz="0 0 -1"/><limit lower="-1" upper="1" effort="10" velocity="2"/><mimic joint="drive" multiplier="0.5" offset="0"/></joint>
  <joint name="l_tip" type="revolute"><parent link="l_finger"/><child link="l_tip"/><origin xyz="0.09 0.005 0"/><axis xyz="0 0 -1"/><limit lower="-1" upper="1" effort="10" velocity="2"/><mimic joint="drive" multiplier="-0.5" offset="0"/></joint>
  <joint name="r_finger" type="revolute"><parent link="palm"/><child link="r_finger"/><origin xyz="0.08 -0.02 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/><mimic joint="drive" multiplier="1.3" offset="0"/></joint>
</robot>
