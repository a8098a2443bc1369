<?xml version="1.0"?>
<robot name="chain_06">
  <link name="base"/>
  <link name="link_01">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_02">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_03">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_04">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_05">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_06">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <joint name="joint_01" type="revolute">
    <parent link="base"/>
    <child link="link_01"/>
    <origin xyz="0.0 0.0 0.5" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_02" type="revolute">
    <parent link="link_01"/>
    <child link="link_02"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_03" type="revolute">
    <parent link="link_02"/>
    <child link="link_03"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_04" type="revolute">
    <parent link="link_03"/>
    <child link="link_04"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_05" type="revolute">
    <parent link="link_04"/>
    <child link="link_05"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_06" type="revolute">
    <parent link="link_05"/>
    <child link="link_06"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
</robot>
