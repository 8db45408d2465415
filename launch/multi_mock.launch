<launch>
  <!-- Two mock robots on one master, each with its own learners, bridge and tables:
       nothing crosses between the /robot1 and /robot2 namespaces. -->
  <arg name="battery_time_scale" default="1.0"/>
  <arg name="output" default="log"/>
  <arg name="vision" default="false" doc="true: cameras, vision and face recognition for both robots (heavy)"/>
  <arg name="engagement_config" default="$(find miro_rl)/config/engagement.yaml"/>
  <arg name="persona1" default="$(find miro_rl)/config/persona_alice.yaml"/>
  <arg name="persona2" default="$(find miro_rl)/config/persona_bob.yaml"/>
  <arg name="data_root" default="" doc="tables go to DATA_ROOT/robotN; empty: ROS_HOME/miro_rl/robotN"/>
  <include file="$(find miro_rl)/launch/mock.launch">
    <arg name="robot" value="robot1"/>
    <arg name="personas" value="[$(arg persona1)]"/>
    <arg name="engagement_config" value="$(arg engagement_config)"/>
    <arg name="battery_time_scale" value="$(arg battery_time_scale)"/>
    <arg name="data_dir" value="$(eval data_root + '/robot1' if data_root else '')"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="vision" value="$(arg vision)"/>
  </include>
  <include file="$(find miro_rl)/launch/mock.launch">
    <arg name="robot" value="robot2"/>
    <arg name="personas" value="[$(arg persona2)]"/>
    <arg name="engagement_config" value="$(arg engagement_config)"/>
    <arg name="battery_time_scale" value="$(arg battery_time_scale)"/>
    <arg name="data_dir" value="$(eval data_root + '/robot2' if data_root else '')"/>
    <arg name="seed" value="1"/>
    <arg name="output" value="$(arg output)"/>
    <arg name="vision" value="$(arg vision)"/>
  </include>
</launch>
