<?xml version="1.0"?>
<robot name="hiab033_backlash">
  <link name="base"/>
  <link name="column">
    <inertial>
      <origin xyz="0.05 0.0 0.55" rpy="0 0 0"/>
      <mass value="180.0"/>
      <inertia ixx="12.0" ixy="0.0" ixz="0.0" iyy="12.0" iyz="0.0" izz="4.5"/>
    </inertial>
  </link>
  <link name="lift_boom">
    <inertial>
      <origin xyz="0.1418 0.1656 0.0" rpy="0 0 0"/>
      <mass value="307.3"/>
      <inertia ixx="5.892" ixy="5.476" ixz="0.0" iyy="28.67" iyz="0.0" izz="29.79"/>
    </inertial>
  </link>
  <link name="tilt_boom">
    <inertial>
      <origin xyz="0.5432 0.1054 0.0" rpy="0 0 0"/>
      <mass value="54.59"/>
      <inertia ixx="0.4807" ixy="0.5292" ixz="0.0" iyy="5.809" iyz="0.0" izz="5.973"/>
    </inertial>
  </link>
  <joint name="slew" type="revolute">
    <parent link="base"/>
    <child link="column"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.2" upper="3.2" effort="60000.0" velocity="0.5"/>
  </joint>
  <joint name="lift" type="revolute">
    <parent link="column"/>
    <child link="lift_boom"/>
    <origin xyz="0.25 0.0 1.3" rpy="1.5707963267948966 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="tilt" type="revolute">
    <parent link="lift_boom"/>
    <child link="tilt_boom"/>
    <origin xyz="1.95 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.0" upper="-0.45" effort="120000.0" velocity="0.6"/>
  </joint>
  <link name="gripper">
    <inertial>
      <origin xyz="0.32313749999999997 -0.2564125 0.0" rpy="0 0 0"/>
      <mass value="240.0"/>
      <inertia ixx="4.2169230625" ixy="0.2735116875" ixz="0.0" iyy="2.3448625625" iyz="0.0" izz="4.561785625"/>
    </inertial>
  </link>
  <joint name="gripper_mount" type="fixed">
    <parent link="tilt_boom"/>
    <child link="gripper"/>
    <origin xyz="1.2 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
</robot>
