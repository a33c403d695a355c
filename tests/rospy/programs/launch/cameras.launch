<launch>
  <node pkg="rospy_programs" type="camera_sync.py" name="camera_sync" output="screen" required="true"/>
</launch>
