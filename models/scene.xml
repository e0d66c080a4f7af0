<!--
  Underwater scene for the X-rudder AUV: the vehicle (xauv.xml), a water look (blue gradient sky,
  fog that thickens with distance), a light, and cues of motion and depth for the videos:
    seabed       a 1 m grid at 30 m depth (the paper's paths run at 7-11 m; the 6-DOF plant's
                 case 5 sinks to 22 m);
    depth board  a vertical 1 m grid 12 m to port of the path (world y = +12, behind the vehicle
                 as the starboard cameras see it), from the surface to the seabed, whose lines
                 scroll past as the camera follows;
    staffs       a post every 10 m of x from x = -100 m, 0.8 m to port of the path, banded
                 red and white every 1 m of depth.
  All of them are visual only (no contacts, no mass). Named cameras:
    track  (in xauv.xml) follows the vehicle's centre of mass from the starboard side;
    chase  (in xauv.xml) behind and above the vehicle;
    side   fixed in the world, starboard view of the first 60 m of a run at 5-20 m depth.
  World frame is MuJoCo's z-up; the sea surface is z = 0, depth is -z.
-->
<mujoco model="xauv scene">
  <include file="xauv.xml"/>

  <statistic center="0 0 0" extent="2"/>

  <visual>
    <global offwidth="1920" offheight="1080" azimuth="90" elevation="-10"/>
    <headlight ambient="0.25 0.3 0.35" diffuse="0.45 0.5 0.55" specular="0.1 0.1 0.1"/>
    <map fogstart="4" fogend="40" znear="0.01" zfar="300"/>
    <rgba fog="0.04 0.22 0.34 1" haze="0.1 0.35 0.5 1"/>
    <quality shadowsize="2048"/>
  </visual>

  <asset>
    <!-- 128 px a face: a smooth gradient needs no more, and MuJoCo builds the six faces at every
         compile (at 512 px they were 95 % of the model's compile time, 20 ms of each episode). -->
    <texture name="water" type="skybox" builtin="gradient" rgb1="0.12 0.42 0.58" rgb2="0.0 0.04 0.1"
             width="128" height="128"/>
    <!-- 2x2 checker cells with edges drawn: texuniform repeats it 2 times per metre, so the grid lines are 1 m apart. -->
    <texture name="grid" type="2d" builtin="checker" rgb1="0.1 0.3 0.4" rgb2="0.09 0.27 0.37"
             mark="edge" markrgb="0.45 0.65 0.75" width="128" height="128"/>
    <material name="seabed" texture="grid" texuniform="true" texrepeat="2 2" reflectance="0"/>
    <material name="depth_board" texture="grid" texuniform="true" texrepeat="2 2" reflectance="0"/>
    <!-- assets/staff.png: its upper half red, its lower half white (16 x 16 pixels). -->
    <texture name="staff" type="2d" file="assets/staff.png"/>
    <material name="staff" texture="staff" texuniform="true" texrepeat="1 1" emission="0.2"/>
    <material name="surface" rgba="0.35 0.65 0.85 0.25"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 20" dir="0.2 0.3 -1" diffuse="0.6 0.65 0.7"
           specular="0.2 0.2 0.2" castshadow="false"/>
    <!-- A plane costs a frame a lot on a software renderer whatever its size (benchmarks/
         bench_render.py): one seabed, near enough to be seen through the fog. -->
    <geom name="seabed" type="plane" pos="300 0 -30" size="400 60 20" material="seabed"
          contype="0" conaffinity="0"/>
    <!-- The board faces the starboard cameras (its normal is world -y); 700 m long, 30 m deep. -->
    <geom name="depth_board" type="plane" pos="300 12 -15" size="400 15 5" euler="1.5707963 0 0"
          material="depth_board" contype="0" conaffinity="0"/>
    <!-- Depth staffs along the path: a 12 cm post every 10 m of x, 0.8 m to port of the path plane
         (just behind the vehicle as the starboard cameras see it, so their bands read as the
         vehicle's depth), from the surface to the seabed, banded every 1 m like a surveyor's staff. -->
    <replicate count="71" offset="10 0 0">
      <!-- A plane facing the starboard cameras: 2D textures map onto planes by the metre (texuniform). -->
      <geom name="staff" type="plane" pos="-100 0.8 -15" size="0.06 15 1" euler="1.5707963 0 0"
            material="staff" contype="0" conaffinity="0"/>
    </replicate>
    <geom name="surface" type="plane" pos="0 0 0" size="600 600 0.1" material="surface"
          contype="0" conaffinity="0" euler="3.14159265 0 0"/>
    <camera name="side" mode="fixed" pos="30 -45 -10" xyaxes="1 0 0 0 0 1" fovy="60"/>
  </worldbody>
</mujoco>
