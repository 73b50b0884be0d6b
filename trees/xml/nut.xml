<root BTCPP_format="4" main_tree_to_execute="nut">
  <include path="subtrees/insert_part_spiral.xml" />
  <BehaviorTree ID="nut" _task="nut">
    <Sequence name="nut">
      <MoveAbs name="start" pose="{x_safe}" />
      <OpenGripper name="open" />
      <MoveAbs name="to_stud_view" pose="{stud_view}" />
      <CircleLocator name="locate_stud" diameter_m="0.012" distance_m="{stud_view_distance_m}" pose="{stud_pose}" />
      <MoveAbs name="to_nut_view" pose="{nut_view}" />
      <CircleLocator name="locate_nut" diameter_m="0.0101" distance_m="{nut_view_distance_m}" pose="{nut_pose}" />
      <MoveRel name="to_nut_scan" delta_m="0.0;0.0;0.08" />
      <PointCloudLocator name="scan_nut" model_file="trees/data/nut_d430.npy" init_pose="{nut_pose}" pose="{nut_scan_pose}" yaw_rad="{nut_yaw}" fitness="{nut_scan_fitness}" rmse_m="{nut_scan_rmse_m}" symmetry_deg="60.0" crop_radius_m="0.03" method="point_to_point" />
      <Pickpart name="pick" pose="{nut_pose}" yaw_rad="{nut_yaw}" diameter_m="0.019" pick_depth_m="-0.003" />
      <SubTree ID="insert_part_spiral" name="insert" insert_pose="{stud_pose}" dz_m="0.02" f_touch_n="4.0" f_drop_n="4.0" f_insert_n="2.0" d_max_m="0.04" push_max_m="0.01" />
      <OpenGripper name="release" />
      <MoveAbs name="safe" pose="{x_safe}" />
      <Thread name="thread" pose="{stud_pose}" offset_m="0.0;0.0;0.013" n_flats="2" pitch_m="0.00175">
        <MaxTorqueZ name="finger_tight" limit_nm="0.4" />
      </Thread>
      <OpenGripper name="open_after" />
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
    <Condition ID="MaxTorqueZ">
      <input_port name="trip_count" type="int" default="1">trip when the test fails on at least this many of the last trip_window samples</input_port>
      <input_port name="trip_window" type="int" default="1">samples (control periods) the debounce looks back over</input_port>
      <input_port name="limit_nm" type="double" default="0.3">trip when |Tz| &gt; limit_nm [Nm]</input_port>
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
    <Action ID="PointCloudLocator">
      <input_port name="model_file" type="std::string">recorded example cloud (.npy or .ply), part frame</input_port>
      <input_port name="init_pose" type="Pose">initial guess of the part pose, base frame</input_port>
      <output_port name="pose" type="Pose">the matched part pose, base frame</output_port>
      <output_port name="fitness" type="double">share of model points matched</output_port>
      <output_port name="yaw_rad" type="double">the match's turn about init_pose's Z axis (rad), within +-symmetry/2</output_port>
      <input_port name="symmetry_deg" type="double" default="360.0">the part's rotational symmetry about that axis (60 for a hex nut) [deg]</input_port>
      <input_port name="crop_radius_m" type="double" default="0.0">use only scan points this close to init_pose (0: all) [m]</input_port>
      <input_port name="method" type="std::string" default="point_to_plane">ICP error: point_to_plane, or point_to_point (which also sees a turn within a plane, e.g. a nut's yaw on its top face)</input_port>
      <output_port name="rmse_m" type="double">RMS distance of the matched points</output_port>
      <input_port name="min_fitness" type="double" default="0.5">reject a match below this fitness</input_port>
      <input_port name="max_rmse_m" type="double" default="0.002">reject a match above this RMSE [m]</input_port>
      <input_port name="max_correspondence_m" type="double" default="0.005">ICP correspondence distance [m]</input_port>
      <input_port name="voxel_m" type="double" default="0.001">down-sampling voxel (0: none) [m]</input_port>
      <input_port name="max_depth_m" type="double" default="0.5">ignore depth beyond this [m]</input_port>
      <input_port name="stride" type="int" default="2">use every n-th pixel</input_port>
      <input_port name="settle_s" type="double" default="0.2">wait before the capture [s]</input_port>
    </Action>
    <Decorator ID="Thread">
      <input_port name="pose" type="Pose">grip pose on the nut's flats</input_port>
      <input_port name="offset_m" type="std::vector&lt;double&gt;" default="0.0;0.0;0.0">added to the grip position, base frame [m]</input_port>
      <input_port name="n_flats" type="int" default="2">flats (60 deg each) turned per step</input_port>
      <input_port name="pitch_m" type="double" default="0.00175">thread pitch (M12 coarse: 1.75 mm) [m]</input_port>
      <input_port name="grip_force_n" type="double" default="40.0">grip force [N]</input_port>
      <input_port name="release_width_m" type="double" default="0.026">finger separation when letting go between turns [m]</input_port>
      <input_port name="max_steps" type="int" default="40">give up (open the fingers, then FAILURE) after this many turns without the limit</input_port>
      <input_port name="angular_speed_radps" type="double" default="0.5">wrist speed [rad/s]</input_port>
      <input_port name="approach_angular_speed_radps" type="double" default="1.0">wrist speed on the way to the nut [rad/s]</input_port>
      <input_port name="speed_mps" type="double" default="0.05">linear speed of the moves to the nut and back between turns [m/s]</input_port>
      <input_port name="turn_speed_mps" type="double" default="0.01">linear speed limit of the guarded turn (authors' code: 0.01 m/s) [m/s]</input_port>
      <input_port name="accel_mps2" type="double" default="0.5">linear acceleration of every move [m/s^2]</input_port>
      <input_port name="release_force_n" type="double" default="20.0">gripper force limit while releasing [N]</input_port>
      <input_port name="settle_s" type="double" default="0.5">settle before biasing the wrist sensor [s]</input_port>
      <input_port name="min_grip_width_m" type="double" default="0.0">beyond the paper: after every grip, fail (fingers opened) when they closed narrower than this: the nut is no longer between them; 0 does not check, as the paper [m]</input_port>
      <input_port name="hold_force_n" type="double" default="0.0">beyond the paper: after a turn that ended with the hand pressing down harder than this (Fz &lt; -hold_force_n: the nut did not go down with it) the next turn adds no descent; 0 descends pitch x n_flats / 6 every turn, as the paper [N]</input_port>
    </Decorator>
  </TreeNodesModel>
</root>
