<!--
  Underwater scene for the X-rudder AUV: the vehicle (xauv.xml), a water look (blue gradient sky,
  fog that thickens with distance), a light, a seabed far below, and named cameras:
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
    <texture name="water" type="skybox" builtin="gradient" rgb1="0.12 0.42 0.58" rgb2="0.0 0.04 0.1"
             width="512" height="512"/>
    <texture name="seabed" type="2d" builtin="checker" rgb1="0.36 0.33 0.25" rgb2="0.31 0.29 0.22"
             width="256" height="256" mark="random" markrgb="0.45 0.42 0.33" random="0.05"/>
    <material name="seabed" texture="seabed" texrepeat="80 80" reflectance="0"/>
    <material name="surface" rgba="0.35 0.65 0.85 0.25"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 20" dir="0.2 0.3 -1" diffuse="0.6 0.65 0.7"
           specular="0.2 0.2 0.2" castshadow="false"/>
    <geom name="seabed" type="plane" pos="0 0 -60" size="600 600 0.1" material="seabed"
          contype="0" conaffinity="0"/>
    <geom name="surface" type="plane" pos="0 0 0" size="600 600 0.1" material="surface"
          contype="0" conaffinity="0" euler="3.14159265 0 0"/>
    <camera name="side" mode="fixed" pos="30 -45 -10" xyaxes="1 0 0 0 0 1" fovy="60"/>
  </worldbody>
</mujoco>
