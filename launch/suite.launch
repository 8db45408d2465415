<launch>
  <!-- The miro_rl suite for one robot: both learners and the MiRo-E bridge. Include it inside
       the robot's namespace; mock.launch and robot.launch do. -->
  <arg name="robot" doc="robot name: the MiRo topics live under /ROBOT/"/>
  <arg name="energy_config" default="$(find miro_rl)/config/energy.yaml"/>
  <arg name="engagement_config" default="$(find miro_rl)/config/engagement.yaml"/>
  <arg name="bridge_config" default="$(find miro_rl)/config/bridge.yaml"/>
  <arg name="dock_config" default="$(find miro_rl)/config/dock.yaml"/>
  <arg name="data_dir" default="" doc="where tables are kept; empty: ROS_HOME/miro_rl/ROBOT"/>
  <arg name="seed" default="0"/>
  <arg name="learn_online" default="false" doc="battery learner keeps learning on the robot"/>
  <arg name="save_period" default="60"/>
  <arg name="run_learners" default="true" doc="false: run only the bridge here (learners elsewhere)"/>
  <arg name="run_bridge" default="true" doc="false: run only the learners here"/>
  <arg name="output" default="log"/>

  <group if="$(arg run_learners)">
    <node pkg="miro_rl" type="battery_learner" name="battery_learner" output="$(arg output)" required="false">
      <param name="robot" value="$(arg robot)"/>
      <param name="config_file" value="$(arg energy_config)"/>
      <rosparam file="$(arg energy_config)" command="load"/>
      <param name="data_dir" value="$(arg data_dir)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="learn_online" value="$(arg learn_online)"/>
      <param name="save_period" value="$(arg save_period)"/>
    </node>
    <node pkg="miro_rl" type="engagement_learner" name="engagement_learner" output="$(arg output)">
      <param name="robot" value="$(arg robot)"/>
      <param name="config_file" value="$(arg engagement_config)"/>
      <rosparam file="$(arg engagement_config)" command="load"/>
      <param name="data_dir" value="$(arg data_dir)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="save_period" value="$(arg save_period)"/>
    </node>
  </group>
  <node if="$(arg run_bridge)" pkg="miro_rl" type="miro_bridge" name="miro_bridge" output="$(arg output)">
    <param name="robot" value="$(arg robot)"/>
    <rosparam file="$(arg bridge_config)" command="load"/>
    <rosparam file="$(arg dock_config)" command="load"/>
  </node>
</launch>
