<?xml version="1.0"?>
<!-- A synthetic 12-DoF quadruped in the naming style of Unitree's robots
     (FR/FL/RR/RL legs, *_hip_joint, *_thigh_joint, *_calf_joint, *_foot),
     sized like the Go1 class from its published figures (about 12 kg, 0.213 m
     thigh and calf). Written for the ffp tests; not a copy of any vendor file.
     Dimensions and inertias are round numbers, not a model of a real robot. -->
<robot name="quad_unitree_style">
  <link name="base"/>
  <joint name="floating_base" type="fixed">
    <parent link="base"/>
    <child link="trunk"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="trunk">
    <inertial>
      <origin xyz="0.012 0.002 0.0" rpy="0 0 0"/>
      <mass value="5.2"/>
      <inertia ixx="0.0168" ixy="0" ixz="0" iyy="0.0565" iyz="0" izz="0.0647"/>
    </inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><box size="0.376 0.094 0.114"/></geometry></collision>
  </link>
  <joint name="FR_hip_joint" type="revolute">
    <origin xyz="0.1881 -0.04675 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="FR_hip"/>
    <axis xyz="1 0 0"/>
    <limit effort="23.7" velocity="30.1" lower="-0.863" upper="0.863"/>
  </joint>
  <link name="FR_hip">
    <inertial>
      <origin xyz="-0.005 -0.0077 0" rpy="0 0 0"/>
      <mass value="0.68"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0007" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="FR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08 0" rpy="0 0 0"/>
    <parent link="FR_hip"/>
    <child link="FR_thigh"/>
    <axis xyz="0 1 0"/>
    <limit effort="23.7" velocity="30.1" lower="-0.686" upper="4.501"/>
  </joint>
  <link name="FR_thigh">
    <inertial>
      <origin xyz="-0.003 0.02 -0.027" rpy="0 0 0"/>
      <mass value="1.01"/>
      <inertia ixx="0.0055" ixy="0" ixz="0" iyy="0.0054" iyz="0" izz="0.0011"/>
    </inertial>
  </link>
  <joint name="FR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="FR_thigh"/>
    <child link="FR_calf"/>
    <axis xyz="0 1 0"/>
    <limit effort="35.55" velocity="20.06" lower="-2.818" upper="-0.888"/>
  </joint>
  <link name="FR_calf">
    <inertial>
      <origin xyz="0.006 0 -0.107" rpy="0 0 0"/>
      <mass value="0.19"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="3e-05"/>
    </inertial>
  </link>
  <joint name="FR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="FR_calf"/>
    <child link="FR_foot"/>
  </joint>
  <link name="FR_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="FL_hip_joint" type="revolute">
    <origin xyz="0.1881 0.04675 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="FL_hip"/>
    <axis xyz="1 0 0"/>
    <limit effort="23.7" velocity="30.1" lower="-0.863" upper="0.863"/>
  </joint>
  <link name="FL_hip">
    <inertial>
      <origin xyz="-0.005 0.0077 0" rpy="0 0 0"/>
      <mass value="0.68"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0007" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="FL_thigh_joint" type="revolute">
    <origin xyz="0 0.08 0" rpy="0 0 0"/>
    <parent link="FL_hip"/>
    <child link="FL_thigh"/>
    <axis xyz="0 1 0"/>
    <limit effort="23.7" velocity="30.1" lower="-0.686" upper="4.501"/>
  </joint>
  <link name="FL_thigh">
    <inertial>
      <origin xyz="-0.003 -0.02 -0.027" rpy="0 0 0"/>
      <mass value="1.01"/>
      <inertia ixx="0.0055" ixy="0" ixz="0" iyy="0.0054" iyz="0" izz="0.0011"/>
    </inertial>
  </link>
  <joint name="FL_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="FL_thigh"/>
    <child link="FL_calf"/>
    <axis xyz="0 1 0"/>
    <limit effort="35.55" velocity="20.06" lower="-2.818" upper="-0.888"/>
  </joint>
  <link name="FL_calf">
    <inertial>
      <origin xyz="0.006 0 -0.107" rpy="0 0 0"/>
      <mass value="0.19"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="3e-05"/>
    </inertial>
  </link>
  <joint name="FL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="FL_calf"/>
    <child link="FL_foot"/>
  </joint>
  <link name="FL_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="RR_hip_joint" type="revolute">
    <origin xyz="-0.1881 -0.04675 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="RR_hip"/>
    <axis xyz="1 0 0"/>
    <limit effort="23.7" velocity="30.1" lower="-0.863" upper="0.863"/>
  </joint>
  <link name="RR_hip">
    <inertial>
      <origin xyz="0.005 -0.0077 0" rpy="0 0 0"/>
      <mass value="0.68"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0007" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="RR_thigh_joint" type="revolute">
    <origin xyz="0 -0.08 0" rpy="0 0 0"/>
    <parent link="RR_hip"/>
    <child link="RR_thigh"/>
    <axis xyz="0 1 0"/>
    <limit effort="23.7" velocity="30.1" lower="-0.686" upper="4.501"/>
  </joint>
  <link name="RR_thigh">
    <inertial>
      <origin xyz="-0.003 0.02 -0.027" rpy="0 0 0"/>
      <mass value="1.01"/>
      <inertia ixx="0.0055" ixy="0" ixz="0" iyy="0.0054" iyz="0" izz="0.0011"/>
    </inertial>
  </link>
  <joint name="RR_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="RR_thigh"/>
    <child link="RR_calf"/>
    <axis xyz="0 1 0"/>
    <limit effort="35.55" velocity="20.06" lower="-2.818" upper="-0.888"/>
  </joint>
  <link name="RR_calf">
    <inertial>
      <origin xyz="0.006 0 -0.107" rpy="0 0 0"/>
      <mass value="0.19"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="3e-05"/>
    </inertial>
  </link>
  <joint name="RR_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="RR_calf"/>
    <child link="RR_foot"/>
  </joint>
  <link name="RR_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="RL_hip_joint" type="revolute">
    <origin xyz="-0.1881 0.04675 0" rpy="0 0 0"/>
    <parent link="trunk"/>
    <child link="RL_hip"/>
    <axis xyz="1 0 0"/>
    <limit effort="23.7" velocity="30.1" lower="-0.863" upper="0.863"/>
  </joint>
  <link name="RL_hip">
    <inertial>
      <origin xyz="0.005 0.0077 0" rpy="0 0 0"/>
      <mass value="0.68"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0007" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="RL_thigh_joint" type="revolute">
    <origin xyz="0 0.08 0" rpy="0 0 0"/>
    <parent link="RL_hip"/>
    <child link="RL_thigh"/>
    <axis xyz="0 1 0"/>
    <limit effort="23.7" velocity="30.1" lower="-0.686" upper="4.501"/>
  </joint>
  <link name="RL_thigh">
    <inertial>
      <origin xyz="-0.003 -0.02 -0.027" rpy="0 0 0"/>
      <mass value="1.01"/>
      <inertia ixx="0.0055" ixy="0" ixz="0" iyy="0.0054" iyz="0" izz="0.0011"/>
    </inertial>
  </link>
  <joint name="RL_calf_joint" type="revolute">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="RL_thigh"/>
    <child link="RL_calf"/>
    <axis xyz="0 1 0"/>
    <limit effort="35.55" velocity="20.06" lower="-2.818" upper="-0.888"/>
  </joint>
  <link name="RL_calf">
    <inertial>
      <origin xyz="0.006 0 -0.107" rpy="0 0 0"/>
      <mass value="0.19"/>
      <inertia ixx="0.0011" ixy="0" ixz="0" iyy="0.0011" iyz="0" izz="3e-05"/>
    </inertial>
  </link>
  <joint name="RL_foot_fixed" type="fixed">
    <origin xyz="0 0 -0.213" rpy="0 0 0"/>
    <parent link="RL_calf"/>
    <child link="RL_foot"/>
  </joint>
  <link name="RL_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="9.6e-06" ixy="0" ixz="0" iyy="9.6e-06" iyz="0" izz="9.6e-06"/>
    </inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
</robot>
