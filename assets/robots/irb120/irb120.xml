<!-- ABB IRB-120 (6-DOF) from primitive geometry, MuJoCo Menagerie layout.
     Kinematics of docs/scenes.md#irb-120: joint origins (0,0,0), (0,0,0.290), (0,0,0.270),
     (0,0,0.070), (0.302,0,0), (0.072,0,0); axes z, y, y, x, y, x; flange at (0.374, 0, 0.630)
     in the zero pose. The drill (seed B §3.4) has the end-effector diameter d_ee = 2 ft at 15 %
     scale (0.0914 m); the tcp site sits at its tip, 0.085 m beyond the flange along the tool axis.
     Site frames: z is the tool axis (flange x). -->
<mujoco model="irb120">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="irb120">
      <joint damping="2" armature="0.05" frictionloss="0.1"/>
      <position kp="400" kv="20" inheritrange="1"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom group="3" density="800"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="irb_orange" rgba="0.93 0.45 0.12 1"/>
    <material name="irb_grey" rgba="0.25 0.25 0.27 1"/>
    <material name="drill_steel" rgba="0.75 0.77 0.80 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="irb120">
      <geom name="base_visual" class="visual" type="cylinder" size="0.085 0.04" pos="0 0 0.04"
        material="irb_grey"/>
      <geom name="base_collision" class="collision" type="cylinder" size="0.085 0.04"
        pos="0 0 0.04"/>
      <body name="link1">
        <joint name="joint1" axis="0 0 1" range="-2.87979 2.87979"/>
        <geom name="link1_visual" class="visual" type="cylinder" size="0.07 0.1" pos="0 0 0.19"
          material="irb_orange"/>
        <geom name="link1_collision" class="collision" type="cylinder" size="0.07 0.1"
          pos="0 0 0.19"/>
        <body name="link2" pos="0 0 0.29">
          <joint name="joint2" axis="0 1 0" range="-1.91986 1.91986"/>
          <geom name="link2_visual" class="visual" type="capsule" fromto="0 0 0 0 0 0.27"
            size="0.045" material="irb_orange"/>
          <geom name="link2_collision" class="collision" type="capsule" fromto="0 0 0 0 0 0.27"
            size="0.045"/>
          <body name="link3" pos="0 0 0.27">
            <joint name="joint3" axis="0 1 0" range="-1.91986 1.22173"/>
            <geom name="link3_visual" class="visual" type="capsule" fromto="-0.03 0 0.07 0 0 0.07"
              size="0.045" material="irb_orange"/>
            <geom name="link3_collision" class="collision" type="capsule"
              fromto="-0.03 0 0.07 0 0 0.07" size="0.045"/>
            <body name="link4" pos="0 0 0.07">
              <joint name="joint4" axis="1 0 0" range="-2.79253 2.79253"/>
              <geom name="link4_visual" class="visual" type="capsule" fromto="0.04 0 0 0.26 0 0"
                size="0.035" material="irb_orange"/>
              <geom name="link4_collision" class="collision" type="capsule"
                fromto="0.04 0 0 0.26 0 0" size="0.035"/>
              <body name="link5" pos="0.302 0 0">
                <joint name="joint5" axis="0 1 0" range="-2.0944 2.0944"/>
                <geom name="link5_visual" class="visual" type="capsule" fromto="0 -0.03 0 0 0.03 0"
                  size="0.028" material="irb_grey"/>
                <geom name="link5_collision" class="collision" type="capsule"
                  fromto="0 -0.03 0 0 0.03 0" size="0.028"/>
                <body name="link6" pos="0.072 0 0">
                  <joint name="joint6" axis="1 0 0" range="-6.98132 6.98132"/>
                  <site name="flange" quat="0.7071068 0 0.7071068 0" size="0.005"/>
                  <geom name="flange_visual" class="visual" type="cylinder" size="0.02 0.0025"
                    pos="0.0025 0 0" quat="0.7071068 0 0.7071068 0" material="irb_grey"/>
                  <geom name="drill_visual" class="visual" type="cylinder" size="0.0457 0.03"
                    pos="0.035 0 0" quat="0.7071068 0 0.7071068 0" material="drill_steel"/>
                  <geom name="drill_collision" class="collision" type="cylinder" size="0.0457 0.03"
                    pos="0.035 0 0" quat="0.7071068 0 0.7071068 0"/>
                  <geom name="bit_visual" class="visual" type="cylinder" size="0.004 0.01"
                    pos="0.075 0 0" quat="0.7071068 0 0.7071068 0" material="irb_grey"/>
                  <site name="tcp" pos="0.085 0 0" quat="0.7071068 0 0.7071068 0" size="0.004"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude name="base_link1" body1="base" body2="link1"/>
  </contact>

  <actuator>
    <position name="actuator1" class="irb120" joint="joint1"/>
    <position name="actuator2" class="irb120" joint="joint2"/>
    <position name="actuator3" class="irb120" joint="joint3"/>
    <position name="actuator4" class="irb120" joint="joint4"/>
    <position name="actuator5" class="irb120" joint="joint5"/>
    <position name="actuator6" class="irb120" joint="joint6"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0 0 0 1.5708 0" ctrl="0 0 0 0 1.5708 0"/>
  </keyframe>
</mujoco>
