<!--
  One mobile robot of the factory floor, sized for cells of 0.5 m (the numeric
  "cell_size" below; sim/physics.py scales the geometry to a scenario's cell size).

  The base is holonomic: two slide joints (x east, y north) and a yaw hinge. A grid action
  is a straight move to a neighbouring cell centre, so a holonomic base executes every
  action in the same time with no turning in place (a differential drive would need a
  separate time model for turns). The yaw hinge is held at 0 by a weak, force-limited
  heading controller; contacts with walls, shelves or the other robot may twist the base.

  Each axis is driven by a PD pair: a position actuator (kp) and a velocity actuator (kv)
  whose controls are the reference position and velocity of the path the grid controller
  plans; the joint's actuatorfrcrange clamps their sum (the motor force limit). Positions
  are displacements from the pose where the robot is attached (its home cell centre).

  The base does not touch the floor (the slide joints carry it, like a planar gantry
  abstraction of omni wheels); joint damping stands in for rolling resistance. Its bumper
  (a vertical capsule, 0.6 of a cell wide) collides with walls, shelves and other robots:
  robots in neighbouring cell centres are 0.4 cell apart, in the same or swapping cells
  they touch.
-->
<mujoco model="grid_robot">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.005" integrator="implicitfast"/>

  <default>
    <default class="grid_robot">
      <joint damping="2" armature="0.01"/>
      <default class="planar">
        <joint type="slide" actuatorfrcrange="-100 100"/>
      </default>
      <default class="heading">
        <joint type="hinge" axis="0 0 1" damping="1" actuatorfrcrange="-8 8"/>
      </default>
      <!-- actuator shortcuts share one default per class: one class per actuator kind -->
      <default class="drive">
        <position kp="2000" ctrlrange="-20 20"/>
      </default>
      <default class="drive_damping">
        <velocity kv="250" ctrlrange="-3 3"/>
      </default>
      <default class="steer">
        <position kp="40" ctrlrange="-3.1416 3.1416"/>
      </default>
      <default class="steer_damping">
        <velocity kv="4" ctrlrange="-2 2"/>
      </default>
      <default class="visual">
        <geom type="cylinder" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <geom type="capsule" group="3" density="0" friction="0.5 0.005 0.0001"
          solref="0.01 1" solimp="0.95 0.99 0.002"/>
      </default>
    </default>
  </default>

  <custom>
    <numeric name="cell_size" data="0.5"/>
  </custom>

  <asset>
    <material name="shell" rgba="0.95 0.55 0.1 1"/>
    <material name="bumper" rgba="0.15 0.15 0.15 1"/>
    <material name="front" rgba="1 1 1 1"/>
  </asset>

  <worldbody>
    <body name="base" pos="0 0 0.21" childclass="grid_robot">
      <inertial pos="0 0 0" mass="8" diaginertia="0.072 0.072 0.09"/>
      <joint name="x" class="planar" axis="1 0 0"/>
      <joint name="y" class="planar" axis="0 1 0"/>
      <joint name="yaw" class="heading"/>
      <geom name="shell" class="visual" size="0.15 0.1" material="shell"/>
      <geom name="skirt" class="visual" size="0.152 0.02" pos="0 0 -0.09" material="bumper"/>
      <geom name="front" class="visual" type="box" size="0.03 0.02 0.005" pos="0.1 0 0.1"
        material="front"/>
      <geom name="bumper" class="collision" size="0.15 0.05"/>
    </body>
  </worldbody>

  <actuator>
    <position name="x" class="drive" joint="x"/>
    <position name="y" class="drive" joint="y"/>
    <position name="yaw" class="steer" joint="yaw"/>
    <velocity name="x_vel" class="drive_damping" joint="x"/>
    <velocity name="y_vel" class="drive_damping" joint="y"/>
    <velocity name="yaw_vel" class="steer_damping" joint="yaw"/>
  </actuator>
</mujoco>
