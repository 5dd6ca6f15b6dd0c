<?xml version="1.0"?>
<!-- Franka Emika Panda, written for armplan from Franka's published modified-DH parameters and limits (see solver/src/arm_presets.cpp). Link frames are the DH frames after each joint's rotation; collision spheres are armplan's panda preset model. -->
<robot name="panda">
  <link name="panda_link0">
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="0"/>
  </joint>
  <link name="panda_link1">
    <collision><origin xyz="0 0 0.11"/><geometry><sphere radius="0.1"/></geometry></collision>
    <collision><origin xyz="0 0 0.22150000000000003"/><geometry><sphere radius="0.1"/></geometry></collision>
    <collision><origin xyz="0 0 0.333"/><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0.333" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="0"/>
  </joint>
  <link name="panda_link2">
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="0"/>
  </joint>
  <link name="panda_link3">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.08750000000000001"/></geometry></collision>
    <collision><origin xyz="0 0 0.079"/><geometry><sphere radius="0.08750000000000001"/></geometry></collision>
    <collision><origin xyz="0 0 0.158"/><geometry><sphere radius="0.08750000000000001"/></geometry></collision>
    <collision><origin xyz="0 0 0.237"/><geometry><sphere radius="0.08750000000000001"/></geometry></collision>
    <collision><origin xyz="0 0 0.316"/><geometry><sphere radius="0.08750000000000001"/></geometry></collision>
    <collision><origin xyz="0 0 0.316"/><geometry><sphere radius="0.08750000000000001"/></geometry></collision>
    <collision><origin xyz="0.0825 0 0.316"/><geometry><sphere radius="0.08750000000000001"/></geometry></collision>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0.316" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="0"/>
  </joint>
  <link name="panda_link4">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.08125"/></geometry></collision>
    <collision><origin xyz="-0.0825 0 0"/><geometry><sphere radius="0.08125"/></geometry></collision>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="0"/>
  </joint>
  <link name="panda_link5">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.08125"/></geometry></collision>
    <collision><origin xyz="0 0 0.096"/><geometry><sphere radius="0.08125"/></geometry></collision>
    <collision><origin xyz="0 0 0.192"/><geometry><sphere radius="0.08125"/></geometry></collision>
    <collision><origin xyz="0 0 0.28800000000000003"/><geometry><sphere radius="0.08125"/></geometry></collision>
    <collision><origin xyz="0 0 0.384"/><geometry><sphere radius="0.08125"/></geometry></collision>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0.384" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="0"/>
  </joint>
  <link name="panda_link6">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.075"/></geometry></collision>
    <collision><origin xyz="0.088 0 0"/><geometry><sphere radius="0.075"/></geometry></collision>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="0"/>
  </joint>
  <link name="panda_link7">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.0625"/></geometry></collision>
    <collision><origin xyz="0 0 0.0535"/><geometry><sphere radius="0.0625"/></geometry></collision>
    <collision><origin xyz="0 0 0.107"/><geometry><sphere radius="0.0625"/></geometry></collision>
  </link>
  <joint name="panda_flange_joint" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_flange"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_flange">
  </link>
</robot>
