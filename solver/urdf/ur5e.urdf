<?xml version="1.0"?>
<!-- UR5e, written for armplan from Universal Robots' published DH parameters (standard DH; see solver/src/arm_presets.cpp for the sources). Link frames are the DH frames after each joint's rotation; collision spheres are armplan's ur5e preset model. -->
<robot name="ur5e">
  <link name="base_link">
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="0"/>
  </joint>
  <link name="shoulder_link">
    <collision><origin xyz="0 0 0.10375"/><geometry><sphere radius="0.09375"/></geometry></collision>
    <collision><origin xyz="0 0 0.1625"/><geometry><sphere radius="0.09375"/></geometry></collision>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.1625" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="0"/>
  </joint>
  <link name="upper_arm_link">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.09375"/></geometry></collision>
    <collision><origin xyz="0 0 0.069"/><geometry><sphere radius="0.09375"/></geometry></collision>
    <collision><origin xyz="0 0 0.138"/><geometry><sphere radius="0.09375"/></geometry></collision>
    <collision><origin xyz="0 0 0.138"/><geometry><sphere radius="0.075"/></geometry></collision>
    <collision><origin xyz="-0.08499999999999999 0 0.138"/><geometry><sphere radius="0.075"/></geometry></collision>
    <collision><origin xyz="-0.16999999999999998 0 0.138"/><geometry><sphere radius="0.075"/></geometry></collision>
    <collision><origin xyz="-0.255 0 0.138"/><geometry><sphere radius="0.075"/></geometry></collision>
    <collision><origin xyz="-0.33999999999999997 0 0.138"/><geometry><sphere radius="0.075"/></geometry></collision>
    <collision><origin xyz="-0.425 0 0.138"/><geometry><sphere radius="0.075"/></geometry></collision>
    <collision><origin xyz="-0.425 0 0.138"/><geometry><sphere radius="0.0625"/></geometry></collision>
    <collision><origin xyz="-0.425 0 0.07250000000000001"/><geometry><sphere radius="0.0625"/></geometry></collision>
    <collision><origin xyz="-0.425 0 0.007000000000000006"/><geometry><sphere radius="0.0625"/></geometry></collision>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="0"/>
  </joint>
  <link name="forearm_link">
    <collision><origin xyz="0 0 0.007000000000000006"/><geometry><sphere radius="0.0625"/></geometry></collision>
    <collision><origin xyz="-0.06536666666666667 0 0.007000000000000006"/><geometry><sphere radius="0.0625"/></geometry></collision>
    <collision><origin xyz="-0.13073333333333334 0 0.007000000000000006"/><geometry><sphere radius="0.0625"/></geometry></collision>
    <collision><origin xyz="-0.19610000000000002 0 0.007000000000000006"/><geometry><sphere radius="0.0625"/></geometry></collision>
    <collision><origin xyz="-0.2614666666666667 0 0.007000000000000006"/><geometry><sphere radius="0.0625"/></geometry></collision>
    <collision><origin xyz="-0.3268333333333333 0 0.007000000000000006"/><geometry><sphere radius="0.0625"/></geometry></collision>
    <collision><origin xyz="-0.39220000000000005 0 0.007000000000000006"/><geometry><sphere radius="0.0625"/></geometry></collision>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="0"/>
  </joint>
  <link name="wrist_1_link">
    <collision><origin xyz="0 0 0.007000000000000006"/><geometry><sphere radius="0.056249999999999994"/></geometry></collision>
    <collision><origin xyz="0 0 0.07015"/><geometry><sphere radius="0.056249999999999994"/></geometry></collision>
    <collision><origin xyz="0 0 0.1333"/><geometry><sphere radius="0.056249999999999994"/></geometry></collision>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.1333" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="0"/>
  </joint>
  <link name="wrist_2_link">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.056249999999999994"/></geometry></collision>
    <collision><origin xyz="0 0 0.04985"/><geometry><sphere radius="0.056249999999999994"/></geometry></collision>
    <collision><origin xyz="0 0 0.0997"/><geometry><sphere radius="0.056249999999999994"/></geometry></collision>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.0997" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" velocity="3.141592653589793" effort="0"/>
  </joint>
  <link name="wrist_3_link">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.056249999999999994"/></geometry></collision>
    <collision><origin xyz="0 0 0.0498"/><geometry><sphere radius="0.056249999999999994"/></geometry></collision>
    <collision><origin xyz="0 0 0.0996"/><geometry><sphere radius="0.056249999999999994"/></geometry></collision>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0.0996" rpy="0 0 0"/>
  </joint>
  <link name="flange">
  </link>
</robot>
