<?xml version="1.0"?>
<!-- A spatial arm exercising every feature kanegen reads: full inertia
     tensors with rotated inertial frames, joint origins with rpy, axes
     along -z and off the basis vectors, a prismatic joint, fixed joints
     whose links are merged (mass included), damping, and two leaves. -->
<robot name="arm">
  <link name="base">
    <inertial><mass value="3"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <link name="l1">
    <inertial>
      <origin xyz="0.01 -0.02 0.15" rpy="0.1 0.2 0.3"/>
      <mass value="2.5"/>
      <inertia ixx="0.03" ixy="0.002" ixz="-0.001" iyy="0.025" iyz="0.0015" izz="0.012"/>
    </inertial>
  </link>
  <link name="l2">
    <inertial>
      <origin xyz="0.2 0.01 -0.01" rpy="-0.3 0.1 0.5"/>
      <mass value="1.8"/>
      <inertia ixx="0.004" ixy="-0.0005" ixz="0.0003" iyy="0.02" iyz="0.0002" izz="0.021"/>
    </inertial>
  </link>
  <link name="l2_motor">
    <inertial>
      <origin xyz="0.05 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <link name="l3">
    <inertial>
      <origin xyz="0 0.03 0.1" rpy="0.4 -0.2 0.1"/>
      <mass value="1.1"/>
      <inertia ixx="0.006" ixy="0.0004" ixz="0.0002" iyy="0.005" iyz="-0.0003" izz="0.002"/>
    </inertial>
  </link>
  <link name="slider">
    <inertial>
      <origin xyz="0.01 0 0.02"/>
      <mass value="0.6"/>
      <inertia ixx="0.001" ixy="0.0001" ixz="0" iyy="0.0012" iyz="0" izz="0.0008"/>
    </inertial>
  </link>
  <link name="tool"/>
  <link name="side">
    <inertial>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <origin xyz="0 0 0.1" rpy="0 0 0.2"/>
    <parent link="base"/>
    <child link="l1"/>
    <axis xyz="0 0 -1"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <joint name="j2" type="revolute">
    <origin xyz="0.02 0 0.3" rpy="1.5707963267948966 0 0"/>
    <parent link="l1"/>
    <child link="l2"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="j2_motor_mount" type="fixed">
    <origin xyz="0.1 0.02 0" rpy="0 0.3 0"/>
    <parent link="l2"/>
    <child link="l2_motor"/>
  </joint>
  <joint name="j3" type="continuous">
    <origin xyz="0.4 0 0" rpy="0.1 -0.2 0.3"/>
    <parent link="l2"/>
    <child link="l3"/>
    <axis xyz="0.48 0.6 0.64"/>
  </joint>
  <joint name="j4" type="prismatic">
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <parent link="l3"/>
    <child link="slider"/>
    <axis xyz="0 1 1"/>
    <limit lower="0" upper="0.1" effort="50" velocity="1"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <origin xyz="0 0 0.05"/>
    <parent link="slider"/>
    <child link="tool"/>
  </joint>
  <joint name="side_mount" type="fixed">
    <origin xyz="0 0.1 0" rpy="0 0 1.5707963267948966"/>
    <parent link="l1"/>
    <child link="side"/>
  </joint>
</robot>
