<?xml version="1.0"?>
<!-- Written by hand for tests/test_urdf_import.py, not by vdc-compose: fixed joints at the
     root, in the middle and at the tip, inertial frames with a rotation, a continuous, a
     prismatic and an unaligned revolute joint, a non-unit axis. -->
<robot name="hand_written_arm">
  <link name="world"/>
  <link name="pedestal">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>
    </inertial>
  </link>
  <joint name="pedestal_mount" type="fixed">
    <parent link="world"/>
    <child link="pedestal"/>
    <origin xyz="0.1 -0.2 0.05" rpy="0 0 0.3"/>
  </joint>
  <link name="turret">
    <inertial>
      <origin xyz="0.02 0.01 0.15" rpy="0.1 -0.2 0.3"/>
      <mass value="12.5"/>
      <inertia ixx="0.31" ixy="0.01" ixz="-0.02" iyy="0.27" iyz="0.015" izz="0.12"/>
    </inertial>
  </link>
  <joint name="turn" type="continuous">
    <parent link="pedestal"/>
    <child link="turret"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" velocity="2.0"/>
  </joint>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.35 0 0.02" rpy="0 0.05 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0.001" iyy="0.4" iyz="0" izz="0.41"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0.05 0 0.3" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 2"/>
    <limit lower="-1.2" upper="1.6" effort="250" velocity="1.5"/>
  </joint>
  <link name="elbow_housing">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <joint name="elbow_housing_weld" type="fixed">
    <parent link="upper_arm"/>
    <child link="elbow_housing"/>
    <origin xyz="0.7 0.01 0" rpy="0 0 -0.4"/>
  </joint>
  <link name="forearm">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="4.2"/>
      <inertia ixx="0.006" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.09"/>
    </inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="elbow_housing"/>
    <child link="forearm"/>
    <origin xyz="0.02 0 0" rpy="0 0 0.4"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2.0" upper="2.0" effort="120" velocity="2.0"/>
  </joint>
  <link name="slide">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0.3 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/>
    </inertial>
  </link>
  <joint name="extend" type="prismatic">
    <parent link="forearm"/>
    <child link="slide"/>
    <origin xyz="0.5 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.3" effort="500" velocity="0.2"/>
  </joint>
  <link name="gripper">
    <inertial>
      <origin xyz="0.04 0 0.01" rpy="0 0.7 0"/>
      <mass value="0.9"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0009"/>
    </inertial>
  </link>
  <joint name="gripper_mount" type="fixed">
    <parent link="slide"/>
    <child link="gripper"/>
    <origin xyz="0.12 0 0" rpy="0 -0.2 0.1"/>
  </joint>
</robot>
