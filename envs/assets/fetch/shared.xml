<!-- Defaults shared by the four Fetch tasks. Numbers follow shared/research/fetch_envs.md §5.1. -->
<mujoco>
  <compiler angle="radian" coordinate="local"/>
  <option timestep="0.002">
    <flag warmstart="enable"/>
  </option>
  <visual>
    <map fogstart="3" fogend="5" force="0.1" znear="0.01"/>
    <quality shadowsize="2048"/>
  </visual>
  <asset>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.25 0.26 0.28" rgb2="0.3 0.31 0.33"
             width="256" height="256"/>
    <material name="floor_mat" texture="floor_tex" texrepeat="8 8" reflectance="0.1"/>
    <material name="table_mat" rgba="0.93 0.93 0.93 1" specular="0.2"/>
    <material name="block_mat" rgba="0.2 0.5 0.9 1" specular="0.3"/>
    <material name="robot0:base_mat" rgba="0.35 0.35 0.36 1" specular="0.3"/>
    <material name="robot0:arm_mat" rgba="0.85 0.85 0.86 1" specular="0.5"/>
    <material name="robot0:blue_mat" rgba="0.09 0.33 0.6 1" specular="0.5"/>
    <material name="robot0:gripper_mat" rgba="0.36 0.36 0.36 1" specular="0.7"/>
  </asset>
  <default>
    <!-- every robot body -->
    <default class="robot0:fetch">
      <geom margin="0.001" solref="0.01 1" solimp="0.99 0.99 0.01" contype="1" conaffinity="0"
            material="robot0:arm_mat"/>
      <joint armature="1" damping="50" frictionloss="0" stiffness="0"/>
      <!-- body shells of the mobile base, torso and head: seen, not collided with -->
      <default class="robot0:shell">
        <geom contype="0" conaffinity="0" material="robot0:base_mat"/>
      </default>
      <!-- the two fingers -->
      <default class="robot0:fetchGripper">
        <geom type="box" condim="4" margin="0.001" material="robot0:gripper_mat"/>
        <joint type="slide" limited="true" armature="100" damping="1000"
               solimplimit="0.99 0.999 0.01" solreflimit="0.01 1"/>
      </default>
    </default>
  </default>
  <!-- the mocap pulls gripper_link onto its own frame; relpose identity (MuJoCo 2.2.2 layout:
       anchor 3, relpos 3, relquat 4, torquescale 1; the env also writes it at setup) -->
  <equality>
    <weld name="robot0:mocap_weld" body1="robot0:mocap" body2="robot0:gripper_link"
          relpose="0 0 0 1 0 0 0" solref="0.02 1" solimp="0.9 0.95 0.001"/>
  </equality>
</mujoco>
