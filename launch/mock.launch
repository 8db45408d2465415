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

  <group ns="$(arg robot)">
    <include file="$(find miro_rl)/launch/suite.launch" pass_all_args="true"/>
    <node pkg="miro_rl" type="mock_miro" name="mock_miro" output="$(arg output)">
      <param name="robot" value="$(arg robot)"/>
      <rosparam file="$(arg mock_config)" command="load"/>
      <rosparam file="$(arg dock_config)" command="load"/>
      <param name="battery/time_scale" value="$(arg battery_time_scale)"/>
      <param name="seed" value="$(arg seed)"/>
      <rosparam param="personas" subst_value="true">$(arg personas)</rosparam>
    </node>
  </group>
</launch>
