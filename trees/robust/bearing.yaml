# Beyond the paper (issue #10): Algorithm 3 with the hole found by touch, a straight insertion,
# a check of its result with the cell's sensors, and a recovery from a jam.
#   probe   - before the pick, the empty fingers touch the hole's walls along X and take the
#             midpoint (subtrees/probe_hole_x.yaml): the camera's error along X (1-2.4 mm on
#             this cell, docs/sensors.md) is larger than the ~0.9 mm the bearing's and the hole's
#             chamfers capture, and it is what sent the paper's tilt-in off the hole (docs/trees.md,
#             "Bearing: why the tilt-in missed"). Along Y the camera's error cancels (the part is
#             grasped off by it and the hole located off by it).
#   grasp   - after the pick, the bearing in the fingers (their width) and held square: lifted
#             3 mm and set back on the tray at 20 mm/s (0.3 s of settling before its bias), it
#             must meet it 3 mm lower, within 0.5 mm (about 2 deg)
#             (subtrees/check_grasp_square.yaml); if not, put back, looked at, picked and checked
#             again, once (since 852a250; docs/verification.md, "Recovery").
#   insert  - straight down over the probed centre: touch (2 N), settle and bias, push to 20 N.
#             Grasped with the finger tips level with the flange's lower face, the descent
#             takes the bearing to within about 0.7 mm of its seat before the tips meet the
#             plate (grasped at the flange's top, as before 2026-12-23, the tips stood 6 mm
#             below the flange and the bearing was released 6-7 mm up).
#   tamp    - only when the first check (verify, below) fails, and a second touch of flange b
#             does not find it seated (when a read seated and b high), then checked again: two
#             tamps at 30 N, 8 mm to +X and to -X (the fingers' closing axis, about which a
#             bearing released by opening fingers cocks): a cocked bearing is pushed level as it
#             is pushed down, the paper's pulley pattern turned onto X (a third, on the centre,
#             until 2026-12-24: it never went lower than both; docs/trees.md, "Bearing: two tamps, a
#             lead, faster guarded moves").
#             The 20 N push and the 30 N tamps (the paper: 5 N and 15 N) were chosen on
#             development seeds 70100-70107 (docs/trees.md); reported seeds are other ones.
#   speeds  - free-space moves at 0.25 m/s and 1.2 m/s^2 (ur_rtde moveL's defaults; 0.25 m/s is
#             the safety layer's cap; the paper's offset moves ran at 0.05), empty fingers at
#             0.15 m/s (the 2F-85's top speed), set while the arm moves (parallel); guarded
#             touches at 10 mm/s (the probe's wall touches at 20 mm/s: the stop distance is the
#             same at both walls and cancels in the midpoint); 0.15 s of settling before each
#             bias (measured: the reading is within 0.15 N of its final value by then); the first
#             check's touches start 3 mm above what they expect to meet, and where a touch starts
#             higher, its first part runs at 50 mm/s, guarded alike (a lead); the hole is
#             looked at and probed before the bearing is looked at, so the arm crosses the cell
#             once less (docs/trees.md, "Bearing: faster where nothing touches", "Bearing: less
#             waiting" and "Bearing: under the paper's 20 s").
#   verify  - touch the plate beside the hole and the flange top at two points 24 mm apart
#             with the finger tips (guarded moves, F/T sensor), and compare TCP heights: seated,
#             the flange top is its thickness (6 mm, sim/data/board.yaml) above the plate, and
#             level (2 deg over 24 mm = 0.84 mm), each less a 0.1 mm guard band; a wedged bearing
#             stands millimetres high.
#   recover - a jam (or tilt) found by the check: regrasp the flange over the probed centre
#             with the fingers turned to close along Y, rock it +-0.05 rad about the tool's Y
#             and X axes while lifting 1 mm a step, press it down (25 N), release, tamp and
#             check again. One recovery, bounded in HAL time; when it fails too, the tree
#             fails. It replaced a regrasp and straight pull-out, which a wedged bearing held
#             past 40 N (1 of 7 saved, fresh seeds 440000+); chosen on development seeds 1 and
#             70100-70102 with a 3 mm miss injected (docs/trees.md).
#   dropped - before the jam recovery: a bearing not in the hole at all (released beside it,
#             or let go on the way: the fingers are found open over the hole, before anything
#             goes down it) is looked for on the plate around the hole, picked up with the
#             fingers along X as at the first pick, inserted and checked again, once
#             (docs/verification.md, "Recovery").
# Only a passed check reaches Verified: `bt-assembly run` exits 0 only then (docs/verification.md).
# Tolerances are choices, documented in docs/verification.md; none was tuned on reported seeds.
tree: bearing_robust
task: bearing
include: [subtrees/probe_hole_x.yaml, subtrees/check_bearing_seat.yaml, subtrees/insert_bearing_straight.yaml,
          subtrees/check_grasp_square.yaml]
root:
  sequence:
    name: bearing
    children:
      - MoveAbs: {name: start, pose: "{x_safe}"}
      - OpenGripper: {name: open, speed_mps: 0.15}
      # the hole first, then the bearing: the probe needs only the hole, and the bearing's view
      # lies on the way from the hole to the bearing (one traverse of the cell fewer)
      - MoveAbs: {name: to_hole_view, pose: "{hole_view}"}
      - CircleLocator: {name: locate_hole, diameter_m: 0.0362, distance_m: "{hole_view_distance_m}",
                        pose: "{hole_pose}"}
      # walls touched at 20 mm/s: the tree assembled 94/100 with the probe at 10 mm/s (e1af40c,
      # fresh seeds 750000-750099) and 94/100 at 5 mm/s (c1e19ed, 760000-760099), and at 20 mm/s
      # the midpoints of 20 development seeds moved by at most 0.017 mm from 10 mm/s (the
      # stop distance is the same at both walls); the second wall, 6.1-6.3 mm from the first less
      # the 2 mm back off it, after a 2 mm lead at 50 mm/s (5.5 mm until the fingers met the wall,
      # 2026-12-24, when it was 9.4 mm from the first); the moves down into the hole at
      # 50 mm/s; empty fingers at the 2F-85's top speed, 0.15 m/s; free moves at 0.25 m/s
      # (docs/trees.md, "Bearing: faster where nothing touches", "Bearing: under the paper's 20 s")
      # a probe that fails (a finger met the plate or the hole's edge on the way down: the hole is
      # about 3 mm or more from where the camera put it; or no wall within reach, or walls too far apart) is tried
      # once more after a fresh look from the hole view, within 40 s of HAL time; a second
      # failure fails the tree before the bearing is picked (docs/verification.md, "Recovery")
      # the fingers set for the probe while the arm moves over the hole
      - parallel:
          name: to_probe
          children:
            - SetGripperOpen: {name: probe_fingers, width_m: 0.010, speed_mps: 0.15}
            - MoveAbs: {name: over_hole, pose: "{hole_pose}", offset_z_m: 0.022}
      - fallback:
          name: find_hole
          children:
            - probe_hole_x: {name: probe_hole, hole_pose: "{hole_pose}", probe_speed_mps: 0.02, finger_speed_mps: 0.15,
                            move_speed_mps: 0.25, out_speed_mps: 0.25, above_m: 0.022, settle_s: 0.15,
                            down_speed_mps: 0.05, deeper_speed_mps: 0.05, off_speed_mps: 0.05, out_accel_mps2: 1.2,
                            across_lead_m: 0.002}
            - timeout:
                name: relocate_hole
                duration_s: 40.0
                child:
                  sequence:
                    name: relocate
                    children:
                      # straight up first: the tips may rest on the plate or sit in the hole
                      - MoveRel: {name: clear, delta_m: [0, 0, 0.03], speed_mps: 0.05}
                      - MoveAbs: {name: back_to_hole_view, pose: "{hole_view}"}
                      - CircleLocator: {name: locate_hole_again, diameter_m: 0.0362, distance_m: "{hole_view_distance_m}",
                                        pose: "{hole_pose}"}
                      - probe_hole_x: {name: probe_again, hole_pose: "{hole_pose}", probe_speed_mps: 0.02,
                                      finger_speed_mps: 0.15, move_speed_mps: 0.25, out_speed_mps: 0.25, above_m: 0.022, settle_s: 0.15,
                                      down_speed_mps: 0.05, deeper_speed_mps: 0.05, off_speed_mps: 0.05, out_accel_mps2: 1.2,
                                      across_lead_m: 0.002}
      # the fingers opened fully (as they were for every look before) while the arm moves
      - parallel:
          name: to_bearing_view
          children:
            - OpenGripper: {name: view_fingers, speed_mps: 0.15}
            - MoveAbs: {name: bearing_view, pose: "{bearing_view}"}
      - CircleLocator: {name: locate_bearing, diameter_m: 0.050, distance_m: "{bearing_view_distance_m}",
                        pose: "{bearing_pose}"}
      # the TCP 6 mm above the flange's top (pick_depth_m -0.006; the paper's listing leaves
      # z_pick open, this tree had 0): the finger tips, 12 mm below the TCP, are then level with
      # the flange's lower face, not 6 mm below it, so nothing but the bearing stops the
      # straight descent: it ends with the bearing held 0.7 mm above its seat instead of the
      # tips on the plate and the bearing 6.7 mm up, where it cocked as the fingers opened
      # (traced, development seed 650002). Development seeds 650000-650039: 31/40 assembled
      # at 0, 36/40 at -0.004, 39/40 at -0.006 (docs/trees.md, "Bearing: grasp height")
      # the fingers opened for the grasp while the arm moves over the bearing
      - parallel:
          name: to_bearing
          children:
            - SetGripperOpen: {name: pick_fingers, width_m: 0.070, speed_mps: 0.15}
            - MoveAbs: {name: over_bearing, pose: "{bearing_pose}", offset_z_m: 0.05}
      - Pickpart: {name: pick, pose: "{bearing_pose}", diameter_m: 0.050, pick_depth_m: -0.006, speed_mps: 0.25,
                   descend_speed_mps: 0.25, accel_mps2: 1.2,
                   lift_m: 0.003}        # the grasp check's lift_m: the four 0.003s change together
      # beyond the paper (issue #10, "part tilted in the grasp"): the bearing in the fingers and
      # held square, by its grip width and by setting it back on the tray
      # (subtrees/check_grasp_square.yaml); on development seed 790300 a bearing turned 8 or
      # 15 deg in the fingers ended jammed, whatever the tamps and the jam recovery did
      # (docs/verification.md, "Recovery").
      # Not square: put back, looked at again, picked and checked again, once. Lifted 3 mm, set
      # back down at 20 mm/s; square within 0.5 mm: 1.6 deg on the housing's 18 mm radius by hand
      # (its rim is what meets the tray), about 2 deg measured. 0.3 s of settling before the bias: at 0.15 s the
      # touch tripped on the 3 mm lift's ringing in 3 of 20 development trials (790300-790319;
      # none at 0.3 s). Touch at 2 N (the bearing's F_touch; the subtree's 1 N is the pulley's):
      # the touch's own start reads 0.8 N on the wrist (median of 300 trials, up to 1.0 N: the
      # 0.86 kg below the sensor started at 0.5 m/s^2 on the soft wrist rings to twice its m a),
      # and at 1 N 3 of those 300 (852a250) tripped before the tray. Cost about 0.6 s a trial (docs/verification.md, "Recovery")
      - fallback:
          name: grasp
          children:
            - check_grasp_square: {name: check_grasp, lift_m: 0.003, min_width_m: 0.047, max_width_m: 0.052,
                                   tolerance_m: 0.0005, travel_m: 0.006, touch_speed_mps: 0.02, settle_s: 0.3, f_touch_n: 2.0,
                                   up_speed_mps: 0.25, up_accel_mps2: 1.2}
            - timeout:
                name: regrasp
                duration_s: 30         # open, view, look, pick and check: 4.3 s measured
                child:
                  sequence:
                    name: put_back_and_pick_again
                    children:
                      - OpenGripper: {name: put_back, speed_mps: 0.15}   # it stands on the tray: let it settle there
                      - MoveRel: {name: clear, axis: z, distance_m: 0.05, speed_mps: 0.25}
                      - MoveAbs: {name: to_bearing_view_again, pose: "{bearing_view}"}
                      - CircleLocator: {name: locate_bearing_again, diameter_m: 0.050, distance_m: "{bearing_view_distance_m}",
                                        pose: "{bearing_pose}"}
                      - parallel:
                          name: to_bearing_again
                          children:
                            - SetGripperOpen: {name: pick_fingers_again, width_m: 0.070, speed_mps: 0.15}
                            - MoveAbs: {name: over_bearing_again, pose: "{bearing_pose}", offset_z_m: 0.05}
                      - Pickpart: {name: pick_again, pose: "{bearing_pose}", diameter_m: 0.050, pick_depth_m: -0.006,
                                   speed_mps: 0.25, descend_speed_mps: 0.25, accel_mps2: 1.2, lift_m: 0.003}
                      - check_grasp_square: {name: check_grasp_again, lift_m: 0.003, min_width_m: 0.047, max_width_m: 0.052,
                                             tolerance_m: 0.0005, travel_m: 0.006, touch_speed_mps: 0.02, settle_s: 0.3, f_touch_n: 2.0,
                                             up_speed_mps: 0.25, up_accel_mps2: 1.2}
            - force_failure:
                name: let_go_of_tilted
                child: {OpenGripper: {name: release_tilted}}
      - fallback:
          name: assemble
          children:
            - insert_bearing_straight: {name: straight_in, hole_pose: "{/hole_probed}"}
            # a bearing that is not in the hole at all (the simulator's `dropped`: released beside
            # it, or fallen from the fingers on the way) is looked for on the plate around the
            # hole from the hole view, picked up, inserted and checked once more; one attempt,
            # bounded in HAL time. Before the jam recovery: for a jam (the commoner failure) the
            # look finds nothing beside the hole in a few seconds, and the recovery's reason is the
            # one the trial ends with; a bearing released beside the hole is not first regrasped
            # where it is not. A bearing whose axis is within the hole (jammed, or hanging
            # on its edge) is not taken: lifted out by the unguarded moves of a pick, a wedged one
            # would pull on the arm; one whose axis is outside the hole has its weight over the
            # plate and stands on it (a drop forced 24 mm off the axis stood level)
            - timeout:
                name: repick
                duration_s: 60         # open, clear, look, pick, insert and check: 11-13 s measured, 24 s with the tamps
                child:
                  sequence:
                    name: find_and_reinsert
                    children:
                      # up first, then the fingers opened (open after the release, or closed on
                      # nothing after a let-go on the way): they sweep nothing as they open
                      - MoveRel: {name: clear_to_look, axis: z, distance_m: 0.03, speed_mps: 0.05}
                      - OpenGripper: {name: let_go_to_look, speed_mps: 0.15}
                      - MoveAbs: {name: to_hole_view_again, pose: "{hole_view}"}
                      # a bearing standing on the plate: its flange top 16 mm above the plate top
                      # (the housing's 10 mm below the flange and the flange's 6 mm,
                      # sim/data/board.yaml), so 16 mm nearer the camera than the plate
                      - Script: {name: dropped_distance, code: "dropped_distance_m := hole_view_distance_m - 0.016"}
                      - CircleLocatorNear: {name: locate_dropped_bearing, diameter_m: 0.050, distance_m: "{dropped_distance_m}",
                                            around_pose: "{/hole_probed}",
                                            exclude_radius_m: 0.020,   # the hole's radius (18.1 mm) and 2 mm
                                            search_radius_m: 0.15, pose: "{dropped_pose}",
                                            # the fingers close as at the first pick: along X, the
                                            # axis the hole was probed on; the camera's error along Y
                                            # is the same here as when it located the hole, from the
                                            # same view. Turned square to the line to the hole (the
                                            # pulley's rule), a bearing lying along X from the hole
                                            # was grasped off by the camera's X error and jammed on
                                            # the hole's edge (docs/trees.md, "Bearing: a bearing not
                                            # in the hole")
                                            square_to_around: false}
                      - parallel:
                          name: to_dropped
                          children:
                            - SetGripperOpen: {name: pick_fingers_dropped, width_m: 0.070, speed_mps: 0.15}
                            - MoveAbs: {name: over_dropped, pose: "{dropped_pose}", offset_z_m: 0.05}
                      - Pickpart: {name: repick_bearing, pose: "{dropped_pose}", diameter_m: 0.050, pick_depth_m: -0.006,
                                   speed_mps: 0.25, descend_speed_mps: 0.25, accel_mps2: 1.2, lift_m: 0.003}
                      - insert_bearing_straight: {name: straight_in_again, hole_pose: "{/hole_probed}"}
            - timeout:
                name: recover_jam
                duration_s: 90.0             # bound in HAL time (a recovery takes ~30 s)
                child:
                  sequence:
                    name: recover
                    children:
                      # over the probed centre, at the height where the tips touched the flange
                      # (flange b: the check touches it first, so a check that stopped at a
                      # still measured it; a bearing let go on the way, not found beside the
                      # hole, failed straight_in before any check: {flange_touch_b} is then
                      # unwritten, and the recovery fails here)
                      - ComposePose: {name: regrasp_pose, xy: "{/hole_probed}", z: "{flange_touch_b}", pose: "{regrasp_at}"}
                      # the fingers turned 90 deg, to close along Y: the check found the flange
                      # level along Y, so a tilt is about Y and the pads take the flange on its
                      # tilt axis; the tips close 5 mm below the touched top; no lift
                      - until:
                          name: grasp
                          on_trip: failure
                          guard: {MaxForce: {name: blocked, limit_n: 40.0}}
                          do: {Pickpart: {name: regrasp, pose: "{regrasp_at}", diameter_m: 0.050, pick_depth_m: 0.005,
                                          lift_m: 0.0, yaw_rad: 1.5708}}
                      - BiasWrench: {name: bias_rock, settle_s: 0.3}
                      # rock the held bearing +-0.05 rad about the tool's Y and X axes, lifting
                      # 1 mm with each step (tool -Z is up), then press down: a wedge is held by
                      # its two contacts and does not come out on a straight pull (the 40 N
                      # pull-out before this saved 1 of 7, docs/trees.md); a torque over 4 Nm
                      # (the safety layer's cap is 6 Nm) or a press of 25 N ends it
                      - until:
                          name: rock_within
                          on_trip: failure
                          guard: {WrenchThreshold: {name: twisting, axis: torque_norm, trip_when: above, limit: 4.0}}
                          do:
                            until:
                              name: rock
                              on_trip: success
                              guard: {MaxDownForce: {name: pressed, force_n: 25.0}}
                              do:
                                sequence:
                                  name: rocking
                                  children:
                                  - MoveRel: {name: rock_py, rotation_rad: [0, 0.05, 0], delta_m: [0, 0, -0.001], frame: tool, speed_mps: 0.005, angular_speed_radps: 0.1}
                                  - MoveRel: {name: rock_ny, rotation_rad: [0, -0.10, 0], delta_m: [0, 0, -0.001], frame: tool, speed_mps: 0.005, angular_speed_radps: 0.1}
                                  - MoveRel: {name: rock_0y, rotation_rad: [0, 0.05, 0], delta_m: [0, 0, -0.001], frame: tool, speed_mps: 0.005, angular_speed_radps: 0.1}
                                  - MoveRel: {name: rock_px, rotation_rad: [0.05, 0, 0], delta_m: [0, 0, -0.001], frame: tool, speed_mps: 0.005, angular_speed_radps: 0.1}
                                  - MoveRel: {name: rock_nx, rotation_rad: [-0.10, 0, 0], delta_m: [0, 0, -0.001], frame: tool, speed_mps: 0.005, angular_speed_radps: 0.1}
                                  - MoveRel: {name: rock_0x, rotation_rad: [0.05, 0, 0], delta_m: [0, 0, -0.001], frame: tool, speed_mps: 0.005, angular_speed_radps: 0.1}
                                  - MoveRel: {name: press, delta_m: [0, 0, -0.008], speed_mps: 0.005}
                      - OpenGripper: {name: release}
                      - MoveRel: {name: retract, delta_m: [0, 0, 0.04], speed_mps: 0.05}
                      - SetGripperOpen: {name: finger_sep_again, width_m: 0.010}
                      - TampWithForceLimit:
                          name: tamp_again
                          pose: "{/hole_probed}"
                          offset_m: [0, 0, 0.03]
                          dz_m: 0.03
                          guard: {MaxForce: {name: touch, limit_n: 30.0}}
                      - check_bearing_seat: {name: check_again, hole_pose: "{/hole_probed}", move_speed_mps: 0.25, over_m: 0.045, settle_s: 0.15,
                                             plate_lead_m: 0.009, flange_lead_m: 0.014}
            # the recovery failed too: let go before failing (a blocked regrasp left the fingers
            # closed on a tipped bearing, seed 660030 at c5876c2); the failure reported is the
            # recovery's, not this cleanup's (docs/verification.md, "The nut's torque audit")
            - force_failure:
                name: let_go
                child: {OpenGripper: {name: release_after_failure}}
      - Verified: {name: verified, evidence: "flange seated: height and level checked by touch"}
      - MoveAbs: {name: finish, pose: "{x_safe}"}
