# Beyond the paper: find a hole's centre along base X by touching its walls with the empty
# fingers, and write it to probed_pose ({/hole_probed} unless the call says otherwise): x and y
# from the touches (they run along X at the located hole's y), the height from the located hole,
# the rotation the TCP had at the touch. Why X only: on this cell the camera's error (hand-eye
# and intrinsics, the same for every view at the same distance, docs/sensors.md) shifts the
# located part and the located hole alike. Along Y (along the finger pads) the part is grasped
# off-centre by that shift and carried to a hole located off by the same shift, so the two
# cancel; along X (the closing direction) the fingers centre the part, so the hole's error is
# left whole (traced: 2.1 mm in X, 0.2 mm in Y, bearing seed 70100). The two touches are made
# with the same two fingers at the same separation, so the fingers' offsets cancel in the
# midpoint (MidPose); so do the arm's own kinematic and TCP errors, which are the same at the
# probe and at the insertion a few millimetres above it.
# The same probe finds a stud's (or a shaft's) axis: open the fingers wider than the stud
# (finger_sep_m) so that they straddle it; moving +X, the -X finger's inner face meets the stud,
# moving -X the +X finger's does, and the midpoint is again the centre (trees/robust/nut.yaml,
# probed_pose "{/stud_probed}").
subtree: probe_hole_x
ports:
  hole_pose: Pose            # the located hole (centre at the plate top)
  finger_sep_m: 0.010        # fingers this far apart: on the simulated cell the two walls of the bearing's hole
                             # are then met 6.1-6.3 mm apart (the corners of the fingers' flat faces on the
                             # round wall; measured, 20 development trials, since the fingers meet the wall:
                             # before 2026-12-24 they went through it, 9.4 mm), about 3.1 mm either side
  tip_depth_m: 0.004         # the finger tips this far below the plate top (they sit 12 mm below the TCP)
  tips_below_tcp_m: 0.012    # cell.yaml gripper pad_half_m z: the TCP is between the pad centres
  reach_m: 0.012             # longest travel to the first wall (3.1 mm plus the camera's 2.4 mm, plus margin)
  across_max_m: 0.03         # longest travel on to the other wall, and the most the two touches may lie apart
                             # (for the bearing's hole and these fingers they lie 6.1-6.3 mm apart, so the
                             # travel after the 2 mm back off the first is 4.1-4.3 mm)
  wall_n: 2.0                # a wall when |Fx| exceeds this
  probe_speed_mps: 0.005     # slow: the guard stops within 0.01 mm
  settle_s: 0.3
  finger_speed_mps: 0.05     # the fingers set to finger_sep_m (empty: the 2F-85's range is 0.02-0.15 m/s)
  move_speed_mps: 0.1        # the move over the hole (free space)
  above_m: 0.03              # the TCP this high over the located hole on the move over it (the tips 12 mm lower)
  out_speed_mps: 0.05        # the move up out of the hole
  out_accel_mps2: 0.5
  down_speed_mps: 0.02       # the guarded moves down into the hole (free space unless the hole is not there)
  deeper_speed_mps: 0.01
  off_speed_mps: 0.01        # the 2 mm moves back off a wall
  lead_m: 0.0                # before the slow touch of the first wall, this much of the way at lead_speed_mps
                             # (guarded alike); a wall met in the lead (or a lead that fails otherwise) sends
                             # the fingers back to where it began (MeasureTcp, MoveAbs) and the slow touch
                             # finds the wall from there. reach_m counts from where the lead ended
  across_lead_m: 0.0         # the same before the second wall, whose distance the hole's size fixes (the
                             # camera's error moves both walls alike); across_max_m counts from the lead's end
  lead_speed_mps: 0.05
  probed_pose: {type: Pose, default: "{/hole_probed}", doc: "the blackboard entry the centre is written to (the nut tree names /stud_probed)"}
root:
  sequence:
    name: probe
    children:
      - SetGripperOpen: {name: fingers, width_m: "{finger_sep_m}", speed_mps: "{finger_speed_mps}"}
      - MoveAbs: {name: above, pose: "{hole_pose}", offset_z_m: "{above_m}", speed_mps: "{move_speed_mps}"}
      - BiasWrench: {name: bias_down, settle_s: "{settle_s}"}
      # down into the hole, guarded: a finger that lands on the plate means the hole is not where
      # the camera says (for the bearing's hole, about 3 mm off); fail rather than press on the plate
      - until:
          name: into_hole
          on_trip: failure
          guard: {MaxForce: {name: blocked, limit_n: 5.0}}
          do: {MoveAbs: {name: down, pose: "{hole_pose}", offset_z_m: "{tips_below_tcp_m}", speed_mps: "{down_speed_mps}"}}
      - until:
          name: deeper
          on_trip: failure
          guard: {MaxForce: {name: blocked_deeper, limit_n: 5.0}}
          do: {MoveRel: {name: down, axis: -z, distance_m: "{tip_depth_m}", speed_mps: "{deeper_speed_mps}"}}
      - BiasWrench: {name: bias_px, settle_s: "{settle_s}"}
      - MeasureTcp: {name: lead_px_from, pose: "{lead_px_start}"}
      - fallback:
          name: lead_px
          children:
            - until:
                name: lead_px_free
                on_trip: failure
                guard: {WrenchThreshold: {name: early_px, axis: fx, trip_when: abs_above, limit: "{wall_n}"}}
                do: {MoveRel: {name: lead_px_move, axis: x, distance_m: "{lead_m}", speed_mps: "{lead_speed_mps}"}}
            - MoveAbs: {name: lead_px_back, pose: "{lead_px_start}", speed_mps: "{off_speed_mps}"}
      - until:
          name: to_wall_px
          on_complete: failure       # no wall within reach: not in the hole
          guard: {WrenchThreshold: {name: wall_px, axis: fx, trip_when: abs_above, limit: "{wall_n}"}}
          do: {MoveRel: {name: across_px, axis: x, distance_m: "{reach_m}", speed_mps: "{probe_speed_mps}"}}
      - MeasureTcp: {name: at_wall_px, pose: "{/wall_px}"}
      - MoveRel: {name: off_px, axis: -x, distance_m: 0.002, speed_mps: "{off_speed_mps}"}
      - BiasWrench: {name: bias_nx, settle_s: "{settle_s}"}
      - MeasureTcp: {name: lead_nx_from, pose: "{lead_nx_start}"}
      - fallback:
          name: lead_nx
          children:
            - until:
                name: lead_nx_free
                on_trip: failure
                guard: {WrenchThreshold: {name: early_nx, axis: fx, trip_when: abs_above, limit: "{wall_n}"}}
                do: {MoveRel: {name: lead_nx_move, axis: -x, distance_m: "{across_lead_m}", speed_mps: "{lead_speed_mps}"}}
            - MoveAbs: {name: lead_nx_back, pose: "{lead_nx_start}", speed_mps: "{off_speed_mps}"}
      - until:
          name: to_wall_nx
          on_complete: failure
          guard: {WrenchThreshold: {name: wall_nx, axis: fx, trip_when: abs_above, limit: "{wall_n}"}}
          do: {MoveRel: {name: across_nx, axis: -x, distance_m: "{across_max_m}", speed_mps: "{probe_speed_mps}"}}
      - MeasureTcp: {name: at_wall_nx, pose: "{/wall_nx}"}
      - MoveRel: {name: off_nx, axis: x, distance_m: 0.002, speed_mps: "{off_speed_mps}"}
      - MoveRel: {name: out, axis: z, distance_m: 0.04, speed_mps: "{out_speed_mps}", accel_mps2: "{out_accel_mps2}"}
      - MidPose: {name: centre, a: "{/wall_px}", b: "{/wall_nx}", max_span_m: "{across_max_m}", pose: "{centre_x}"}
      - ComposePose: {name: probed, xy: "{centre_x}", z: "{hole_pose}", pose: "{probed_pose}"}
