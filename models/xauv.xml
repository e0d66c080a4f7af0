<!--
  X-rudder REMUS-100 AUV (Xia et al. 2020, Table 1; Prestero 2001): the vehicle, described once.
  See models/README.md for where every value comes from. In short:

  * Set in code from xauv_mj/vehicle/params.py (Table 1 values that the paper ODE and the
    controller also use, and that experiments perturb), so this file carries no copy of them:
    the hull's mass, centre of mass and inertia (Table 1's m, CG and I about the CB less the four
    fins below), gravity (W / m, so that the weight is W), and the thrust and fin limits (the
    ctrlranges and the hinge ranges, Remark 1). Buoyancy B acts from Python with the rest of the
    hydrodynamics.
  * Everything else is simulated as written here: the fins' placement, mass and inertia, the
    servo gains, the timestep, the sites, sensors and visuals.

  xauv_mj.vehicle.physics.build_spec derives the two mechanical variants:
    free:   this file's free joint (6 DOF) and keyframe;
    planar: the free joint replaced by slide x, slide depth and hinge pitch (the paper's 3 DOF),
            with its own keyframe added in code.

  Frames: MuJoCo world and body axes are x forward, y left, z up. The hull body origin is the
  centre of buoyancy (CB). Hydrodynamics, buoyancy and the added mass are applied in Python every
  physics step (xauv_mj/vehicle/hydrodynamics.py); MuJoCo supplies rigid-body inertia, Coriolis
  and weight. Without Python (python -m mujoco.viewer) the hull's inertia comes from its geoms.
-->
<mujoco model="xauv">
  <compiler autolimits="true" angle="radian" meshdir="assets"/>

  <!-- Euler read as leapfrog with the exact per-step added-mass solve (docs/stepping.md): 0.005 s
       is 4 steps per 0.02 s control step; the fin servos need 0.0075 s or less. Contacts are not
       modelled. Gravity is set in code to W / m (params.py). -->
  <option timestep="0.005" integrator="Euler" density="0" viscosity="0">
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
        <!-- Fin i: body y axis is its outward radial axis; hinge sign sigma_i (docs/vehicle.md).
             The hinge range is Table 1's fin limit, set in code. -->
        <joint type="hinge" damping="0" armature="0"/>
        <!-- NACA 0012 fin of chord 0.0747 m and span 0.085 m (root radius 0.046 m, tip 0.131 m). -->
        <geom type="box" size="0.03735 0.0425 0.004482" pos="0 0.0425 0" material="fin"/>
        <!-- Position servo on the hinge: with the fin's hinge inertia 4.717e-5 kg m^2, kp and kv
             give omega_n = 60 rad/s and damping ratio 0.99 (docs/vehicle.md, fin servo).
             The ctrlrange is Table 1's fin limit, set in code. -->
        <position kp="0.168" kv="0.0056"/>
      </default>
      <default class="thruster">
        <!-- ctrl is the thrust in newtons; the ctrlrange is Table 1's limit, set in code. -->
        <motor gear="1 0 0 0 0 0"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="hull" childclass="xauv">
      <freejoint name="root"/>
      <!-- No inertial here: build_spec sets the hull's mass, centre of mass and inertia so that
           hull plus fins has Table 1's m, CG and I about the CB (params.py). -->
      <geom name="hull" type="mesh" mesh="hull" material="hull"/>
      <geom name="propeller_hub" type="cylinder" size="0.012 0.02" pos="-0.735 0 0" euler="0 1.5707963 0"
            material="propeller"/>
      <geom name="propeller_blade_a" type="box" size="0.004 0.055 0.008" pos="-0.745 0 0" material="propeller"/>
      <geom name="propeller_blade_b" type="box" size="0.004 0.008 0.055" pos="-0.745 0 0" material="propeller"/>
      <site name="cb" pos="0 0 0"/>
      <site name="cg" pos="0 0 -0.0196"/>
      <site name="thrust" pos="-0.72 0 0"/>
      <!-- Sensor sites: an IMU at the CB in hull axes, a DVL under the mid-body. -->
      <site name="imu" pos="0 0 0"/>
      <site name="dvl" pos="0.1 0 -0.09"/>
      <camera name="track" mode="trackcom" pos="0 -4 0.6" xyaxes="1 0 0 0 0.15 1" fovy="45"/>
      <camera name="chase" mode="track" pos="-3 -1.2 0.9" xyaxes="0.371 -0.928 0 0.2 0.08 1" fovy="50"/>

      <!-- Fins: hinge posts at x = -0.638 m on the hull radius 0.046 m, at roll angles 45/135/225/315
           deg from starboard toward down (paper frame): 1 lower starboard, 2 lower port, 3 upper
           port, 4 upper starboard. Each body's y axis is the fin's outward radial axis (a rotation
           of phi + pi about x). A fin is a 0.1 kg NACA 0012 plate with its centre of mass on the
           hinge at the area centroid (radius 0.086 m), so hull translation does not torque the
           hinge; its inertia is that of the plate, m / 12 (s^2 + t^2, c^2 + t^2, c^2 + s^2).
           Numbers are written to full double precision: they are the simulated ones. -->
      <body name="fin1" pos="-0.638 -0.03252691193458119 -0.03252691193458118" quat="-0.3826834323650897 0.9238795325112867 0 0">
        <joint name="fin1" class="fin" axis="0 1 0"/>
        <inertial pos="0 0.039999999999999994 0" mass="0.1"
                  diaginertia="6.087794413333334e-05 4.71703608e-05 0.00010670908333333334"/>
        <geom name="fin1" class="fin"/>
        <site name="fin1" pos="0 0.039999999999999994 0"/>
      </body>
      <body name="fin2" pos="-0.638 0.03252691193458118 -0.03252691193458119" quat="-0.9238795325112867 0.3826834323650899 0 0">
        <joint name="fin2" class="fin" axis="0 1 0"/>
        <inertial pos="0 0.039999999999999994 0" mass="0.1"
                  diaginertia="6.087794413333334e-05 4.71703608e-05 0.00010670908333333334"/>
        <geom name="fin2" class="fin"/>
        <site name="fin2" pos="0 0.039999999999999994 0"/>
      </body>
      <body name="fin3" pos="-0.638 0.032526911934581196 0.03252691193458118" quat="-0.9238795325112868 -0.38268343236508967 0 0">
        <joint name="fin3" class="fin" axis="0 -1 0"/>
        <inertial pos="0 0.039999999999999994 0" mass="0.1"
                  diaginertia="6.087794413333334e-05 4.71703608e-05 0.00010670908333333334"/>
        <geom name="fin3" class="fin"/>
        <site name="fin3" pos="0 0.039999999999999994 0"/>
      </body>
      <body name="fin4" pos="-0.638 -0.032526911934581175 0.032526911934581196" quat="-0.38268343236509034 -0.9238795325112865 0 0">
        <joint name="fin4" class="fin" axis="0 -1 0"/>
        <inertial pos="0 0.039999999999999994 0" mass="0.1"
                  diaginertia="6.087794413333334e-05 4.71703608e-05 0.00010670908333333334"/>
        <geom name="fin4" class="fin"/>
        <site name="fin4" pos="0 0.039999999999999994 0"/>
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

  <!-- Sensors for the observation models of later issues; they do not act on the dynamics. -->
  <sensor>
    <gyro name="gyro" site="imu"/>
    <framequat name="orientation" objtype="site" objname="imu"/>
    <velocimeter name="dvl" site="dvl"/>
    <jointpos name="fin1" joint="fin1"/>
    <jointpos name="fin2" joint="fin2"/>
    <jointpos name="fin3" joint="fin3"/>
    <jointpos name="fin4" joint="fin4"/>
  </sensor>

  <!-- The free variant's start: at rest, level, 10 m deep (qpos: x y z, quaternion, fins). The
       planar variant replaces it in code with the same state in its own joints. -->
  <keyframe>
    <key name="rest" qpos="0 0 -10 1 0 0 0 0 0 0 0"/>
  </keyframe>

</mujoco>
