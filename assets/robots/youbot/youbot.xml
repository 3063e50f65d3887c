<!-- KUKA youBot (seed A §V) from primitive geometry, MuJoCo Menagerie layout.
     docs/scenes.md#youbot: base box 0.570 x 0.360 x 0.100 m on planar joints (slide x, slide y,
     hinge z); arm mount at (0.143, 0, 0.046) on the base; five revolute joints with effective
     links 0.155, 0.135, 0.130 m (youbot_description values); two-finger parallel gripper with a
     23 mm total stroke. Zero pose is the "candle" (arm straight up). The tcp site sits between
     the finger pads, 0.130 m from joint 4; its z is the approach axis and its y the closing
     axis. -->
<mujoco model="youbot">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="youbot">
      <joint damping="5" armature="0.05" frictionloss="0.1"/>
      <position kp="300" kv="30" inheritrange="1"/>
      <default class="finger">
        <joint type="slide" damping="2" range="0 0.0115"/>
        <position kp="200" kv="10" inheritrange="1"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom group="3" density="600"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="youbot_orange" rgba="0.95 0.55 0.10 1"/>
    <material name="youbot_dark" rgba="0.15 0.15 0.17 1"/>
    <material name="youbot_metal" rgba="0.70 0.72 0.75 1"/>
  </asset>

  <worldbody>
    <body name="base_link" pos="0 0 0.084" childclass="youbot">
      <joint name="base_x" type="slide" axis="1 0 0" damping="50"/>
      <joint name="base_y" type="slide" axis="0 1 0" damping="50"/>
      <joint name="base_yaw" type="hinge" axis="0 0 1" damping="20"/>
      <geom name="base_visual" class="visual" type="box" size="0.285 0.18 0.05"
        material="youbot_orange"/>
      <geom name="base_collision" class="collision" type="box" size="0.285 0.18 0.05"/>
      <geom name="wheel_fl" class="visual" type="cylinder" size="0.05 0.025"
        pos="0.228 0.158 -0.034" quat="0.7071068 0.7071068 0 0" material="youbot_dark"/>
      <geom name="wheel_fr" class="visual" type="cylinder" size="0.05 0.025"
        pos="0.228 -0.158 -0.034" quat="0.7071068 0.7071068 0 0" material="youbot_dark"/>
      <geom name="wheel_rl" class="visual" type="cylinder" size="0.05 0.025"
        pos="-0.228 0.158 -0.034" quat="0.7071068 0.7071068 0 0" material="youbot_dark"/>
      <geom name="wheel_rr" class="visual" type="cylinder" size="0.05 0.025"
        pos="-0.228 -0.158 -0.034" quat="0.7071068 0.7071068 0 0" material="youbot_dark"/>
      <body name="arm_link_0" pos="0.143 0 0.046">
        <geom name="arm_link_0_visual" class="visual" type="cylinder" size="0.06 0.03"
          pos="0 0 0.03" material="youbot_dark"/>
        <body name="arm_link_1" pos="0.024 0 0.096">
          <joint name="arm_joint_1" axis="0 0 1" range="-2.9496 2.9496"/>
          <geom name="arm_link_1_visual" class="visual" type="cylinder" size="0.05 0.03"
            pos="0 0 -0.03" material="youbot_orange"/>
          <geom name="arm_link_1_collision" class="collision" type="cylinder" size="0.05 0.03"
            pos="0 0 -0.03"/>
          <body name="arm_link_2" pos="0.033 0 0.019">
            <joint name="arm_joint_2" axis="0 1 0" range="-1.1345 1.5708"/>
            <geom name="arm_link_2_visual" class="visual" type="capsule"
              fromto="0 0 0 0 0 0.155" size="0.035" material="youbot_orange"/>
            <geom name="arm_link_2_collision" class="collision" type="capsule"
              fromto="0 0 0.035 0 0 0.155" size="0.035"/>
            <body name="arm_link_3" pos="0 0 0.155">
              <joint name="arm_joint_3" axis="0 1 0" range="-2.6354 2.5482"/>
              <geom name="arm_link_3_visual" class="visual" type="capsule"
                fromto="0 0 0 0 0 0.135" size="0.03" material="youbot_orange"/>
              <geom name="arm_link_3_collision" class="collision" type="capsule"
                fromto="0 0 0.03 0 0 0.135" size="0.03"/>
              <body name="arm_link_4" pos="0 0 0.135">
                <joint name="arm_joint_4" axis="0 1 0" range="-1.789 1.789"/>
                <geom name="arm_link_4_visual" class="visual" type="capsule"
                  fromto="0 0 0 0 0 0.05" size="0.028" material="youbot_orange"/>
                <geom name="arm_link_4_collision" class="collision" type="capsule"
                  fromto="0 0 0.028 0 0 0.05" size="0.028"/>
                <body name="arm_link_5" pos="0 0 0.06">
                  <joint name="arm_joint_5" axis="0 0 1" range="-2.9234 2.9234"/>
                  <geom name="palm_visual" class="visual" type="box" size="0.02 0.035 0.0125"
                    pos="0 0 0.0075" material="youbot_dark"/>
                  <geom name="palm_collision" class="collision" type="box"
                    size="0.02 0.035 0.0125" pos="0 0 0.0075"/>
                  <site name="tcp" pos="0 0 0.07" size="0.004"/>
                  <body name="finger_left" pos="0 0 0">
                    <joint name="finger_left_joint" class="finger" axis="0 1 0"/>
                    <geom name="finger_left_visual" class="visual" type="box"
                      size="0.01 0.004 0.025" pos="0 0.004 0.07" material="youbot_metal"/>
                    <geom name="finger_left_collision" class="collision" type="box"
                      size="0.01 0.004 0.025" pos="0 0.004 0.07"/>
                  </body>
                  <body name="finger_right" pos="0 0 0">
                    <joint name="finger_right_joint" class="finger" axis="0 -1 0"/>
                    <geom name="finger_right_visual" class="visual" type="box"
                      size="0.01 0.004 0.025" pos="0 -0.004 0.07" material="youbot_metal"/>
                    <geom name="finger_right_collision" class="collision" type="box"
                      size="0.01 0.004 0.025" pos="0 -0.004 0.07"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude name="base_arm_link_1" body1="base_link" body2="arm_link_1"/>
  </contact>

  <actuator>
    <position name="base_x" class="youbot" joint="base_x" kp="2000" kv="400" ctrlrange="-10 10"/>
    <position name="base_y" class="youbot" joint="base_y" kp="2000" kv="400" ctrlrange="-10 10"/>
    <position name="base_yaw" class="youbot" joint="base_yaw" kp="500" kv="100"
      ctrlrange="-6.2832 6.2832"/>
    <position name="arm_joint_1" class="youbot" joint="arm_joint_1"/>
    <position name="arm_joint_2" class="youbot" joint="arm_joint_2"/>
    <position name="arm_joint_3" class="youbot" joint="arm_joint_3"/>
    <position name="arm_joint_4" class="youbot" joint="arm_joint_4"/>
    <position name="arm_joint_5" class="youbot" joint="arm_joint_5"/>
    <position name="finger_left" class="finger" joint="finger_left_joint"/>
    <position name="finger_right" class="finger" joint="finger_right_joint"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0 0 0 0.6 1.2 1.0 0 0.0115 0.0115"
      ctrl="0 0 0 0 0.6 1.2 1.0 0 0.0115 0.0115"/>
  </keyframe>
</mujoco>
