<launch>
  <!-- The miro_rl suite for one robot: both learners and the MiRo-E bridge. Include it inside
       the robot's namespace; mock.launch and robot.launch do.
       Every node respawns (respawn_delay s after it died); none is `required` (roslaunch refuses
       required together with respawn). Each node binary supervises itself against restarts of the
       master (see README, Faults and recovery). -->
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
  <arg name="run_hearing" default="true" doc="false: no hearing node (no sound events for respond_to_sound)"/>
  <arg name="hearing_config" default="$(find miro_rl)/config/hearing.yaml"/>
  <arg name="run_vision" default="true" doc="false: no vision node (something else publishes person, faces and ball)"/>
  <arg name="vision_config" default="$(find miro_rl)/config/vision.yaml"/>
  <arg name="gallery" default="" doc="the face gallery file; empty: DATA_DIR/gallery.yaml"/>
  <arg name="models" default="" doc="folder of dlib's face models; empty: MIRO_RL_MODELS, the install prefix, the cache"/>
  <arg name="output" default="log"/>
  <arg name="respawn" default="true" doc="restart a node that dies (crash, kill -9) after respawn_delay s"/>
  <arg name="respawn_delay" default="2"/>

  <group if="$(arg run_learners)">
    <node pkg="miro_rl" type="battery_learner" name="battery_learner" output="$(arg output)"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <param name="robot" value="$(arg robot)"/>
      <param name="config_file" value="$(arg energy_config)"/>
      <rosparam file="$(arg energy_config)" command="load"/>
      <param name="data_dir" value="$(arg data_dir)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="learn_online" value="$(arg learn_online)"/>
      <param name="save_period" value="$(arg save_period)"/>
    </node>
    <node pkg="miro_rl" type="engagement_learner" name="engagement_learner" output="$(arg output)"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <param name="robot" value="$(arg robot)"/>
      <param name="config_file" value="$(arg engagement_config)"/>
      <rosparam file="$(arg engagement_config)" command="load"/>
      <param name="data_dir" value="$(arg data_dir)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="save_period" value="$(arg save_period)"/>
    </node>
  </group>
  <node if="$(arg run_hearing)" pkg="miro_rl" type="hearing" name="hearing" output="$(arg output)"
        respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
    <param name="config_file" value="$(arg hearing_config)"/>
    <rosparam file="$(arg hearing_config)" command="load"/>
  </node>
  <node if="$(arg run_bridge)" pkg="miro_rl" type="miro_bridge" name="miro_bridge" output="$(arg output)"
        respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
    <param name="robot" value="$(arg robot)"/>
    <rosparam file="$(arg bridge_config)" command="load"/>
    <rosparam file="$(arg dock_config)" command="load"/>
  </node>
  <node if="$(arg run_vision)" pkg="miro_rl" type="vision" name="vision" output="$(arg output)"
        respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
    <param name="robot" value="$(arg robot)"/>
    <param name="config_file" value="$(arg vision_config)"/>
    <rosparam file="$(arg vision_config)" command="load"/>
    <param name="data_dir" value="$(arg data_dir)"/>
    <param name="gallery" value="$(arg gallery)"/>
    <param name="models" value="$(arg models)"/>
  </node>
</launch>
