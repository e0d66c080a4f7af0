<!--
  X-rudder REMUS-100 AUV (Xia et al. 2020, Table 1; Prestero 2001). The vehicle is described once,
  here. xauv_mj.physics.load_physics derives the two mechanical configurations from it in code:
    free:   this file's free joint (6 DOF);
    planar: the free joint replaced by slide x, slide depth and hinge pitch (the paper's 3 DOF).
  load_physics also rewrites the mass properties, fin placement, servo gains, gravity and timestep
  from xauv_mj.params, so the numbers below are the defaults, kept equal to params (tests check).

  Frames: MuJoCo world and body axes are x forward, y left, z up. The hull body origin is the
  centre of buoyancy (CB). Hydrodynamics, buoyancy and the added mass are applied in Python every
  physics step (xauv_mj.hydrodynamics); MuJoCo supplies rigid-body inertia, Coriolis and weight.
-->
<mujoco model="xauv">
  <compiler autolimits="true" angle="radian" meshdir="assets"/>

  <!-- Euler with the exact per-step added-mass solve (mujoco.md); contacts are not modelled.
       gravity = W / m = 299 N / 30.48 kg so that MuJoCo's weight is Table 1's W exactly. -->
  <option timestep="0.005" integrator="Euler" gravity="0 0 -9.809711286" density="0" viscosity="0">
    <flag contact="disable"/>
  </option>

  <asset>
    <mesh name="hull" file="hull.obj"/>
    <material name="hull" rgba="0.95 0.75 0.15 1" specular="0.4" shininess="0.4"/>
    <material name="fin" rgba="0.15 0.15 0.18 1" specular="0.2"/>
    <material name="propeller" rgba="0.3 0.3 0.32 1" specular="0.6"/>
    <material name="marker" rgba="0.9 0.1 0.1 1"/>
  </asset>

  <default>
    <default class="xauv">
      <geom contype="0" conaffinity="0" group="2"/>
      <site group="4" size="0.006" rgba="0.9 0.1 0.1 1"/>
      <default class="fin">
        <!-- Fin i: body y axis is its outward radial axis; hinge sign sigma_i of FinGeometry. -->
        <joint type="hinge" range="-0.5235987756 0.5235987756" damping="0" armature="0"/>
        <geom type="box" size="0.03735 0.0425 0.004482" pos="0 0.0425 0" material="fin"/>
        <!-- Position servo: kp, kv give about 60 rad/s, damping ratio 1 for a 0.1 kg fin (see ActuatorParams). -->
        <position kp="0.168" kv="0.0056" ctrlrange="-0.5235987756 0.5235987756"/>
      </default>
      <default class="thruster">
        <motor ctrlrange="-6.48 6.48" gear="1 0 0 0 0 0"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="hull" childclass="xauv">
      <freejoint name="root"/>
      <!-- Hull without fins: total 30.48 kg with CG 0.0196 m below the CB and I = diag(0.177,
           3.45, 3.45) kg m^2 about the CB once the four fins are added (set in code). -->
      <inertial pos="0.00848404 0 -0.0198606" mass="30.08"
                fullinertia="0.161933 3.27137 3.28323 0 -0.00506843 0"/>
      <geom name="hull" type="mesh" mesh="hull" material="hull"/>
      <geom name="propeller_hub" type="cylinder" size="0.012 0.02" pos="-0.735 0 0" euler="0 1.5707963 0"
            material="propeller"/>
      <geom name="propeller_blade_a" type="box" size="0.004 0.055 0.008" pos="-0.745 0 0" material="propeller"/>
      <geom name="propeller_blade_b" type="box" size="0.004 0.008 0.055" pos="-0.745 0 0" material="propeller"/>
      <site name="cb" pos="0 0 0"/>
      <site name="cg" pos="0 0 -0.0196"/>
      <site name="thrust" pos="-0.72 0 0"/>
      <camera name="track" mode="trackcom" pos="0 -4 0.6" xyaxes="1 0 0 0 0.15 1" fovy="45"/>
      <camera name="chase" mode="track" pos="-3 -1.2 0.9" xyaxes="0.371 -0.928 0 0.2 0.08 1" fovy="50"/>

      <!-- Fins at x = -0.638 m, roll angles 45/135/225/315 deg from starboard toward down (paper
           frame): 1 lower starboard, 2 lower port, 3 upper port, 4 upper starboard. -->
      <body name="fin1" pos="-0.638 -0.0325269 -0.0325269" quat="-0.382683432 0.923879533 0 0">
        <joint name="fin1" class="fin" axis="0 1 0"/>
        <inertial pos="0 0.04 0" mass="0.1" diaginertia="6.0883e-05 4.7172e-05 1.06712e-04"/>
        <geom name="fin1" class="fin"/>
        <site name="fin1" pos="0 0.04 0"/>
      </body>
      <body name="fin2" pos="-0.638 0.0325269 -0.0325269" quat="-0.923879533 0.382683432 0 0">
        <joint name="fin2" class="fin" axis="0 1 0"/>
        <inertial pos="0 0.04 0" mass="0.1" diaginertia="6.0883e-05 4.7172e-05 1.06712e-04"/>
        <geom name="fin2" class="fin"/>
        <site name="fin2" pos="0 0.04 0"/>
      </body>
      <body name="fin3" pos="-0.638 0.0325269 0.0325269" quat="-0.923879533 -0.382683432 0 0">
        <joint name="fin3" class="fin" axis="0 -1 0"/>
        <inertial pos="0 0.04 0" mass="0.1" diaginertia="6.0883e-05 4.7172e-05 1.06712e-04"/>
        <geom name="fin3" class="fin"/>
        <site name="fin3" pos="0 0.04 0"/>
      </body>
      <body name="fin4" pos="-0.638 -0.0325269 0.0325269" quat="-0.382683432 -0.923879533 0 0">
        <joint name="fin4" class="fin" axis="0 -1 0"/>
        <inertial pos="0 0.04 0" mass="0.1" diaginertia="6.0883e-05 4.7172e-05 1.06712e-04"/>
        <geom name="fin4" class="fin"/>
        <site name="fin4" pos="0 0.04 0"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- ctrl order: [thrust (N), fin1..fin4 (rad)]. -->
    <motor name="thrust" class="thruster" site="thrust"/>
    <position name="fin1" class="fin" joint="fin1"/>
    <position name="fin2" class="fin" joint="fin2"/>
    <position name="fin3" class="fin" joint="fin3"/>
    <position name="fin4" class="fin" joint="fin4"/>
  </actuator>

</mujoco>
