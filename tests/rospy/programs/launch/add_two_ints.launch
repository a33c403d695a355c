<launch>
  <node pkg="rospy_programs" type="add_two_ints_server.py" name="add_two_ints_server" output="screen"/>
  <node pkg="rospy_programs" type="add_two_ints_client.py" name="add_two_ints_client" args="3 4"
        output="screen" required="true"/>
</launch>
