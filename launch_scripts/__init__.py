"""The launch files shipped with hrc_bridge (package data; ``$(find hrc_bridge)/launch_scripts``)."""
