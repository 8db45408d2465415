<launch>
  <!-- Everything against the mock robot: roslaunch miro_rl mock.launch -->
  <arg name="robot" default="$(optenv MIRO_ROBOT_NAME miro)"/>
  <arg name="energy_config" default="$(find miro_rl)/config/energy.yaml"/>
  <arg name="engagement_config" default="$(find miro_rl)/config/engagement.yaml"/>
  <arg name="bridge_config" default="$(find miro_rl)/config/bridge.yaml"/>
  <arg name="dock_config" default="$(find miro_rl)/config/dock.yaml"/>
  <arg name="mock_config" default="$(find miro_rl)/config/mock.yaml"/>
  <arg name="personas" default="[$(find miro_rl)/config/persona_alice.yaml, $(find miro_rl)/config/persona_bob.yaml]"/>
  <arg name="battery_time_scale" default="1.0" doc="battery seconds per real second"/>
  <arg name="data_dir" default=""/>
  <arg name="seed" default="0"/>
  <arg name="learn_online" default="false"/>
  <arg name="save_period" default="60"/>
  <arg name="output" default="screen"/>
  <arg name="respawn" default="true" doc="restart a node that dies, respawn_delay s later"/>
  <arg name="respawn_delay" default="2"/>
  <arg name="vision" default="true" doc="true: the mock shows faces and the ball on its cameras and the vision node names people; false: the old shortcut, the mock publishes person itself"/>
  <arg name="mock_cameras_config" default="$(find miro_rl)/config/mock_cameras.yaml"/>
  <arg name="face_dir" default="$(optenv MIRO_RL_TEST_IMAGES)" doc="folder the personas' face photos are named in"/>
  <arg name="gallery" default="$(optenv MIRO_RL_GALLERY)" doc="the face gallery; empty: DATA_DIR/gallery.yaml"/>
  <!-- The args of suite.launch that robot.launch declares too (README), passed on by pass_all_args. -->
  <arg name="run_learners" default="true" doc="false: run only the bridge (and the mock) here"/>
  <arg name="run_bridge" default="true" doc="false: run only the learners (and the mock) here"/>
  <arg name="run_hearing" default="true" doc="false: no hearing node"/>
  <arg name="hearing_config" default="$(find miro_rl)/config/hearing.yaml"/>
  <arg name="vision_config" default="$(find miro_rl)/config/vision.yaml"/>
  <arg name="models" default="" doc="folder of dlib's face models; empty: MIRO_RL_MODELS, the install prefix, the cache"/>

  <group ns="$(arg robot)">
    <include file="$(find miro_rl)/launch/suite.launch" pass_all_args="true">
      <arg name="run_vision" value="$(arg vision)"/>
    </include>
    <node pkg="miro_rl" type="mock_miro" name="mock_miro" output="$(arg output)"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <param name="robot" value="$(arg robot)"/>
      <rosparam file="$(arg mock_config)" command="load"/>
      <rosparam file="$(arg dock_config)" command="load"/>
      <param name="battery/time_scale" value="$(arg battery_time_scale)"/>
      <param name="seed" value="$(arg seed)"/>
      <rosparam param="personas" subst_value="true">$(arg personas)</rosparam>
      <param if="$(arg vision)" name="publish_person" value="false"/>
      <param unless="$(arg vision)" name="publish_person" value="true"/>
    </node>
    <node if="$(arg vision)" pkg="miro_rl" type="mock_cameras" name="mock_cameras" output="$(arg output)"
          respawn="$(arg respawn)" respawn_delay="$(arg respawn_delay)">
      <rosparam file="$(arg mock_cameras_config)" command="load"/>
      <rosparam param="personas" subst_value="true">$(arg personas)</rosparam>
      <param name="face_dir" value="$(arg face_dir)"/>
      <param name="seed" value="$(arg seed)"/>
    </node>
  </group>
</launch>
