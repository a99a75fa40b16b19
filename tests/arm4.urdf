<?xml version="1.0"?>
<!-- The 4-DOF anthropomorphic arm of the fleets (SPEC §2), links l1..l4 =
     0.10, 0.35, 0.30, 0.10 m, fixed at its mount point (platform pose 0, height 0):
     q1 yaw about the vertical; q2, q3, q4 pitch measured from the horizontal, each
     relative to the previous link (positive raises the end-effector: axis −y).
     The frame "ee" is the end-effector h of SPEC §2. Used by the Pinocchio
     comparison of issue 6 (bench/python/compare.py, bench/cpp/pin_fk.cpp,
     tests/test_pinocchio_arm.py). -->
<robot name="comanip_arm4">
  <link name="base"/>
  <link name="link1"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="link2"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="link3"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="link4"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="ee"/>
  <joint name="q1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" effort="10" velocity="3"/>
  </joint>
  <joint name="q2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="10" velocity="3"/>
  </joint>
  <joint name="q3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="10" velocity="3"/>
  </joint>
  <joint name="q4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.30 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-3.1416" upper="3.1416" effort="10" velocity="3"/>
  </joint>
  <joint name="ee_fixed" type="fixed">
    <parent link="link4"/><child link="ee"/>
    <origin xyz="0.10 0 0" rpy="0 0 0"/>
  </joint>
</robot>
