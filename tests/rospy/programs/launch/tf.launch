<launch>
  <node pkg="rospy_programs" type="tf_lookup.py" name="tf_user" output="screen" required="true"/>
</launch>
