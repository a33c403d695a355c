<launch>
    <!-- The robot side of the supportive experiment: hrc_bridge's version of the original
         hrc/launch/modular_furniture.launch (same structure, names, params and remaps). The C++ action
         provider on a real Baxter becomes a pybullet Baxter process serving the same interfaces;
         GUI viewers have no counterpart and are reported as skipped. rosbridge_server, svox_tts and
         ros_speech2text resolve to real packages on the package path, else to hrc_bridge's stand-ins. -->

    <!-- SIMULATION (hrc_bridge only) -->
    <arg name="seed"                default="0"/>      <!-- random seed of the simulated world -->
    <arg name="realtime"            default="20"/>     <!-- sim s per wall s; 0 = as fast as possible -->
    <arg name="fault_not_found"     default="0"/>      <!-- per-action fault probabilities -->
    <arg name="fault_slip"          default="0"/>
    <arg name="fault_ik"            default="0"/>
    <arg name="provider_respawn"    default="true"/>   <!-- restart the robot process if it dies -->
    <arg name="camera_rate"         default="2"/>      <!-- sim Hz of the published hand-camera images -->
    <arg name="rosbridge"           default="false"/>  <!-- the websocket bridge (web interface) -->
    <!-- the robot process owns the clock: every node runs on sim time -->
    <param name="/use_sim_time" value="true"/>

    <!-- ARUCO -->
    <include file="$(find hrc_bridge)/launch_scripts/baxter_aruco.launch">
        <arg name="arm" value="left" />
    </include>

    <!-- BAXTER DISPLAY -->
    <include file="$(find hrc_bridge)/launch_scripts/baxter_display.launch">
        <arg name="onscreen_duration" value="16.0" />
    </include>

    <!-- ROSBRIDGE -->
    <include file="$(find rosbridge_server)/launch/rosbridge_websocket.launch" if="$(arg rosbridge)"/>

    <!-- HSV DETECTION -->
    <node name="image_view_hsv" pkg="image_view" type="image_view" respawn="false" output="log">
        <remap from="image" to="/hsv_detector/image_result"/>
        <param name="autosize" value="true" />
    </node>

    <param name="hsv_detector/reference_frame" value="/base"/>
    <param name="hsv_detector/camera_frame"    value="/right_hand_camera"/>
    <param name="hsv_detector/area_threshold"  value="250"/>

    <node pkg="human_robot_collaboration" type="hsv_detector" name="hsv_detector" output="screen" respawn="true">
        <remap from="hsv_detector/image" to="/cameras/right_hand_camera/image"/>
        <remap from="hsv_detector/camera_info" to="/cameras/right_hand_camera/camera_info"/>
    </node>

    <!-- Objects database for the left arm -->
    <rosparam param = "action_provider/objects_left">
        "table_top"   : 200
        "leg_1"       : 150
        "leg_2"       : 151
        "leg_3"       : 152
        "leg_4"       : 153
    </rosparam>

    <!-- Objects database for the right arm -->
    <rosparam param = "action_provider/objects_right">
        "screwdriver"  : 1
        "screws_box"   : 2
        "brackets_box" : 3
    </rosparam>

    <!-- Objects database for the hsv cartesian detector -->
    <rosparam param = "hsv_detector/objects_db">
        "screwdriver" : { id: 1, size: [0.099, 0.030], HSV: { H: [160,  10], S: [ 70, 166], V: [10,  66] } }
         <!-- This should be the blue box -->
        "screws_box"  : { id: 2, size: [0.111, 0.111], HSV: { H: [ 80, 130], S: [120, 216], V: [70, 146] } }
         <!-- This should be the green box -->
        "brackets_box": { id: 3, size: [0.111, 0.111], HSV: { H: [ 30, 100], S: [ 80, 246], V: [20,  96] } }
    </rosparam>

    <!-- CONTROL -->
    <!-- If the system should use the robot or not (useful for debugging) -->
    <arg name="useRobot"            default="true"/>
    <param name="action_provider/use_robot"             value="$(arg useRobot)"/>
    <rosparam param="/print_level">0</rosparam>

    <node pkg="human_robot_collaboration" type="modular_action_provider" name="modular_action_provider"
          output="screen" respawn="$(arg provider_respawn)" respawn_delay="0.5"
          args="--seed $(arg seed) --real-time-factor $(arg realtime) --camera-rate $(arg camera_rate) --fault-not-found $(arg fault_not_found)
                --fault-slip $(arg fault_slip) --fault-ik $(arg fault_ik)">
        <remap from="/markers/left"  to="/baxter_aruco_left/markers"/>
        <remap from="/markers/right" to="/hsv_detector/objects"/>
    </node>

    <!-- VISUALIZATION & MISC -->

    <include file="$(find svox_tts)/launch/svox_tts.launch" />

    <!-- Send recognized speech to baxter screen: ros_speech2text's text goes to the display. In
         hrc_bridge the simulated builder (supportive.launch) is the speaker and gets this remap. -->
    <remap from="/speech_to_text/text" to="/svox_tts/speech_output"/>
    <include file="$(find ros_speech2text)/launch/ros_speech2text.launch"/>
</launch>
