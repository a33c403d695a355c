<launch>
  <node pkg="rospy_programs" type="talker.py" name="talker">
    <param name="count" value="1000"/>
  </node>
  <node pkg="rospy_programs" type="listener.py" name="listener" output="screen" required="true"/>
</launch>
