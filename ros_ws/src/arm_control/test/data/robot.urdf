<?xml version="1.0"?>
<robot name="navgrasp_robot">
  <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
  <material name="black"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="grey"><color rgba="0.6 0.6 0.62 1"/></material>
  <material name="orange"><color rgba="0.9 0.5 0.1 1"/></material>
  <link name="base_link">
    <inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="40"/><inertia ixx="0.566667" ixy="0" ixz="0" iyy="0.866667" iyz="0" izz="1.36667"/></inertial>
    <visual><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.5 0.4 0.1"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.5 0.4 0.1"/></geometry></collision>
  </link>
  <link name="wheel_FL_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.00270833" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.00270833"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.1" length="0.05"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="FL" type="continuous">
    <parent link="base_link"/><child link="wheel_FL_link"/>
    <origin xyz="0.15 0.225 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.05" friction="0"/>
    <limit effort="25" velocity="12"/>
  </joint>
  <link name="wheel_FR_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.00270833" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.00270833"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.1" length="0.05"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="FR" type="continuous">
    <parent link="base_link"/><child link="wheel_FR_link"/>
    <origin xyz="0.15 -0.225 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.05" friction="0"/>
    <limit effort="25" velocity="12"/>
  </joint>
  <link name="wheel_BL_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.00270833" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.00270833"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.1" length="0.05"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="BL" type="continuous">
    <parent link="base_link"/><child link="wheel_BL_link"/>
    <origin xyz="-0.15 0.225 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.05" friction="0"/>
    <limit effort="25" velocity="12"/>
  </joint>
  <link name="wheel_BR_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.00270833" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.00270833"/></inertial>
    <visual><origin xyz="0 0 0" rpy="1.5708 0 0"/><geometry><cylinder radius="0.1" length="0.05"/></geometry><material name="black"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="BR" type="continuous">
    <parent link="base_link"/><child link="wheel_BR_link"/>
    <origin xyz="-0.15 -0.225 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.05" friction="0"/>
    <limit effort="25" velocity="12"/>
  </joint>
  <link name="torso_link">
    <inertial><origin xyz="0 0 0.425" rpy="0 0 0"/><mass value="6"/><inertia ixx="0.36625" ixy="0" ixz="0" iyy="0.36625" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0 0.425" rpy="0 0 0"/><geometry><box size="0.1 0.1 0.85"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0.425" rpy="0 0 0"/><geometry><box size="0.1 0.1 0.85"/></geometry></collision>
  </link>
  <joint name="torso_joint" type="fixed">
    <parent link="base_link"/><child link="torso_link"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
  </joint>
  <link name="lidar_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.2"/><inertia ixx="0.000206667" ixy="0" ixz="0" iyy="0.000206667" iyz="0" izz="0.00036"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.04"/></geometry><material name="dark"/></visual>
  </link>
  <joint name="lidar_joint" type="fixed">
    <parent link="torso_link"/><child link="lidar_link"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
  </joint>
  <link name="rgbd_camera_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.1"/><inertia ixx="9.08333e-05" ixy="0" ixz="0" iyy="1.5e-05" iyz="0" izz="9.08333e-05"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.03 0.1 0.03"/></geometry><material name="dark"/></visual>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="torso_link"/><child link="rgbd_camera_link"/>
    <origin xyz="0.07 0 0.85" rpy="0 0.2 0"/>
  </joint>
  <link name="rgbd_camera_optical_frame">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.001"/><inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/></inertial>
  </link>
  <joint name="camera_optical_joint" type="fixed">
    <parent link="rgbd_camera_link"/><child link="rgbd_camera_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.5708 0 -1.5708"/>
  </joint>
  <link name="imu_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.001"/><inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/></inertial>
  </link>
  <joint name="imu_joint" type="fixed">
    <parent link="base_link"/><child link="imu_link"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/>
  </joint>
  <link name="lift_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/><inertia ixx="0.00203333" ixy="0" ixz="0" iyy="0.00104167" iyz="0" izz="0.00140833"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.12 0.1"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.12 0.1"/></geometry></collision>
  </link>
  <joint name="lift_joint" type="prismatic">
    <parent link="torso_link"/><child link="lift_link"/>
    <origin xyz="0.075 0 0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="5" friction="0"/>
    <limit lower="0" upper="0.45" effort="300" velocity="0.15"/>
  </joint>
  <link name="arm_base_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.5"/><inertia ixx="0.00035" ixy="0" ixz="0" iyy="0.00035" iyz="0" izz="0.0004"/></inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.06"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.06"/></geometry></collision>
  </link>
  <joint name="arm_base_joint" type="revolute">
    <parent link="lift_link"/><child link="arm_base_link"/>
    <origin xyz="0.065 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.5" friction="0"/>
    <limit lower="-2" upper="2" effort="20" velocity="1.2"/>
  </joint>
  <link name="upper_arm_link">
    <inertial><origin xyz="0.15 0 0" rpy="0 0 0"/><mass value="0.8"/><inertia ixx="0.000333333" ixy="0" ixz="0" iyy="0.00616667" iyz="0" izz="0.00616667"/></inertial>
    <visual><origin xyz="0.15 0 0" rpy="0 0 0"/><geometry><box size="0.3 0.05 0.05"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0.15 0 0" rpy="0 0 0"/><geometry><box size="0.3 0.05 0.05"/></geometry></collision>
  </link>
  <joint name="shoulder_joint" type="revolute">
    <parent link="arm_base_link"/><child link="upper_arm_link"/>
    <origin xyz="0.04 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.5" friction="0"/>
    <limit lower="-1.7" upper="1.7" effort="40" velocity="1.2"/>
  </joint>
  <link name="forearm_link">
    <inertial><origin xyz="0.125 0 0" rpy="0 0 0"/><mass value="0.6"/><inertia ixx="0.00025" ixy="0" ixz="0" iyy="0.00325" iyz="0" izz="0.00325"/></inertial>
    <visual><origin xyz="0.125 0 0" rpy="0 0 0"/><geometry><box size="0.25 0.05 0.05"/></geometry><material name="orange"/></visual>
    <collision><origin xyz="0.125 0 0" rpy="0 0 0"/><geometry><box size="0.25 0.05 0.05"/></geometry></collision>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.5" friction="0"/>
    <limit lower="-2.6" upper="2.6" effort="25" velocity="1.5"/>
  </joint>
  <link name="wrist_link">
    <inertial><origin xyz="0.025 0 0" rpy="0 0 0"/><mass value="0.2"/><inertia ixx="8.33333e-05" ixy="0" ixz="0" iyy="8.33333e-05" iyz="0" izz="8.33333e-05"/></inertial>
    <visual><origin xyz="0.025 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.025 0 0" rpy="0 0 0"/><geometry><box size="0.05 0.05 0.05"/></geometry></collision>
  </link>
  <joint name="wrist_pitch_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_link"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0.5" friction="0"/>
    <limit lower="-1.9" upper="1.9" effort="10" velocity="2"/>
  </joint>
  <link name="gripper_base_link">
    <inertial><origin xyz="0.015 0 0" rpy="0 0 0"/><mass value="0.3"/><inertia ixx="0.00053" ixy="0" ixz="0" iyy="6.25e-05" iyz="0" izz="0.0005125"/></inertial>
    <visual><origin xyz="0.015 0 0" rpy="0 0 0"/><geometry><box size="0.03 0.14 0.04"/></geometry><material name="dark"/></visual>
    <collision><origin xyz="0.015 0 0" rpy="0 0 0"/><geometry><box size="0.03 0.14 0.04"/></geometry></collision>
  </link>
  <joint name="wrist_roll_joint" type="revolute">
    <parent link="wrist_link"/><child link="gripper_base_link"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0.1" friction="0"/>
    <limit lower="-3.14159" upper="3.14159" effort="5" velocity="2.5"/>
  </joint>
  <link name="left_finger_link">
    <inertial><origin xyz="0.045 0.005 0" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="4.16667e-06" ixy="0" ixz="0" iyy="3.75e-05" iyz="0" izz="3.41667e-05"/></inertial>
    <visual><origin xyz="0.045 0.005 0" rpy="0 0 0"/><geometry><box size="0.09 0.01 0.03"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.045 0.005 0" rpy="0 0 0"/><geometry><box size="0.09 0.01 0.03"/></geometry></collision>
  </link>
  <joint name="left_finger_joint" type="prismatic">
    <parent link="gripper_base_link"/><child link="left_finger_link"/>
    <origin xyz="0.03 0.055 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <dynamics damping="1" friction="0"/>
    <limit lower="0" upper="0.04" effort="30" velocity="0.08"/>
  </joint>
  <link name="right_finger_link">
    <inertial><origin xyz="0.045 -0.005 0" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="4.16667e-06" ixy="0" ixz="0" iyy="3.75e-05" iyz="0" izz="3.41667e-05"/></inertial>
    <visual><origin xyz="0.045 -0.005 0" rpy="0 0 0"/><geometry><box size="0.09 0.01 0.03"/></geometry><material name="grey"/></visual>
    <collision><origin xyz="0.045 -0.005 0" rpy="0 0 0"/><geometry><box size="0.09 0.01 0.03"/></geometry></collision>
  </link>
  <joint name="right_finger_joint" type="prismatic">
    <parent link="gripper_base_link"/><child link="right_finger_link"/>
    <origin xyz="0.03 -0.055 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="1" friction="0"/>
    <limit lower="0" upper="0.04" effort="30" velocity="0.08"/>
  </joint>
  <link name="gripper_grasp_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.001"/><inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/></inertial>
  </link>
  <joint name="gripper_grasp_joint" type="fixed">
    <parent link="gripper_base_link"/><child link="gripper_grasp_link"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
</robot>
