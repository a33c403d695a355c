<launch>
  <!-- hrc_bridge's stand-in for rosbridge_server's launch/rosbridge_websocket.launch: the same node
       names and private parameters. The server is 'hrc-bridge rosbridge', which reads ~port and
       ~address from the parameter server; it listens on 127.0.0.1 unless told otherwise. Where
       'hrc-bridge rosbridge' is not installed the node is reported as skipped. -->
  <arg name="port" default="$(optenv HRC_BRIDGE_ROSBRIDGE_PORT 9090)"/>
  <arg name="address" default="127.0.0.1"/>
  <arg name="retry_startup_delay" default="5"/>
  <arg name="fragment_timeout" default="600"/>
  <arg name="delay_between_messages" default="0"/>
  <arg name="max_message_size" default="None"/>
  <arg name="unregister_timeout" default="10"/>
  <arg name="websocket_ping_interval" default="0"/>
  <arg name="websocket_ping_timeout" default="30"/>
  <arg name="topics_glob" default=""/>
  <arg name="services_glob" default=""/>
  <arg name="params_glob" default=""/>

  <node name="rosbridge_websocket" pkg="rosbridge_server" type="rosbridge_websocket" output="screen">
    <param name="port" value="$(arg port)"/>
    <param name="address" value="$(arg address)"/>
    <param name="retry_startup_delay" value="$(arg retry_startup_delay)"/>
    <param name="fragment_timeout" value="$(arg fragment_timeout)"/>
    <param name="delay_between_messages" value="$(arg delay_between_messages)"/>
    <param name="max_message_size" value="$(arg max_message_size)"/>
    <param name="unregister_timeout" value="$(arg unregister_timeout)"/>
    <param name="websocket_ping_interval" value="$(arg websocket_ping_interval)"/>
    <param name="websocket_ping_timeout" value="$(arg websocket_ping_timeout)"/>
    <param name="topics_glob" value="[$(arg topics_glob)]"/>
    <param name="services_glob" value="[$(arg services_glob)]"/>
    <param name="params_glob" value="[$(arg params_glob)]"/>
  </node>

  <node name="rosapi" pkg="rosapi" type="rosapi_node">
    <param name="topics_glob" value="[$(arg topics_glob)]"/>
    <param name="services_glob" value="[$(arg services_glob)]"/>
    <param name="params_glob" value="[$(arg params_glob)]"/>
  </node>
</launch>
