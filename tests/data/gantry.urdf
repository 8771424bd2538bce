<?xml version="1.0"?>
<!-- Test robot: prismatic and revolute joints, arbitrary origins and axes, a fixed side branch. -->
<robot name="gantry">
  <link name="world"/>
  <joint name="rail" type="prismatic">
    <parent link="world"/><child link="carriage"/>
    <origin xyz="0.1 -0.2 0.8" rpy="0.1 -0.2 0.3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.5" effort="0" velocity="1.0"/>
  </joint>
  <link name="carriage"/>
  <joint name="camera_mount" type="fixed">
    <parent link="carriage"/><child link="camera"/>
    <origin xyz="0 0.3 0.2" rpy="0 0.5 0"/>
  </joint>
  <link name="camera"/>
  <joint name="swing" type="revolute">
    <parent link="carriage"/><child link="arm"/>
    <origin xyz="0.05 0 -0.1" rpy="0 0 0.7"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="0" velocity="2.0"/>
  </joint>
  <link name="arm"/>
  <joint name="tilt" type="continuous">
    <parent link="arm"/><child link="boom"/>
    <origin xyz="0.4 0.02 -0.05" rpy="0.3 0 -0.4"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="boom"/>
  <joint name="extend" type="prismatic">
    <parent link="boom"/><child link="ram"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0.0" upper="0.5" effort="0" velocity="0.5"/>
  </joint>
  <link name="ram"/>
  <joint name="wrist" type="revolute">
    <parent link="ram"/><child link="hand"/>
    <origin xyz="0.3 0 0" rpy="-0.2 0.1 0"/>
    <axis xyz="1 1 0"/>
    <limit lower="-3" upper="3" effort="0" velocity="3.0"/>
  </joint>
  <link name="hand"/>
  <joint name="tip" type="fixed">
    <parent link="hand"/><child link="tip_link"/>
    <origin xyz="0.05 0.02 0.1" rpy="0 0 0"/>
  </joint>
  <link name="tip_link"/>
</robot>
