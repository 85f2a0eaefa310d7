<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820 for catchthrow. GENERATED from the modified DH (Craig)
  table in catchthrow/kinematics.py; each URDF link frame iiwa_link_i IS MDH frame i,
  and joint i's origin is Rot_x(alpha_{i-1}) Trans_z(d_i).

  Offline: primitive geometry only (no meshes, no package://drake_models).

  Limits: KUKA LBR iiwa 14 R820 data sheet (also tabulated in
  RobotLocomotion/drake manipulation/models/iiwa_description/README.md).

  Inertials: RobotLocomotion/drake
  manipulation/models/iiwa_description/sdf/iiwa14_no_collision.sdf (same figures as
  drake_models iiwa_description), re-expressed in the MDH frames. Drake link frame D_i
  and MDH frame M_i share joint axis i; at q = 0, X_{D_i M_i} is
    link 0: R = I      p = [0 0 0]
    link 1: R = I      p = [0 0 0.2025]
    link 2: R = Rz(pi) p = [0 0 0]
    link 3: R = I      p = [0 0 0.2155]
    link 4: R = I      p = [0 0 0]
    link 5: R = Rz(pi) p = [0 0 0.2155]
    link 6: R = Rz(pi) p = [0 0 0]
    link 7: R = I      p = [0 0 0.045]
  so p_M = R^T (p_D - p), I_M = R^T I_D R. Drake's file has no rotor inertia / gear
  ratio, so none is added here.
-->
<robot name="iiwa14" xmlns:drake="http://drake.mit.edu">
  <material name="iiwa_grey"><color rgba="0.4 0.4 0.4 1"/></material>
  <material name="iiwa_orange"><color rgba="1 0.423529411765 0.039215686274 1"/></material>
  <material name="iiwa_dark"><color rgba="0.2 0.2 0.2 1"/></material>
  <link name="iiwa_link_0">
    <inertial>
      <origin xyz="-0.1 0 0.07" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/>
    </inertial>
    <visual name="iiwa_link_0_visual_0">
      <origin xyz="0 0 0.07875" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.1575"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision name="iiwa_link_0_collision_0">
      <origin xyz="0 0 0.07875" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.1575"/></geometry>
    </collision>
    <visual name="iiwa_link_0_visual_1">
      <origin xyz="-0.12 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.12 0.16 0.1"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision name="iiwa_link_0_collision_1">
      <origin xyz="-0.12 0 0.05" rpy="0 0 0"/>
      <geometry><box size="0.12 0.16 0.1"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0 0 0.36" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +/-170 deg, 85 deg/s, 320 Nm -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="1.4835298641951802" effort="320"/>
    <dynamics damping="0.0"/>
  </joint>
  <link name="iiwa_link_1">
    <inertial>
      <origin xyz="0 -0.03 -0.0825" rpy="0 0 0"/>
      <mass value="5.76"/>
      <inertia ixx="0.033" ixy="0" ixz="0" iyy="0.0333" iyz="0" izz="0.0123"/>
    </inertial>
    <visual name="iiwa_link_1_visual_0">
      <origin xyz="0 0 -0.10125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.2025"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision name="iiwa_link_1_collision_0">
      <origin xyz="0 0 -0.10125" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.2025"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +/-120 deg, 85 deg/s, 320 Nm -->
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.4835298641951802" effort="320"/>
    <dynamics damping="0.0"/>
  </joint>
  <link name="iiwa_link_2">
    <inertial>
      <origin xyz="-0.0003 -0.059 0.042" rpy="0 0 0"/>
      <mass value="6.35"/>
      <inertia ixx="0.0305" ixy="0" ixz="0" iyy="0.0304" iyz="0" izz="0.011"/>
    </inertial>
    <visual name="iiwa_link_2_visual_0">
      <origin xyz="0 0 0" rpy="3.141592653589793 0 0"/>
      <geometry><cylinder radius="0.07" length="0.15"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision name="iiwa_link_2_collision_0">
      <origin xyz="0 0 0" rpy="3.141592653589793 0 0"/>
      <geometry><cylinder radius="0.07" length="0.15"/></geometry>
    </collision>
    <visual name="iiwa_link_2_visual_1">
      <origin xyz="0 -0.10225 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2045"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision name="iiwa_link_2_collision_1">
      <origin xyz="0 -0.10225 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2045"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0 -0.42 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +/-170 deg, 100 deg/s, 176 Nm -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="1.7453292519943295" effort="176"/>
    <dynamics damping="0.0"/>
  </joint>
  <link name="iiwa_link_3">
    <inertial>
      <origin xyz="0 0.03 -0.0855" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.0238" iyz="0" izz="0.0076"/>
    </inertial>
    <visual name="iiwa_link_3_visual_0">
      <origin xyz="0 0 -0.10775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2155"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision name="iiwa_link_3_collision_0">
      <origin xyz="0 0 -0.10775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.2155"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +/-120 deg, 75 deg/s, 176 Nm -->
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="1.3089969389957472" effort="176"/>
    <dynamics damping="0.0"/>
  </joint>
  <link name="iiwa_link_4">
    <inertial>
      <origin xyz="0 0.067 0.034" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.017" ixy="0" ixz="0" iyy="0.0164" iyz="0" izz="0.006"/>
    </inertial>
    <visual name="iiwa_link_4_visual_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.14"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision name="iiwa_link_4_collision_0">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.065" length="0.14"/></geometry>
    </collision>
    <visual name="iiwa_link_4_visual_1">
      <origin xyz="0 0.09225 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1845"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision name="iiwa_link_4_collision_1">
      <origin xyz="0 0.09225 0" rpy="-1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.1845"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0 0.4 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +/-170 deg, 130 deg/s, 110 Nm -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" velocity="2.2689280275926285" effort="110"/>
    <dynamics damping="0.0"/>
  </joint>
  <link name="iiwa_link_5">
    <inertial>
      <origin xyz="-0.0001 -0.021 -0.1395" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.0087" iyz="0" izz="0.00449"/>
    </inertial>
    <visual name="iiwa_link_5_visual_0">
      <origin xyz="0 0 -0.10775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2155"/></geometry>
      <material name="iiwa_grey"/>
    </visual>
    <collision name="iiwa_link_5_collision_0">
      <origin xyz="0 0 -0.10775" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.2155"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +/-120 deg, 135 deg/s, 40 Nm -->
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" velocity="2.356194490192345" effort="40"/>
    <dynamics damping="0.0"/>
  </joint>
  <link name="iiwa_link_6">
    <inertial>
      <origin xyz="0 -0.0006 0.0004" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.0049" ixy="0" ixz="0" iyy="0.0047" iyz="0" izz="0.0036"/>
    </inertial>
    <visual name="iiwa_link_6_visual_0">
      <origin xyz="0 0 0" rpy="3.141592653589793 0 0"/>
      <geometry><cylinder radius="0.06" length="0.125"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision name="iiwa_link_6_collision_0">
      <origin xyz="0 0 0" rpy="3.141592653589793 0 0"/>
      <geometry><cylinder radius="0.06" length="0.125"/></geometry>
    </collision>
    <visual name="iiwa_link_6_visual_1">
      <origin xyz="0 -0.0405 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.081"/></geometry>
      <material name="iiwa_orange"/>
    </visual>
    <collision name="iiwa_link_6_collision_1">
      <origin xyz="0 -0.0405 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.05" length="0.081"/></geometry>
    </collision>
  </link>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0 -0.126 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +/-175 deg, 135 deg/s, 40 Nm -->
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" velocity="2.356194490192345" effort="40"/>
    <dynamics damping="0.0"/>
  </joint>
  <link name="iiwa_link_7">
    <inertial>
      <origin xyz="0 0 -0.025" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
    <visual name="iiwa_link_7_visual_0">
      <origin xyz="0 0 -0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.045"/></geometry>
      <material name="iiwa_dark"/>
    </visual>
    <collision name="iiwa_link_7_collision_0">
      <origin xyz="0 0 -0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.045"/></geometry>
    </collision>
  </link>
  <transmission name="iiwa_tran_1">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_1">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_motor_1">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_2">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_2">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_motor_2">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_3">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_3">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_motor_3">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_4">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_4">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_motor_4">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_5">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_5">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_motor_5">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_6">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_6">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_motor_6">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="iiwa_tran_7">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="iiwa_joint_7">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="iiwa_motor_7">
      <hardwareInterface>PositionJointInterface</hardwareInterface>
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
</robot>
