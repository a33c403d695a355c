<launch>
    <!-- The whole supportive session (the paper's live experiment) in simulation: the robot side of
         modular_furniture.launch, the simulated human builder, the planner (original:
         hrc/scripts/supportive.py) and a recorder writing the session bag. The planner is required:
         when it finishes (task done) the launch stops, and the recorder closes the bag on SIGINT. -->
    <arg name="condition"   default="A"/>         <!-- A: the builder wants holds; B: she does not -->
    <arg name="seed"        default="0"/>         <!-- seeds the world, the builder and the planner -->
    <arg name="realtime"    default="20"/>        <!-- sim s per wall s; 0 = as fast as possible -->
    <arg name="fault_not_found" default="0"/>     <!-- robot faults on demand, see modular_furniture -->
    <arg name="fault_slip"  default="0"/>
    <arg name="fault_ik"    default="0"/>
    <arg name="faithful"    default="false"/>     <!-- the original planner's semantics and settings -->
    <arg name="record"      default="true"/>      <!-- write the session bag -->
    <arg name="bag"         default="$(optenv HRC_BRIDGE_SESSIONS sessions)/session_$(arg condition)"/>
    <arg name="log_path"    default="$(optenv HRC_BRIDGE_SESSIONS sessions)"/>  <!-- timer-<user>.json -->
    <arg name="user"        default="sim_$(arg condition)"/>
    <arg name="max_steps"   default="80"/>        <!-- safety cap on planner decisions -->
    <arg name="planner_args" default=""/>         <!-- planner parameter overrides, e.g. set iterations=200 -->
    <arg name="provider_respawn" default="true"/>
    <arg name="camera_rate" default="1"/>         <!-- sim Hz of the published hand-camera images -->
    <arg name="policy"      default="pomcp"/>     <!-- pomcp, or a baseline: scripted, always-hold, no-help -->
    <arg name="builder_args" default=""/>         <!-- flags of the human model (hrc-bridge builder help) -->

    <!-- what the recorder leaves out: camera and debug images (hundreds of MB per session) -->
    <arg name="record_exclude" default="/cameras/.*/image|/hsv_detector/image_result.*|/baxter_aruco_left/(result|debug)|/robot/xdisplay"/>

    <!-- RECORDER first, so it sees every topic of the session -->
    <node pkg="rosbag" type="record" name="record_session" output="screen" if="$(arg record)"
          args="-a -x '$(arg record_exclude)' --lz4 -O $(arg bag)"/>

    <include file="$(find hrc_bridge)/launch_scripts/modular_furniture.launch">
        <arg name="seed" value="$(arg seed)"/>
        <arg name="realtime" value="$(arg realtime)"/>
        <arg name="fault_not_found" value="$(arg fault_not_found)"/>
        <arg name="fault_slip" value="$(arg fault_slip)"/>
        <arg name="fault_ik" value="$(arg fault_ik)"/>
        <arg name="provider_respawn" value="$(arg provider_respawn)"/>
        <arg name="camera_rate" value="$(arg camera_rate)"/>
    </include>

    <!-- The participant: follows the task, takes what the robot passes, answers questions -->
    <node pkg="hrc_bridge" type="builder" name="builder" output="screen"
          args="--condition $(arg condition) --seed $(arg seed) $(arg builder_args)"/>

    <!-- The planner (policy pomcp), or a baseline robot in its place (hrc-bridge policy-controller) -->
    <node pkg="human_robot_collaboration" type="supportive.py" name="supportive_controller" output="screen"
          required="true" if="$(eval policy == 'pomcp')"
          args="$(arg log_path) $(arg user) --seed $(arg seed) --max-steps $(arg max_steps) $(eval '--faithful' if faithful else '') $(arg planner_args)"/>
    <node pkg="hrc_bridge" type="policy-controller" name="supportive_controller" output="screen"
          required="true" unless="$(eval policy == 'pomcp')"
          args="$(arg log_path) $(arg user) --policy $(arg policy) --max-steps $(arg max_steps)"/>
</launch>
