<?xml version="1.0"?>
<robot name="chain_24">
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
  <link name="link_07">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_08">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_09">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_10">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_11">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_12">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_13">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_14">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_15">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_16">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_17">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_18">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_19">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_20">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_21">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_22">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_23">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="0.1" ixy="0.0" ixz="0.0" iyy="0.5" iyz="0.0" izz="0.5"/>
    </inertial>
  </link>
  <link name="link_24">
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
  <joint name="joint_07" type="revolute">
    <parent link="link_06"/>
    <child link="link_07"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_08" type="revolute">
    <parent link="link_07"/>
    <child link="link_08"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_09" type="revolute">
    <parent link="link_08"/>
    <child link="link_09"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_10" type="revolute">
    <parent link="link_09"/>
    <child link="link_10"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_11" type="revolute">
    <parent link="link_10"/>
    <child link="link_11"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_12" type="revolute">
    <parent link="link_11"/>
    <child link="link_12"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_13" type="revolute">
    <parent link="link_12"/>
    <child link="link_13"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_14" type="revolute">
    <parent link="link_13"/>
    <child link="link_14"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_15" type="revolute">
    <parent link="link_14"/>
    <child link="link_15"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_16" type="revolute">
    <parent link="link_15"/>
    <child link="link_16"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_17" type="revolute">
    <parent link="link_16"/>
    <child link="link_17"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_18" type="revolute">
    <parent link="link_17"/>
    <child link="link_18"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_19" type="revolute">
    <parent link="link_18"/>
    <child link="link_19"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_20" type="revolute">
    <parent link="link_19"/>
    <child link="link_20"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_21" type="revolute">
    <parent link="link_20"/>
    <child link="link_21"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_22" type="revolute">
    <parent link="link_21"/>
    <child link="link_22"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_23" type="revolute">
    <parent link="link_22"/>
    <child link="link_23"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
  <joint name="joint_24" type="revolute">
    <parent link="link_23"/>
    <child link="link_24"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-0.5" upper="1.05" effort="200000.0" velocity="0.6"/>
  </joint>
</robot>
