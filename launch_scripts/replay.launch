<launch>
    <!-- A recorded session replayed against a live planner: replay-peer serves the recorded robot
         (DoAction, TTS) and human (cuff presses, speech) of a session bag, and the planner runs with
         the configuration and seed recorded in the same bag. If the planner decides as it did, the
         session is reproduced exactly; otherwise the peer reports the first unexpected call. -->
    <arg name="bag"/>                               <!-- the session bag to replay -->
    <arg name="speed"       default="10"/>          <!-- sim seconds per wall second -->
    <arg name="log_path"    default="$(optenv HRC_BRIDGE_SESSIONS sessions)"/>
    <arg name="user"        default="replay"/>
    <arg name="planner_args" default=""/>           <!-- planner overrides, e.g. set cost_hold=10 -->

    <param name="/use_sim_time" value="true"/>
    <!-- the robot's object databases, as modular_furniture.launch sets them -->
    <rosparam param="action_provider/objects_left">
        "table_top"   : 200
        "leg_1"       : 150
        "leg_2"       : 151
        "leg_3"       : 152
        "leg_4"       : 153
    </rosparam>
    <rosparam param="action_provider/objects_right">
        "screwdriver"  : 1
        "screws_box"   : 2
        "brackets_box" : 3
    </rosparam>

    <!-- required: it exits (code 1) as soon as the planner departs from the recording -->
    <node pkg="hrc_bridge" type="replay-peer" name="replay_peer" output="screen" required="true"
          args="$(arg bag) --speed $(arg speed)"/>

    <node pkg="hrc_bridge" type="supportive-controller" name="supportive_controller" output="screen"
          required="true" args="$(arg log_path) $(arg user) --from-bag $(arg bag) $(arg planner_args)"/>
</launch>
