<!--
  The robot alone on a plain floor, for viewing (python -m mujoco.viewer models/scene.xml).
  Scenario floors (cells, walls, hazards, shelves, two robots) are composed in code by
  sim/physics.py with mujoco.MjSpec.
-->
<mujoco model="grid_robot scene">
  <include file="robot.xml"/>

  <statistic center="0 0 0.2" extent="1.5"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="120" elevation="-25"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
      height="3072"/>
    <texture type="2d" name="cells" builtin="checker" mark="edge" rgb1="0.55 0.55 0.55"
      rgb2="0.45 0.45 0.45" markrgb="0.3 0.3 0.3" width="300" height="300"/>
    <material name="cells" texture="cells" texuniform="true" texrepeat="1 1"/>
  </asset>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- texrepeat 1 per metre with a 2x2 checker: one square per 0.5 m cell -->
    <geom name="floor" size="0 0 0.05" type="plane" material="cells" contype="0"
      conaffinity="0"/>
  </worldbody>
</mujoco>
