<?xml version="1.0"?>
<robot name="hsea_1dof">
  <link name="base"/>
  <link name="load">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
      <mass value="200.0"/>
      <inertia ixx="3.0" ixy="0.0" ixz="0.0" iyy="4.17" iyz="0.0" izz="4.17"/>
    </inertial>
  </link>
  <joint name="load" type="prismatic">
    <parent link="base"/>
    <child link="load"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="0.0" upper="0.38" effort="20000.0" velocity="0.5"/>
  </joint>
</robot>
