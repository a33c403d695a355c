<launch>
    <!-- ARUCO: the left hand camera's marker detector (original: hrc/launch/baxter_aruco.launch) -->
    <arg name="markerSize"      default="0.05"/>   <!-- in m -->
    <arg name="ref_frame"       default="/base"/>
    <arg name="arm"             default="left"/>

    <node name="image_view_AR_$(arg arm)" pkg="image_view" type="image_view" respawn="false" output="log">
        <remap from="image" to="/baxter_aruco_$(arg arm)/result"/>
        <param name="autosize" value="true" />
    </node>

    <param name="baxter_aruco_$(arg arm)/image_is_rectified" value="True"/>
    <param name="baxter_aruco_$(arg arm)/marker_size"        value="$(arg markerSize)"/>
    <param name="baxter_aruco_$(arg arm)/reference_frame"    value="$(arg ref_frame)"/>
    <param name="baxter_aruco_$(arg arm)/camera_frame"       value="/$(arg arm)_hand_camera"/>

    <node pkg="aruco_ros" type="marker_publisher" name="baxter_aruco_$(arg arm)" respawn="true" output="screen">
        <remap from="image" to="/cameras/$(arg arm)_hand_camera/image"/>
        <remap from="camera_info" to="/cameras/$(arg arm)_hand_camera/camera_info"/>
    </node>
</launch>
