<!-- The Fetch mobile manipulator written from primitives (capsules, boxes, cylinders).
     Kinematic chain, joint parameters and inertials follow shared/research/fetch_envs.md §5.3;
     collision shapes are fitted to the measured extents of the original meshes.
     Choices of ours, each stated in docs/architecture.md:
       * robot geoms collide with the scene (table, object) but not with each other
         (contype 1, conaffinity 0), and the base/torso/head shells do not collide at all;
       * the torso lift joint is left unlimited at 0 (as in v1): the v2+ limit [0.0386, 0.3861]
         with qpos0 = 0 lifts the torso slowly through every episode;
       * link centres of mass lie in the link's x-z plane and inertias are axis-aligned, so the
         arm is left-right symmetric about its own vertical plane. -->
<mujoco>
  <body mocap="true" name="robot0:mocap" pos="0 0 0">
    <geom contype="0" conaffinity="0" type="box" size="0.005 0.005 0.005" rgba="0 0.5 0 0.7"/>
  </body>
  <body childclass="robot0:fetch" name="robot0:base_link" pos="0.2869 0.2641 0">
    <joint name="robot0:slide0" type="slide" axis="1 0 0" armature="0.0001" damping="1e11"/>
    <joint name="robot0:slide1" type="slide" axis="0 1 0" armature="0.0001" damping="1e11"/>
    <joint name="robot0:slide2" type="slide" axis="0 0 1" armature="0.0001" damping="1e11"/>
    <inertial pos="-0.0036 0 0.0014" mass="70.1294" diaginertia="1.2869 1.2236 0.9868"/>
    <geom class="robot0:shell" name="robot0:base_link" type="cylinder" pos="0 0 0.18" size="0.27 0.18"/>
    <geom class="robot0:shell" name="robot0:estop_link" type="cylinder" pos="-0.1246 0.2389 0.3113"
          size="0.02 0.01" rgba="0.8 0 0 1"/>
    <geom class="robot0:shell" name="robot0:laser_link" type="cylinder" pos="0.235 0 0.2878"
          size="0.03 0.03"/>
    <body name="robot0:torso_fixed_link" pos="-0.0869 0 0.3774">
      <inertial pos="-0.0722 0 0.2656" mass="13.2775" diaginertia="0.3865 0.3394 0.1009"/>
      <geom class="robot0:shell" name="robot0:torso_fixed_link" type="box" pos="-0.1 0 0.212"
            size="0.068 0.155 0.231" material="robot0:blue_mat"/>
    </body>
    <body name="robot0:torso_lift_link" pos="-0.0869 0 0.3774">
      <inertial pos="-0.0013 0 0.2935" mass="10.7796" diaginertia="0.3365 0.3354 0.0943"/>
      <joint name="robot0:torso_lift_joint" type="slide" axis="0 0 1" limited="false" damping="1e7"/>
      <geom class="robot0:shell" name="robot0:torso_lift_link" type="box" pos="-0.0065 0 0.316"
            size="0.1785 0.171 0.287" material="robot0:arm_mat"/>
      <body name="robot0:head_pan_link" pos="0.0531 0 0.603">
        <inertial pos="0.0321 0 0.039" mass="2.2556" diaginertia="0.0185 0.0128 0.0095"/>
        <joint name="robot0:head_pan_joint" axis="0 0 1" limited="true" range="-1.57 1.57"/>
        <geom class="robot0:shell" name="robot0:head_pan_link" type="box" pos="0.03 0 0.04"
              size="0.1 0.12 0.04"/>
        <body name="robot0:head_tilt_link" pos="0.1425 0 0.058">
          <inertial pos="0.0081 0 0.0113" mass="0.9087" diaginertia="0.0063 0.0059 0.0014"/>
          <joint name="robot0:head_tilt_joint" axis="0 1 0" limited="true" range="-0.76 1.45"
                 ref="0.06" damping="1000"/>
          <geom class="robot0:shell" name="robot0:head_tilt_link" type="box" pos="0.02 0 0.02"
                size="0.04 0.13 0.04" material="robot0:blue_mat"/>
        </body>
      </body>
      <body name="robot0:shoulder_pan_link" pos="0.1195 0 0.3486">
        <inertial pos="0.0927 0 0.0564" mass="2.5587" diaginertia="0.009 0.0086 0.0041"/>
        <joint name="robot0:shoulder_pan_joint" axis="0 0 1" limited="true" range="-1.6056 1.6056"/>
        <geom name="robot0:shoulder_pan_link" type="capsule" fromto="0 0 0.03 0.12 0 0.06" size="0.055"/>
        <body name="robot0:shoulder_lift_link" pos="0.117 0 0.06">
          <inertial pos="0.1432 0 0" mass="2.6615" diaginertia="0.0116 0.0112 0.0023"/>
          <joint name="robot0:shoulder_lift_joint" axis="0 1 0" limited="true" range="-1.221 1.518"/>
          <geom name="robot0:shoulder_lift_link" type="capsule" fromto="0 0 0 0.115 0 0" size="0.058"
                material="robot0:blue_mat"/>
          <body name="robot0:upperarm_roll_link" pos="0.219 0 0">
            <inertial pos="0.1165 0 0" mass="2.3311" diaginertia="0.0047 0.0045 0.0019"/>
            <joint name="robot0:upperarm_roll_joint" axis="1 0 0" limited="false"/>
            <geom name="robot0:upperarm_roll_link" type="capsule" fromto="0 0 0 0.135 0 0" size="0.05"/>
            <body name="robot0:elbow_flex_link" pos="0.133 0 0">
              <inertial pos="0.1279 0 0" mass="2.1299" diaginertia="0.0086 0.0084 0.002"/>
              <joint name="robot0:elbow_flex_joint" axis="0 1 0" limited="true" range="-2.251 2.251"/>
              <geom name="robot0:elbow_flex_link" type="capsule" fromto="0 0 0 0.115 0 0" size="0.052"
                    material="robot0:blue_mat"/>
              <body name="robot0:forearm_roll_link" pos="0.197 0 0">
                <inertial pos="0.1097 0 0" mass="1.6563" diaginertia="0.0035 0.0031 0.0015"/>
                <joint name="robot0:forearm_roll_joint" axis="1 0 0" limited="false" armature="2.7538"
                       damping="3.5247" stiffness="10"/>
                <geom name="robot0:forearm_roll_link" type="capsule" fromto="0.02 0 0 0.125 0 0"
                      size="0.052"/>
                <body name="robot0:wrist_flex_link" pos="0.1245 0 0">
                  <inertial pos="0.0882 0 0" mass="1.725" diaginertia="0.0042 0.0042 0.0018"/>
                  <joint name="robot0:wrist_flex_joint" axis="0 1 0" limited="true" range="-2.16 2.16"/>
                  <geom name="robot0:wrist_flex_link" type="capsule" fromto="0 0 0 0.065 0 0" size="0.052"
                        material="robot0:blue_mat"/>
                  <body name="robot0:wrist_roll_link" pos="0.1385 0 0">
                    <inertial pos="0.0095 0 0" mass="0.1354" diaginertia="0.0001 0.0001 0.0001"/>
                    <joint name="robot0:wrist_roll_joint" axis="1 0 0" limited="false"/>
                    <geom name="robot0:wrist_roll_link" type="cylinder" fromto="-0.02 0 0 0.02 0 0"
                          size="0.052"/>
                    <!-- welded to the mocap body; its +x points down once the arm settles -->
                    <body name="robot0:gripper_link" pos="0.1664 0 0">
                      <inertial pos="-0.09 0 -0.0017" mass="1.5175" diaginertia="0.0013 0.0019 0.0024"/>
                      <geom name="robot0:gripper_link" type="box" pos="-0.093 0 0" size="0.061 0.063 0.04"
                            material="robot0:gripper_mat"/>
                      <site name="robot0:grip" pos="0.02 0 0" size="0.02" rgba="0 0 0 0"/>
                      <body childclass="robot0:fetchGripper" name="robot0:r_gripper_finger_link"
                            pos="0 0.0159 0">
                        <inertial pos="-0.01 0 0" mass="4" diaginertia="0.1 0.1 0.1"/>
                        <joint name="robot0:r_gripper_finger_joint" axis="0 1 0" range="0 0.05"/>
                        <geom name="robot0:r_gripper_finger_link" pos="0 -0.008 0" size="0.0385 0.007 0.0135"
                              friction="1 0.05 0.01"/>
                      </body>
                      <body childclass="robot0:fetchGripper" name="robot0:l_gripper_finger_link"
                            pos="0 -0.0159 0">
                        <inertial pos="-0.01 0 0" mass="4" diaginertia="0.1 0.1 0.1"/>
                        <joint name="robot0:l_gripper_finger_joint" axis="0 -1 0" range="0 0.05"/>
                        <geom name="robot0:l_gripper_finger_link" pos="0 0.008 0" size="0.0385 0.007 0.0135"
                              friction="1 0.05 0.01"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
</mujoco>
