<!-- PR2 box lifting: the scene around the robot (floor, table, 0.06 m cube, lights, camera).
     The PR2 arm and gripper come from the installed robosuite-models package and are
     attached to this scene at load time by envs/pr2_box.py; no robot model lives here. -->
<mujoco model="pr2_box">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" impratio="10">
    <flag multiccd="enable"/>
  </option>
  <visual>
    <global offwidth="640" offheight="640"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="256" height="256"/>
    <material name="floor_mat" texture="floor_tex" texrepeat="6 6" reflectance="0.1"/>
    <material name="table_mat" rgba="0.82 0.70 0.55 1"/>
    <material name="box_mat" rgba="0.85 0.15 0.1 1"/>
  </asset>
  <worldbody>
    <light name="light0" directional="true" pos="0 0 4" dir="0 0 -1" diffuse="0.7 0.7 0.7" specular="0.2 0.2 0.2"/>
    <geom name="floor0" type="plane" size="3 3 0.1" material="floor_mat"/>
    <!-- Table top at z = 0.635 m, its front edge 0.45 m in front of the robot's base. -->
    <body name="table0" pos="0.75 -0.15 0.3175">
      <geom name="table0" type="box" size="0.30 0.45 0.3175" material="table_mat" friction="1 0.005 0.0001"/>
    </body>
    <body name="object0" pos="0.67 -0.19 0.665">
      <freejoint name="object0:joint"/>
      <geom name="object0" type="box" size="0.03 0.03 0.03" mass="0.3" material="box_mat" condim="4" friction="1.5 0.01 0.0001"/>
      <site name="object0" pos="0 0 0" size="0.01" rgba="1 0 0 0"/>
    </body>
  </worldbody>
</mujoco>
