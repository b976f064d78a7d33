<?xml version="1.0"?>
<!--
  Clearpath Dingo-O base + Kinova Gen3-lite arm + 2-finger gripper, primitive geometry.
  Written for CoGrasp-MS from the facts in ROBOT_FACTS (sources per number in README.md
  beside this file). SI units. Every revolute joint turns about its child's local +z.

  Frame chain: root (fixed to the world at floor level) -> x / y / yaw virtual joints
  (holonomic base, ManiSkill's Fetch pattern) -> base_link (chassis, 0.014855 m above
  the floor) -> arm mounted on the centre channel (0, 0, 0.069023) -> joint_1..joint_6
  -> end_effector_link -> gripper_base_link -> two prismatic pads; tcp = tool_frame.
-->
<robot name="dingo_gen3lite">
  <material name="dingo_black"><color rgba="0.12 0.12 0.13 1"/></material>
  <material name="dingo_yellow"><color rgba="0.95 0.75 0.10 1"/></material>
  <material name="wheel_grey"><color rgba="0.30 0.30 0.32 1"/></material>
  <material name="kinova_white"><color rgba="0.86 0.87 0.88 1"/></material>
  <material name="kinova_dark"><color rgba="0.22 0.23 0.25 1"/></material>
  <material name="pad_rubber"><color rgba="0.05 0.05 0.05 1"/></material>

  <!-- ================= holonomic base: virtual x / y / yaw joints ================= -->
  <link name="root"/>
  <link name="root_x_link"/>
  <link name="root_y_link"/>
  <joint name="root_x_axis_joint" type="prismatic">
    <parent link="root"/><child link="root_x_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-100" upper="100" effort="1000" velocity="1.3"/>
  </joint>
  <joint name="root_y_axis_joint" type="prismatic">
    <parent link="root_x_link"/><child link="root_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-100" upper="100" effort="1000" velocity="1.3"/>
  </joint>
  <!-- revolute with wide limits, not continuous: SAPIEN loads a continuous joint as a
       PhysX revolute joint, whose position wraps at +-2 pi (a pose target past it spins the
       base a full turn); a limited revolute joint is loaded unwrapped -->
  <joint name="root_z_rotation_joint" type="revolute">
    <parent link="root_y_link"/><child link="base_link"/>
    <!-- base_link sits 0.014855 m above the floor: wheel radius 0.05 - wheel z 0.035145 -->
    <origin xyz="0 0 0.014855" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" effort="1000" velocity="4.0"/>
  </joint>

  <!-- ================= Dingo-O chassis ================= -->
  <link name="base_link">
    <!-- chassis 14 kg + 4 wheels 0.4 kg (DG); wheels are visual only: the base is driven by the virtual joints -->
    <inertial>
      <origin xyz="0 0 0.048" rpy="0 0 0"/>
      <mass value="15.6"/>
      <inertia ixx="0.35498" ixy="0" ixz="0" iyy="0.7266" iyz="0" izz="1.0553"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.048" rpy="0 0 0"/>
      <geometry><box size="0.686 0.517 0.096"/></geometry>
      <material name="dingo_black"/>
    </visual>
    <visual>
      <!-- yellow top fairing strips either side of the centre channel -->
      <origin xyz="0 0.17 0.097" rpy="0 0 0"/>
      <geometry><box size="0.60 0.14 0.003"/></geometry>
      <material name="dingo_yellow"/>
    </visual>
    <visual>
      <origin xyz="0 -0.17 0.097" rpy="0 0 0"/>
      <geometry><box size="0.60 0.14 0.003"/></geometry>
      <material name="dingo_yellow"/>
    </visual>
    <visual>
      <origin xyz="0.285 0.2104 0.035145" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.05" length="0.05"/></geometry>
      <material name="wheel_grey"/>
    </visual>
    <visual>
      <origin xyz="0.285 -0.2104 0.035145" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.05" length="0.05"/></geometry>
      <material name="wheel_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.285 0.2104 0.035145" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.05" length="0.05"/></geometry>
      <material name="wheel_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.285 -0.2104 0.035145" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.05" length="0.05"/></geometry>
      <material name="wheel_grey"/>
    </visual>
    <collision>
      <!-- 0.686 x 0.517 m footprint (CPD), 0.096 m tall from base_link z 0 (DG mesh, D) -->
      <origin xyz="0 0 0.048" rpy="0 0 0"/>
      <geometry><box size="0.686 0.517 0.096"/></geometry>
    </collision>
  </link>

  <!-- arm bolted onto the centre-channel mid_mount: z 0.069023 in base_link, 0.084 m above the floor (DG, CC, CPK) -->
  <joint name="arm_mount_joint" type="fixed">
    <parent link="base_link"/><child link="arm_base_link"/>
    <origin xyz="0 0 0.069023" rpy="0 0 0"/>
  </joint>

  <!-- ================= Kinova Gen3-lite (K2 kinematics, PR294 limits, K2 inertials at primitive centres) ================= -->
  <link name="arm_base_link">
    <inertial>
      <origin xyz="0 0 0.064" rpy="0 0 0"/><mass value="1.1461"/>
      <inertia ixx="3.359e-3" ixy="0" ixz="0" iyy="3.311e-3" iyz="0" izz="7.72e-4"/>
    </inertial>
    <visual><origin xyz="0 0 0.064" rpy="0 0 0"/><geometry><cylinder radius="0.040" length="0.128"/></geometry><material name="kinova_white"/></visual>
    <collision><origin xyz="0 0 0.064" rpy="0 0 0"/><geometry><cylinder radius="0.040" length="0.128"/></geometry></collision>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="arm_base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0.12825" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.68" upper="2.68" effort="10" velocity="1.6"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 0.0775" rpy="0 0 0"/><mass value="0.9597"/>
      <inertia ixx="1.659e-3" ixy="0" ixz="0" iyy="1.404e-3" iyz="0" izz="8.95e-4"/>
    </inertial>
    <visual><origin xyz="0 0 0.0775" rpy="0 0 0"/><geometry><cylinder radius="0.040" length="0.155"/></geometry><material name="kinova_white"/></visual>
    <collision><origin xyz="0 0 0.0775" rpy="0 0 0"/><geometry><cylinder radius="0.040" length="0.155"/></geometry></collision>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="shoulder_link"/><child link="arm_link"/>
    <origin xyz="0 -0.03 0.115" rpy="1.5708 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.61" upper="2.61" effort="14" velocity="1.6"/>
  </joint>
  <link name="arm_link">
    <inertial>
      <origin xyz="0 0.140 0.0285" rpy="0 0 0"/><mass value="1.1776"/>
      <inertia ixx="1.149e-2" ixy="0" ixz="0" iyy="1.029e-3" iyz="0" izz="1.133e-2"/>
    </inertial>
    <visual><origin xyz="0 0.140 0.0285" rpy="0 0 0"/><geometry><box size="0.080 0.360 0.057"/></geometry><material name="kinova_white"/></visual>
    <collision><origin xyz="0 0.140 0.0285" rpy="0 0 0"/><geometry><box size="0.080 0.360 0.057"/></geometry></collision>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="arm_link"/><child link="forearm_link"/>
    <origin xyz="0 0.28 0" rpy="-3.1416 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.61" upper="2.61" effort="10" velocity="1.6"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="0 -0.050 0.021" rpy="0 0 0"/><mass value="0.5977"/>
      <inertia ixx="1.633e-3" ixy="0" ixz="0" iyy="2.98e-4" iyz="0" izz="1.691e-3"/>
    </inertial>
    <visual><origin xyz="0 -0.050 0.021" rpy="0 0 0"/><geometry><box size="0.081 0.180 0.068"/></geometry><material name="kinova_white"/></visual>
    <collision><origin xyz="0 -0.050 0.021" rpy="0 0 0"/><geometry><box size="0.081 0.180 0.068"/></geometry></collision>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="forearm_link"/><child link="lower_wrist_link"/>
    <origin xyz="0 -0.14 0.02" rpy="1.5708 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.60" upper="2.60" effort="7" velocity="1.6"/>
  </joint>
  <link name="lower_wrist_link">
    <inertial>
      <origin xyz="0 0 0.069" rpy="0 0 0"/><mass value="0.5269"/>
      <inertia ixx="6.91e-4" ixy="0" ixz="0" iyy="7.85e-4" iyz="0" izz="3.41e-4"/>
    </inertial>
    <visual><origin xyz="0 0 0.069" rpy="0 0 0"/><geometry><cylinder radius="0.033" length="0.138"/></geometry><material name="kinova_dark"/></visual>
    <collision><origin xyz="0 0 0.069" rpy="0 0 0"/><geometry><cylinder radius="0.033" length="0.138"/></geometry></collision>
  </link>
  <joint name="joint_5" type="revolute">
    <parent link="lower_wrist_link"/><child link="upper_wrist_link"/>
    <origin xyz="0.0285 0 0.105" rpy="0 1.5708 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.53" upper="2.53" effort="7" velocity="1.6"/>
  </joint>
  <link name="upper_wrist_link">
    <inertial>
      <origin xyz="-0.0525 0 0.0285" rpy="0 0 0"/><mass value="0.5810"/>
      <inertia ixx="2.13e-4" ixy="0" ixz="0" iyy="1.064e-3" iyz="0" izz="1.085e-3"/>
    </inertial>
    <visual><origin xyz="-0.0525 0 0.0285" rpy="0 0 0"/><geometry><box size="0.171 0.066 0.066"/></geometry><material name="kinova_white"/></visual>
    <collision><origin xyz="-0.0525 0 0.0285" rpy="0 0 0"/><geometry><box size="0.171 0.066 0.066"/></geometry></collision>
  </link>
  <joint name="joint_6" type="revolute">
    <parent link="upper_wrist_link"/><child link="end_effector_link"/>
    <origin xyz="-0.105 0 0.0285" rpy="0 -1.5708 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.60" upper="2.60" effort="7" velocity="3.2"/>
  </joint>
  <link name="end_effector_link"/>

  <!-- ================= 2-finger gripper (KG1 geometry, prismatic pads as ROBOT_FACTS section 4 recommends) ================= -->
  <joint name="gripper_mount_joint" type="fixed">
    <parent link="end_effector_link"/><child link="gripper_base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="gripper_base_link">
    <!-- 0.1395 kg body + the four finger links' 0.0583 kg not carried by the pads -->
    <inertial>
      <origin xyz="0 0 0.0414" rpy="0 0 0"/><mass value="0.1395"/>
      <inertia ixx="1.6e-4" ixy="0" ixz="0" iyy="1.2e-4" iyz="0" izz="1.5e-4"/>
    </inertial>
    <visual><origin xyz="0 0 0.039" rpy="0 0 0"/><geometry><box size="0.066 0.090 0.078"/></geometry><material name="kinova_dark"/></visual>
    <collision><origin xyz="0 0 0.039" rpy="0 0 0"/><geometry><box size="0.066 0.090 0.078"/></geometry></collision>
  </link>
  <!-- Pads travel 0 (closed) ... 0.0525 m (open) each: 0-105 mm opening (D, KG1 FK). They close along
       end_effector y = tool x. A pad is 0.044 long (approach) x 0.020 thick x 0.024 wide, centred 0.136 m
       along the approach axis; a finger stem joins it to the palm, set back so a 30 mm handle clears it. -->
  <joint name="left_finger_joint" type="prismatic">
    <parent link="gripper_base_link"/><child link="left_finger_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.0525" effort="60" velocity="0.05"/>
  </joint>
  <link name="left_finger_link">
    <!-- prox 0.018385 + dist 0.010748 kg (KG1) -->
    <inertial>
      <origin xyz="0 0.012 0.12" rpy="0 0 0"/><mass value="0.029133"/>
      <inertia ixx="8e-6" ixy="0" ixz="0" iyy="8e-6" iyz="0" izz="3e-6"/>
    </inertial>
    <visual><origin xyz="0 0.010 0.136" rpy="0 0 0"/><geometry><box size="0.024 0.020 0.044"/></geometry><material name="pad_rubber"/></visual>
    <visual><origin xyz="0 0.017 0.096" rpy="0 0 0"/><geometry><box size="0.024 0.014 0.036"/></geometry><material name="kinova_dark"/></visual>
    <collision><origin xyz="0 0.010 0.136" rpy="0 0 0"/><geometry><box size="0.024 0.020 0.044"/></geometry></collision>
    <collision><origin xyz="0 0.017 0.096" rpy="0 0 0"/><geometry><box size="0.024 0.014 0.036"/></geometry></collision>
  </link>
  <joint name="right_finger_joint" type="prismatic">
    <parent link="gripper_base_link"/><child link="right_finger_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.0525" effort="60" velocity="0.05"/>
  </joint>
  <link name="right_finger_link">
    <inertial>
      <origin xyz="0 -0.012 0.12" rpy="0 0 0"/><mass value="0.029133"/>
      <inertia ixx="8e-6" ixy="0" ixz="0" iyy="8e-6" iyz="0" izz="3e-6"/>
    </inertial>
    <visual><origin xyz="0 -0.010 0.136" rpy="0 0 0"/><geometry><box size="0.024 0.020 0.044"/></geometry><material name="pad_rubber"/></visual>
    <visual><origin xyz="0 -0.017 0.096" rpy="0 0 0"/><geometry><box size="0.024 0.014 0.036"/></geometry><material name="kinova_dark"/></visual>
    <collision><origin xyz="0 -0.010 0.136" rpy="0 0 0"/><geometry><box size="0.024 0.020 0.044"/></geometry></collision>
    <collision><origin xyz="0 -0.017 0.096" rpy="0 0 0"/><geometry><box size="0.024 0.014 0.036"/></geometry></collision>
  </link>

  <!-- tool_frame (KG1): 0.130 m along the approach axis, yawed +90 deg, so tool x = closing axis, tool z = approach -->
  <joint name="tcp_joint" type="fixed">
    <parent link="gripper_base_link"/><child link="tcp"/>
    <origin xyz="0 0 0.130" rpy="0 0 1.5708"/>
  </joint>
  <link name="tcp"/>

  <!-- wrist camera on top of the gripper body, looking along the approach axis (camera x forward) -->
  <joint name="wrist_camera_joint" type="fixed">
    <parent link="gripper_base_link"/><child link="wrist_camera_link"/>
    <origin xyz="-0.045 0 0.06" rpy="0 -1.5708 0"/>
  </joint>
  <link name="wrist_camera_link"/>
</robot>
