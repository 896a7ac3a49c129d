<?xml version="1.0"?>
<!-- binpick's own 6-DOF arm (written for this project, BSD-3-Clause like the rest of it):
     yaw, pitch, pitch, roll, pitch, roll; a wrist-mounted depth camera (camera_link is its
     optical frame: z forward, x right, y down) and an open parallel two-finger gripper
     (tool_link between the fingertips, z the approach direction). Collision geometry from
     primitives; the last joint turns two full turns, like most industrial wrists. Reach from the shoulder (joint_2) to tool_link: about 1.05 m. -->
<robot name="binpick_arm">
  <link name="base_link">
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.08" length="0.1"/></geometry></collision>
  </link>
  <joint name="joint_1" type="revolute">
    <parent link="base_link"/><child link="link_1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" effort="150" velocity="2.0"/>
  </joint>
  <link name="link_1">
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.065" length="0.1"/></geometry></collision>
  </link>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/><child link="link_2"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="150" velocity="2.0"/>
  </joint>
  <link name="link_2">
    <collision><origin xyz="0 0 0.225"/><geometry><box size="0.08 0.08 0.39"/></geometry></collision>
  </link>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/><child link="link_3"/>
    <origin xyz="0 0 0.45"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="100" velocity="2.5"/>
  </joint>
  <link name="link_3">
    <collision><origin xyz="0 0 0.2"/><geometry><box size="0.06 0.06 0.34"/></geometry></collision>
  </link>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/><child link="link_4"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-3.05" upper="3.05" effort="30" velocity="3.0"/>
  </joint>
  <link name="link_4">
    <collision><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.04" length="0.06"/></geometry></collision>
  </link>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/><child link="link_5"/>
    <origin xyz="0 0 0.07"/><axis xyz="0 1 0"/>
    <limit lower="-2.1" upper="2.1" effort="30" velocity="3.0"/>
  </joint>
  <link name="link_5">
    <collision><origin xyz="0 0 0.035"/><geometry><cylinder radius="0.035" length="0.05"/></geometry></collision>
  </link>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/><child link="flange"/>
    <origin xyz="0 0 0.07"/><axis xyz="0 0 1"/>
    <limit lower="-6.283" upper="6.283" effort="30" velocity="3.0"/>
  </joint>
  <link name="flange">
    <collision><origin xyz="0 0 0.01"/><geometry><cylinder radius="0.035" length="0.02"/></geometry></collision>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="flange"/><child link="camera_link"/>
    <origin xyz="0.08 0 0.04"/>
  </joint>
  <link name="camera_link">
    <collision><origin xyz="0 0 -0.02"/><geometry><box size="0.04 0.09 0.04"/></geometry></collision>
  </link>
  <joint name="gripper_joint" type="fixed">
    <parent link="flange"/><child link="gripper_base"/>
    <origin xyz="0 0 0.02"/>
  </joint>
  <link name="gripper_base">
    <collision><origin xyz="0 0 0.02"/><geometry><box size="0.04 0.126 0.04"/></geometry></collision>
  </link>
  <!-- Parallel fingers 8 mm thick, 2 cm wide, 7 cm long, closing along gripper_base's y (the
       tool's x). Joint value = how far each finger has closed from the 10 cm opening. -->
  <joint name="left_finger_joint" type="prismatic">
    <parent link="gripper_base"/><child link="left_finger"/>
    <origin xyz="0 0.054 0.04"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.05" effort="25" velocity="0.1"/>
  </joint>
  <link name="left_finger">
    <collision><origin xyz="0 0 0.035"/><geometry><box size="0.02 0.008 0.07"/></geometry></collision>
  </link>
  <joint name="right_finger_joint" type="prismatic">
    <parent link="gripper_base"/><child link="right_finger"/>
    <origin xyz="0 -0.054 0.04"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.05" effort="25" velocity="0.1"/>
  </joint>
  <link name="right_finger">
    <collision><origin xyz="0 0 0.035"/><geometry><box size="0.02 0.008 0.07"/></geometry></collision>
  </link>
  <!-- Tool frame between the fingertips: z the approach, x the closing direction. -->
  <joint name="tool_joint" type="fixed">
    <parent link="gripper_base"/><child link="tool_link"/>
    <origin xyz="0 0 0.11" rpy="0 0 1.5707963267948966"/>
  </joint>
  <link name="tool_link"/>
</robot>
