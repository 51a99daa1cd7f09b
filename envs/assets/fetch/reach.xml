<!-- FetchReach: move the gripper to a goal in the air. fetch_envs.md §1.1, §5.2 -->
<mujoco model="fetch_reach">
  <include file="shared.xml"/>
  <worldbody>
    <light directional="true" pos="0 0 4" dir="0 0 -1" diffuse="0.8 0.8 0.8" castshadow="false"/>
    <geom name="floor0" type="plane" pos="0.8 0.75 0" size="0.85 0.7 1" condim="3" material="floor_mat"/>
    <body name="floor0" pos="0.8 0.75 0">
      <site name="target0" pos="0 0 0.5" size="0.02" rgba="1 0 0 1" type="sphere"/>
    </body>
    <include file="robot.xml"/>
    <body name="table0" pos="1.3 0.75 0.2">
      <geom name="table0" type="box" size="0.25 0.35 0.2" mass="2000" material="table_mat"/>
    </body>
  </worldbody>
</mujoco>
