<?xml version="1.0"?>
<!-- StarlETH-like 18-DOF quadruped of the paper, Table I. Inertias assumed:
     body = uniform solid box 0.5 x 0.37 x 0.1 m; thigh and shank = uniform solid
     cylinders of radius 0.02 m and 0.015 m along the link; hip and foot links massless.
     Joint effort limits = the paper's +-30 N m. -->
<robot name="starleth18">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="0.489666667" ixy="0" ixz="0" iyy="0.866666667" iyz="0" izz="1.28966667"/>
    </inertial>
    <visual><geometry><box size="0.5 0.37 0.1"/></geometry></visual>
  </link>
  <joint name="LF_HAA" type="revolute">
    <parent link="base"/><child link="LF_HIP"/>
    <origin xyz="0.25 0.185 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="30" velocity="20"/>
  </joint>
  <link name="LF_HIP"/>
  <joint name="LF_HFE" type="revolute">
    <parent link="LF_HIP"/><child link="LF_THIGH"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="30" velocity="20"/>
  </joint>
  <link name="LF_THIGH">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.00686666667" ixy="0" ixz="0" iyy="0.00686666667" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="LF_KFE" type="revolute">
    <parent link="LF_THIGH"/><child link="LF_SHANK"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="20"/>
  </joint>
  <link name="LF_SHANK">
    <inertial>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00204479167" ixy="0" ixz="0" iyy="0.00204479167" iyz="0" izz="5.625e-05"/>
    </inertial>
  </link>
  <joint name="LF_FOOT_JOINT" type="fixed">
    <parent link="LF_SHANK"/><child link="LF_FOOT"/>
    <origin xyz="0 0 -0.22" rpy="0 0 0"/>
  </joint>
  <link name="LF_FOOT"/>
  <joint name="LH_HAA" type="revolute">
    <parent link="base"/><child link="LH_HIP"/>
    <origin xyz="-0.25 0.185 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="30" velocity="20"/>
  </joint>
  <link name="LH_HIP"/>
  <joint name="LH_HFE" type="revolute">
    <parent link="LH_HIP"/><child link="LH_THIGH"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="30" velocity="20"/>
  </joint>
  <link name="LH_THIGH">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.00686666667" ixy="0" ixz="0" iyy="0.00686666667" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="LH_KFE" type="revolute">
    <parent link="LH_THIGH"/><child link="LH_SHANK"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="20"/>
  </joint>
  <link name="LH_SHANK">
    <inertial>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00204479167" ixy="0" ixz="0" iyy="0.00204479167" iyz="0" izz="5.625e-05"/>
    </inertial>
  </link>
  <joint name="LH_FOOT_JOINT" type="fixed">
    <parent link="LH_SHANK"/><child link="LH_FOOT"/>
    <origin xyz="0 0 -0.22" rpy="0 0 0"/>
  </joint>
  <link name="LH_FOOT"/>
  <joint name="RH_HAA" type="revolute">
    <parent link="base"/><child link="RH_HIP"/>
    <origin xyz="-0.25 -0.185 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="30" velocity="20"/>
  </joint>
  <link name="RH_HIP"/>
  <joint name="RH_HFE" type="revolute">
    <parent link="RH_HIP"/><child link="RH_THIGH"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="30" velocity="20"/>
  </joint>
  <link name="RH_THIGH">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.00686666667" ixy="0" ixz="0" iyy="0.00686666667" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="RH_KFE" type="revolute">
    <parent link="RH_THIGH"/><child link="RH_SHANK"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="20"/>
  </joint>
  <link name="RH_SHANK">
    <inertial>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00204479167" ixy="0" ixz="0" iyy="0.00204479167" iyz="0" izz="5.625e-05"/>
    </inertial>
  </link>
  <joint name="RH_FOOT_JOINT" type="fixed">
    <parent link="RH_SHANK"/><child link="RH_FOOT"/>
    <origin xyz="0 0 -0.22" rpy="0 0 0"/>
  </joint>
  <link name="RH_FOOT"/>
  <joint name="RF_HAA" type="revolute">
    <parent link="base"/><child link="RF_HIP"/>
    <origin xyz="0.25 -0.185 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="0.8" effort="30" velocity="20"/>
  </joint>
  <link name="RF_HIP"/>
  <joint name="RF_HFE" type="revolute">
    <parent link="RF_HIP"/><child link="RF_THIGH"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="30" velocity="20"/>
  </joint>
  <link name="RF_THIGH">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.00686666667" ixy="0" ixz="0" iyy="0.00686666667" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <joint name="RF_KFE" type="revolute">
    <parent link="RF_THIGH"/><child link="RF_SHANK"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="20"/>
  </joint>
  <link name="RF_SHANK">
    <inertial>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00204479167" ixy="0" ixz="0" iyy="0.00204479167" iyz="0" izz="5.625e-05"/>
    </inertial>
  </link>
  <joint name="RF_FOOT_JOINT" type="fixed">
    <parent link="RF_SHANK"/><child link="RF_FOOT"/>
    <origin xyz="0 0 -0.22" rpy="0 0 0"/>
  </joint>
  <link name="RF_FOOT"/>
</robot>
