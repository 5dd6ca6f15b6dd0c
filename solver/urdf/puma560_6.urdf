<?xml version="1.0"?>
<!-- PUMA 560 with all six joints, written for armplan: the seed report's Eq. 1 for joints 1-3 and a spherical wrist (see solver/src/arm_presets.cpp). Collision spheres are armplan's puma560_6 preset model. -->
<robot name="puma560_6">
  <link name="base">
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0.672" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-2.792526803190927" upper="2.792526803190927" velocity="1.0" effort="0"/>
  </joint>
  <link name="link1">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.11"/></geometry></collision>
    <collision><origin xyz="0 -0.11685 0"/><geometry><sphere radius="0.11"/></geometry></collision>
    <collision><origin xyz="0 -0.2337 0"/><geometry><sphere radius="0.11"/></geometry></collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 -0.2337 0" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-2.356194490192345" upper="2.356194490192345" velocity="1.0" effort="0"/>
  </joint>
  <link name="link2">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.15"/></geometry></collision>
    <collision><origin xyz="0 0 0.14393333333333333"/><geometry><sphere radius="0.13333333333333333"/></geometry></collision>
    <collision><origin xyz="0 0 0.28786666666666666"/><geometry><sphere radius="0.11666666666666667"/></geometry></collision>
    <collision><origin xyz="0 0 0.4318"/><geometry><sphere radius="0.1"/></geometry></collision>
    <collision><origin xyz="0.01015 0.04185 0.4318"/><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.0203 0.0837 0.4318" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-2.356194490192345" upper="2.356194490192345" velocity="1.0" effort="0"/>
  </joint>
  <link name="link3">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.095"/></geometry></collision>
    <collision><origin xyz="0 0 0.08636"/><geometry><sphere radius="0.089"/></geometry></collision>
    <collision><origin xyz="0 0 0.17272"/><geometry><sphere radius="0.083"/></geometry></collision>
    <collision><origin xyz="0 0 0.25908000000000003"/><geometry><sphere radius="0.077"/></geometry></collision>
    <collision><origin xyz="0 0 0.34544"/><geometry><sphere radius="0.07100000000000001"/></geometry></collision>
    <collision><origin xyz="0 0 0.4318000000000001"/><geometry><sphere radius="0.065"/></geometry></collision>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 0.4318" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-1.9198621771937625" upper="2.9670597283903604" velocity="1.0" effort="0"/>
  </joint>
  <link name="link4">
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1.0 0"/>
    <limit lower="-1.7453292519943295" upper="1.7453292519943295" velocity="1.0" effort="0"/>
  </joint>
  <link name="link5">
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1.0"/>
    <limit lower="-4.642575810304916" upper="4.642575810304916" velocity="1.0" effort="0"/>
  </joint>
  <link name="link6">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0 0 0.05625"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link6"/>
    <child link="flange"/>
    <origin xyz="0 0 0.05625" rpy="0 0 0"/>
  </joint>
  <link name="flange">
  </link>
</robot>
