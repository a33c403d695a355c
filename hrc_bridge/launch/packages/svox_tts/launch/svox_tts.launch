<launch>
  <!-- hrc_bridge's stand-in for svox_tts's launch/svox_tts.launch. /svox_tts/speech is served by the
       hrc_bridge action provider, so the node line is reported as skipped; the params stay. -->
  <param name="svox_tts/pitch"    value="55"/>
  <param name="svox_tts/speed"    value="110"/>
  <param name="svox_tts/language" value="en-US"/>
  <node pkg="svox_tts" type="svox_tts" name="svox_tts" output="screen"/>
</launch>
