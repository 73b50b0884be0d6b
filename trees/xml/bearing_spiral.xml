<root BTCPP_format="4" main_tree_to_execute="bearing_spiral">
  <include path="subtrees/insert_part_spiral.xml" />
  <BehaviorTree ID="bearing_spiral" _task="bearing">
    <Sequence name="bearing">
      <MoveAbs name="start" pose="{x_safe}" />
      <OpenGripper name="open" />
      <MoveAbs name="to_bearing_view" pose="{bearing_view}" />
      <CircleLocator name="locate_bearing" diameter_m="0.05" distance_m="{bearing_view_distance_m}" pose="{bearing_pose}" />
      <MoveAbs name="to_hole_view" pose="{hole_view}" />
      <CircleLocator name="locate_hole" diameter_m="0.0362" distance_m="{hole_view_distance_m}" pose="{hole_pose}" />
      <Pickpart name="pick" pose="{bearing_pose}" diameter_m="0.05" pick_depth_m="0.0" />
      <SubTree ID="insert_part_spiral" name="insert" insert_pose="{hole_pose}" dz_m="0.03" f_touch_n="2.0" f_drop_n="1.0" f_insert_n="5.0" d_max_m="0.04" push_max_m="0.02" />
      <OpenGripper name="release" />
      <MoveRel name="retract" delta_m="0.0;0.0;0.04" speed_mps="0.05" />
      <SetGripperOpen name="finger_sep" width_m="0.01" />
      <TampWithForceLimit name="tamp" pose="{hole_pose}" offset_m="0.0;0.0;0.03" dz_m="0.03">
        <MaxForce name="touch" limit_n="15.0" />
      </TampWithForceLimit>
      <MoveAbs name="finish" pose="{x_safe}" />
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="CircleLocator">
      <input_port name="diameter_m" type="double">diameter of the circle [m]</input_port>
      <input_port name="distance_m" type="double">distance from the camera to the circle's plane [m]</input_port>
      <output_port name="pose" type="Pose">the circle's centre, base frame</output_port>
      <input_port name="recentre" type="bool" default="true">move the camera over the circle and look again</input_port>
      <input_port name="tolerance_px" type="double" default="3.0">re-centring stops within this distance of the image centre [px]</input_port>
      <input_port name="max_loops" type="int" default="10">at most this many looks</input_port>
      <input_port name="search_radius_px" type="double" default="0.0">ignore circles farther from the centre (0: no limit) [px]</input_port>
      <input_port name="depth_from" type="std::string" default="nominal">nominal (distance_m) or depth (measured around the rim)</input_port>
      <input_port name="settle_s" type="double" default="0.2">wait before each capture [s]</input_port>
      <input_port name="speed_mps" type="double" default="0.05">speed of the re-centring moves [m/s]</input_port>
      <input_port name="retries" type="int" default="2">when nothing is found, capture again from the same place this many times</input_port>
      <input_port name="retry_wait_s" type="double" default="0.034">wait before a retry (a frame at 30 fps) [s]</input_port>
      <input_port name="step_back_m" type="double" default="0.1">when nothing is found after the retries, move the camera back this far along its axis and look again with the wider view (0: fail) [m]</input_port>
      <input_port name="max_step_backs" type="int" default="1">at most this many steps back</input_port>
    </Action>
    <Condition ID="MaxForce">
      <input_port name="trip_count" type="int" default="1">trip when the test fails on at least this many of the last trip_window samples</input_port>
      <input_port name="trip_window" type="int" default="1">samples (control periods) the debounce looks back over</input_port>
      <input_port name="limit_n" type="double" default="5.0">trip when |F| &gt; limit_n [N]</input_port>
    </Condition>
    <Action ID="MoveAbs">
      <input_port name="pose" type="Pose">target TCP pose in the base frame</input_port>
      <input_port name="offset_m" type="std::vector&lt;double&gt;" default="0.0;0.0;0.0">added to the target position, base frame [m]</input_port>
      <input_port name="offset_z_m" type="double" default="0.0">added to the offset's Z (base frame): a height alone, which may be a blackboard entry [m]</input_port>
      <input_port name="speed_mps" type="double" default="0.25">linear speed [m/s]</input_port>
      <input_port name="accel_mps2" type="double" default="1.2">linear acceleration [m/s^2]</input_port>
      <input_port name="angular_speed_radps" type="double" default="1.0">angular speed [rad/s]</input_port>
    </Action>
    <Action ID="MoveRel">
      <input_port name="delta_m" type="std::vector&lt;double&gt;" default="0.0;0.0;0.0">translation [m]</input_port>
      <input_port name="axis" type="std::string" default="z">axis of distance_m: x, y, z, -x, -y or -z (of frame)</input_port>
      <input_port name="distance_m" type="double" default="0.0">translation along axis, added to delta_m [m]</input_port>
      <input_port name="rotation_rad" type="std::vector&lt;double&gt;" default="0.0;0.0;0.0">rotation vector about the TCP [rad]</input_port>
      <input_port name="rotation_axis" type="std::string" default="z">axis of angle_rad: x, y, z, -x, -y or -z (of frame)</input_port>
      <input_port name="angle_rad" type="double" default="0.0">rotation about rotation_axis, added to rotation_rad [rad]</input_port>
      <input_port name="frame" type="std::string" default="base">frame of delta and rotation: base or tool</input_port>
      <input_port name="speed_mps" type="double" default="0.01">linear speed [m/s]</input_port>
      <input_port name="accel_mps2" type="double" default="0.5">linear acceleration [m/s^2]</input_port>
      <input_port name="angular_speed_radps" type="double" default="0.5">angular speed [rad/s]</input_port>
    </Action>
    <Action ID="OpenGripper">
      <input_port name="speed_mps" type="double" default="0.05">finger speed [m/s]</input_port>
      <input_port name="force_n" type="double" default="20.0">force limit while opening [N]</input_port>
    </Action>
    <Action ID="Pickpart">
      <input_port name="pose" type="Pose">grasp centre (top of the part) in the base frame</input_port>
      <input_port name="diameter_m" type="double">part width at the grasp [m]</input_port>
      <input_port name="pick_depth_m" type="double" default="0.01">how far below the grasp centre the finger tips go [m]</input_port>
      <input_port name="yaw_rad" type="double" default="0.0">extra rotation of the hand about its axis [rad]</input_port>
      <input_port name="approach_m" type="double" default="0.05">height of the approach point above the grasp [m]</input_port>
      <input_port name="open_margin_m" type="double" default="0.02">finger opening beyond the diameter [m]</input_port>
      <input_port name="force_n" type="double" default="40.0">grip force [N]</input_port>
      <input_port name="lift_m" type="double" default="0.05">lift after closing [m]</input_port>
      <input_port name="speed_mps" type="double" default="0.1">linear speed [m/s]</input_port>
      <input_port name="accel_mps2" type="double" default="0.5">linear acceleration [m/s^2]</input_port>
      <input_port name="angular_speed_radps" type="double" default="1.0">angular speed [rad/s]</input_port>
      <input_port name="descend_speed_mps" type="double" default="0.05">speed of the descent to the grasp and of the lift [m/s]</input_port>
      <input_port name="open_force_n" type="double" default="20.0">gripper force limit while opening [N]</input_port>
      <input_port name="finger_speed_mps" type="double" default="0.05">finger speed [m/s]</input_port>
    </Action>
    <Action ID="SetGripperOpen">
      <input_port name="width_m" type="double">finger separation [m]</input_port>
      <input_port name="speed_mps" type="double" default="0.05">finger speed [m/s]</input_port>
      <input_port name="force_n" type="double" default="20.0">force limit [N]</input_port>
    </Action>
    <Decorator ID="TampWithForceLimit">
      <input_port name="pose" type="Pose">start pose in the base frame</input_port>
      <input_port name="offset_m" type="std::vector&lt;double&gt;" default="0.0;0.0;0.0">added to the start position, base frame [m]</input_port>
      <input_port name="dz_m" type="double" default="0.02">downward travel [m]</input_port>
      <input_port name="speed_mps" type="double" default="0.01">tamping speed [m/s]</input_port>
      <input_port name="approach_speed_mps" type="double" default="0.1">speed to the start pose [m/s]</input_port>
      <input_port name="retract_speed_mps" type="double" default="0.05">speed of the move back up [m/s]</input_port>
      <input_port name="accel_mps2" type="double" default="0.5">linear acceleration of every move [m/s^2]</input_port>
      <input_port name="approach_angular_speed_radps" type="double" default="1.0">angular speed to the start pose [rad/s]</input_port>
      <input_port name="angular_speed_radps" type="double" default="0.5">angular speed while tamping [rad/s]</input_port>
      <input_port name="settle_s" type="double" default="0.5">settle before biasing the wrist sensor [s]</input_port>
      <input_port name="lead_m" type="double" default="0.0">the first this much of dz at lead_speed_mps, guarded alike; a trip in it ends the descent (0: none; less than dz_m) [m]</input_port>
      <input_port name="lead_speed_mps" type="double" default="0.05">speed of the lead [m/s]</input_port>
    </Decorator>
  </TreeNodesModel>
</root>
