<launch>
    <!-- BAXTER DISPLAY (original: hrc/launch/baxter_display.launch). hrc_bridge draws /robot/xdisplay
         inside the action provider, so the node line below is reported as skipped; the params stay. -->
    <arg name="onscreen_duration"       default="8.0"/>    <!-- [s] -->

    <param name="baxter_display/onscreen_duration"  value="$(arg onscreen_duration)"/>
    <param name="baxter_display/mic_icon_file"      value="$(find hrc_bridge)/launch_scripts/mic_icon.jpg"/>

    <node pkg="human_robot_collaboration" type="baxter_display" name="baxter_display" output="screen"/>
</launch>
