<launch>
  <!-- The bridge and the learners against a real MiRo-E: roslaunch miro_rl robot.launch robot:=miro
       The learners may run on another machine than the bridge: run this with run_learners:=false
       on the robot and with run_bridge:=false on the laptop, both pointed at one ROS master. -->
  <arg name="robot" default="$(optenv MIRO_ROBOT_NAME miro)"/>
  <arg name="energy_config" default="$(find miro_rl)/config/energy.yaml"/>
  <arg name="engagement_config" default="$(find miro_rl)/config/engagement.yaml"/>
  <arg name="bridge_config" default="$(find miro_rl)/config/bridge.yaml"/>
  <arg name="dock_config" default="$(find miro_rl)/config/dock.yaml"/>
  <arg name="data_dir" default=""/>
  <arg name="seed" default="0"/>
  <arg name="learn_online" default="false"/>
  <arg name="save_period" default="60"/>
  <arg name="run_learners" default="true"/>
  <arg name="run_bridge" default="true"/>
  <arg name="run_vision" default="true" doc="false: no vision node here (run it on a laptop pointed at the robot's master)"/>
  <arg name="vision_config" default="$(find miro_rl)/config/vision.yaml"/>
  <arg name="gallery" default="" doc="the face gallery file; empty: DATA_DIR/gallery.yaml"/>
  <arg name="models" default="" doc="folder of dlib's face models; empty: MIRO_RL_MODELS, the install prefix, the cache"/>
  <arg name="run_hearing" default="true"/>
  <arg name="hearing_config" default="$(find miro_rl)/config/hearing.yaml"/>
  <arg name="output" default="screen"/>
  <arg name="respawn" default="true" doc="restart a node that dies, respawn_delay s later"/>
  <arg name="respawn_delay" default="2"/>
  <group ns="$(arg robot)">
    <include file="$(find miro_rl)/launch/suite.launch" pass_all_args="true"/>
  </group>
</launch>
