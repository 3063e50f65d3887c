<!-- Shared cell template: options, visual settings, floor, lights. Scene builders
     (envs/*/scene.py) load it with mujoco.MjSpec and attach robots and fixtures in memory. -->
<mujoco model="cell">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <!-- Issue 17: tuned for software GL (Mesa llvmpipe). No multisampling (offsamples was 4)
         and no floor reflection (the floor material's reflectance was 0.05, a second pass of
         the whole cell) take a 640x480 frame from ~440 to ~110 ms; the key light keeps its
         shadows (a 1024 px map, was 2048). Coarser round geoms (16 slices x 8 stacks, were
         28 x 16: every pass draws them) save another ~20 %. The off-screen buffer is the
         default 640x480 frame; make_renderer enlarges it for bigger pictures. -->
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="1024" offsamples="0" numslices="16" numstacks="8"/>
  </visual>
  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.35 0.45 0.6" rgb2="0 0 0"
      width="256" height="256"/>
    <texture name="floor_grid" type="2d" builtin="checker" rgb1="0.32 0.34 0.36"
      rgb2="0.26 0.28 0.30" width="300" height="300" mark="edge" markrgb="0.4 0.4 0.4"/>
    <material name="floor" texture="floor_grid" texrepeat="5 5" texuniform="true"
      reflectance="0"/>
    <material name="fixture_aluminium" rgba="0.78 0.80 0.83 1"/>
    <material name="fixture_dark" rgba="0.35 0.37 0.40 1"/>
    <material name="shield" rgba="0.70 0.85 0.95 0.15"/>
    <material name="part_wood" rgba="0.80 0.62 0.40 1"/>
    <material name="obstacle" rgba="0.55 0.20 0.20 1"/>
    <material name="hole_marker" rgba="0.1 0.1 0.1 1"/>
  </asset>
  <worldbody>
    <light name="key_light" pos="0 -1.5 3.0" dir="0 0.5 -1" directional="true"
      diffuse="0.6 0.6 0.6" castshadow="true"/>
    <light name="fill_light" pos="0 1.5 3.0" dir="0 -0.5 -1" directional="true"
      diffuse="0.3 0.3 0.3" castshadow="false"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor"/>
  </worldbody>
</mujoco>
