<launch>
  <!-- Two mock robots on one master, each with its own learners, bridge and tables:
       nothing crosses between the /robot1 and /robot2 namespaces. -->
  <arg name="battery_time_scale" default="1.0"/>
  <arg name="output" default="log"/>
  <include file="$(find miro_rl)/launch/mock.launch">
    <arg name="robot" value="robot1"/>
    <arg name="personas" value="[$(find miro_rl)/config/persona_alice.yaml]"/>
    <arg name="battery_time_scale" value="$(arg battery_time_scale)"/>
    <arg name="output" value="$(arg output)"/>
  </include>
  <include file="$(find miro_rl)/launch/mock.launch">
    <arg name="robot" value="robot2"/>
    <arg name="personas" value="[$(find miro_rl)/config/persona_bob.yaml]"/>
    <arg name="battery_time_scale" value="$(arg battery_time_scale)"/>
    <arg name="seed" value="1"/>
    <arg name="output" value="$(arg output)"/>
  </include>
</launch>
