<!--
  A differential-drive mobile robot of the factory floor, sized for cells of 0.5 m (the
  numeric "cell_size" below; sim/composition.py scales the geometry to a scenario's cell
  size).

  A free chassis (8 kg box, the same bumper as models/wheeled.xml) on two driven wheels on
  a common axle across the chassis (the chassis's y axis) and two ball casters fore and
  aft. It cannot move sideways: to go North or South from its heading East it turns on the
  spot, drives, and turns back (sim/diffdrive.py's controller). The wheels and casters are
  the only geoms that touch the floor (contype 2, like the swerve robot's), so the floor's
  friction decides the traction; the casters are spheres on ball joints that roll freely
  in every direction and carry part of the load. The drive motors are velocity servos with
  torque limits (0.6 N m, about 20 N of traction per wheel on a dry floor).

  The bumper collides with walls, shelves and the other robot like the other robots'.
-->
<mujoco model="diffdrive_robot">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="diffdrive">
      <default class="drive">
        <joint type="hinge" axis="0 1 0" damping="0.001" armature="0.0005"/>
        <velocity kv="0.6" forcerange="-0.6 0.6" ctrlrange="-60 60"/>
      </default>
      <default class="wheel">
        <geom type="sphere" size="0.035" mass="0.3" friction="1 0.005 0.0001" condim="3"
          contype="2" conaffinity="0" rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="caster">
        <joint type="ball" damping="0.0005" armature="0.0002"/>
        <geom type="sphere" size="0.035" mass="0.1" friction="1 0.005 0.0001" condim="3"
          contype="2" conaffinity="0" rgba="0.4 0.4 0.4 1"/>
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
    <body name="base" pos="0 0 0.095" childclass="diffdrive">
      <freejoint name="root"/>
      <geom name="chassis" type="box" size="0.1 0.1 0.02" pos="0 0 0.01" mass="8"
        material="shell" contype="0" conaffinity="0"/>
      <geom name="bumper" type="cylinder" size="0.14 0.02" pos="0 0 0.03" mass="0"
        material="shell" friction="0.5 0.005 0.0001"/>
      <geom name="nose" type="box" size="0.03 0.015 0.004" pos="0.09 0 0.054" mass="0"
        contype="0" conaffinity="0" rgba="1 1 1 1"/>
      <body name="wheel_left" pos="0 0.09 -0.06">
        <joint name="drive_left" class="drive"/>
        <geom class="wheel"/>
      </body>
      <body name="wheel_right" pos="0 -0.09 -0.06">
        <joint name="drive_right" class="drive"/>
        <geom class="wheel"/>
      </body>
      <body name="caster_front" pos="0.09 0 -0.06">
        <joint name="caster_front" class="caster"/>
        <geom class="caster"/>
      </body>
      <body name="caster_back" pos="-0.09 0 -0.06">
        <joint name="caster_back" class="caster"/>
        <geom class="caster"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="drive_left" joint="drive_left" class="drive"/>
    <velocity name="drive_right" joint="drive_right" class="drive"/>
  </actuator>
</mujoco>
