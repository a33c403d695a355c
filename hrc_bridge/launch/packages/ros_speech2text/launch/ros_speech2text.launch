<launch>
  <!-- hrc_bridge's stand-in for ros_speech2text's launch/ros_speech2text.launch. Speech transcripts
       (/speech_to_text/transcript) come from the simulated builder ('hrc-bridge builder'), so the
       node line is reported as skipped; remaps around the include apply as in roslaunch. -->
  <node pkg="ros_speech2text" type="s2t.py" name="speech_to_text" output="screen"/>
</launch>
