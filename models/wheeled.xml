<!--
  A wheeled mobile robot of the factory floor, sized for cells of 0.5 m (the numeric
  "cell_size" below; sim/composition.py scales the geometry to a scenario's cell size).

  A free chassis (8 kg box, a bumper 0.56 of a cell wide) on four swerve modules: each
  module is a steering hinge (vertical axis) carrying a sphere wheel on a drive hinge.
  The wheels are the only geoms that touch the floor (contype 2; the floor and its patches
  have conaffinity 2), so the floor's friction decides the traction: a wheel that asks
  for more than mu * load slips. The motors are servos with torque limits: steering is
  a position servo (2 N m), driving a velocity servo (0.6 N m, about 17 N of traction
  per wheel on a dry floor before the limit) whose commands come from sim/wheeled.py's
  controller (it steers every module along the wheel's velocity in the chassis frame,
  drives to a minimum-jerk path to the target cell, settles at a cell centre and holds
  the heading at 0).

  The bumper collides with walls, shelves and the other robot like the gantry's.
-->
<mujoco model="wheeled_robot">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="wheeled">
      <default class="steer">
        <joint type="hinge" axis="0 0 1" damping="0.05" armature="0.002"/>
        <position kp="4" kv="0.15" forcerange="-2 2" ctrlrange="-12.6 12.6"/>
      </default>
      <default class="drive">
        <joint type="hinge" axis="0 1 0" damping="0.001" armature="0.0005"/>
        <velocity kv="0.6" forcerange="-0.6 0.6" ctrlrange="-60 60"/>
      </default>
      <default class="wheel">
        <geom type="sphere" size="0.035" mass="0.3" friction="1 0.005 0.0001" condim="3"
          contype="2" conaffinity="0" rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="hub">
        <geom type="cylinder" size="0.012 0.006" mass="0.1" contype="0" conaffinity="0"
          rgba="0.3 0.3 0.3 1"/>
      </default>
    </default>
  </default>

  <custom>
    <numeric name="cell_size" data="0.5"/>
  </custom>

  <asset>
    <material name="shell" rgba="0.95 0.55 0.1 1"/>
  </asset>

  <worldbody>
    <body name="base" pos="0 0 0.095" childclass="wheeled">
      <freejoint name="root"/>
      <geom name="chassis" type="box" size="0.1 0.1 0.02" pos="0 0 0.01" mass="8"
        material="shell" contype="0" conaffinity="0"/>
      <geom name="bumper" type="cylinder" size="0.14 0.02" pos="0 0 0.03" mass="0"
        material="shell" friction="0.5 0.005 0.0001"/>
      <geom name="nose" type="box" size="0.03 0.015 0.004" pos="0.09 0 0.054" mass="0"
        contype="0" conaffinity="0" rgba="1 1 1 1"/>
      <body name="module_ne" pos="0.08 0.08 -0.06">
        <joint name="steer_ne" class="steer"/>
        <geom class="hub"/>
        <body name="wheel_ne"><joint name="drive_ne" class="drive"/><geom class="wheel"/></body>
      </body>
      <body name="module_nw" pos="-0.08 0.08 -0.06">
        <joint name="steer_nw" class="steer"/>
        <geom class="hub"/>
        <body name="wheel_nw"><joint name="drive_nw" class="drive"/><geom class="wheel"/></body>
      </body>
      <body name="module_sw" pos="-0.08 -0.08 -0.06">
        <joint name="steer_sw" class="steer"/>
        <geom class="hub"/>
        <body name="wheel_sw"><joint name="drive_sw" class="drive"/><geom class="wheel"/></body>
      </body>
      <body name="module_se" pos="0.08 -0.08 -0.06">
        <joint name="steer_se" class="steer"/>
        <geom class="hub"/>
        <body name="wheel_se"><joint name="drive_se" class="drive"/><geom class="wheel"/></body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="steer_ne" joint="steer_ne" class="steer"/>
    <position name="steer_nw" joint="steer_nw" class="steer"/>
    <position name="steer_sw" joint="steer_sw" class="steer"/>
    <position name="steer_se" joint="steer_se" class="steer"/>
    <velocity name="drive_ne" joint="drive_ne" class="drive"/>
    <velocity name="drive_nw" joint="drive_nw" class="drive"/>
    <velocity name="drive_sw" joint="drive_sw" class="drive"/>
    <velocity name="drive_se" joint="drive_se" class="drive"/>
  </actuator>
</mujoco>
