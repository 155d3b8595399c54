<?xml version="1.0"?>
<!-- A planar double pendulum: point masses m1 = 2 kg, m2 = 1.5 kg at the
     ends of links of lengths l1 = 0.7 m, l2 = 0.5 m hanging along -z,
     both joints about y (relative angles); a massless tip link fixed at
     the end of the lower link. -->
<robot name="two_link">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 -0.7"/>
      <mass value="2"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <link name="lower">
    <inertial>
      <origin xyz="0 0 -0.5"/>
      <mass value="1.5"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="shoulder" type="continuous">
    <parent link="base"/>
    <child link="upper"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <origin xyz="0 0 -0.7"/>
    <parent link="upper"/>
    <child link="lower"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <link name="tip"/>
  <joint name="tip_mount" type="fixed">
    <origin xyz="0 0 -0.5"/>
    <parent link="lower"/>
    <child link="tip"/>
  </joint>
</robot>
