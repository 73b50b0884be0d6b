# The robust bearing tree (trees/robust/bearing.yaml) with the online failure predictor (issue #10):
# the tilt-in's contact (touch, tilt back, push) runs under PredictFailure
# (subtrees/insert_tilt_watched.yaml), a model of the wrench and TCP trained on recorded
# trials with `bt-assembly train-predictor`. When it predicts that this insertion will end
# not assembled, the insertion is stopped with the bearing still in the fingers, and the tree
# lifts it out, re-centres over the located hole and inserts it straight with the spiral
# search (Algorithm 1, the other strategy), then checks the seat. A jam the predictor missed
# is found by the check and goes to the regrasp recovery of trees/robust/bearing.yaml.
# The model file and the threshold are ports of the subtree call below (docs/verification.md
# says how the shipped model was trained and what it scored on held-out trials).
tree: bearing_predict
task: bearing
include: [subtrees/insert_tilt_watched.yaml, ../subtrees/insert_part_spiral.yaml, subtrees/check_bearing_seat.yaml]
root:
  sequence:
    name: bearing
    children:
      - MoveAbs: {name: start, pose: "{x_safe}"}
      - OpenGripper: {name: open}
      - MoveAbs: {name: to_bearing_view, pose: "{bearing_view}"}
      - CircleLocator: {name: locate_bearing, diameter_m: 0.050, distance_m: "{bearing_view_distance_m}",
                        pose: "{bearing_pose}"}
      - MoveAbs: {name: to_hole_view, pose: "{hole_view}"}
      - CircleLocator: {name: locate_hole, diameter_m: 0.0362, distance_m: "{hole_view_distance_m}",
                        pose: "{hole_pose}"}
      - Pickpart: {name: pick, pose: "{bearing_pose}", diameter_m: 0.050, pick_depth_m: 0.0}
      - fallback:
          name: assemble
          children:
            - sequence:
                name: tilt_in
                children:
                  - insert_tilt_watched:
                      name: insert
                      hole_pose: "{hole_pose}"
                      dz_m: 0.03
                      tilt_rad: 0.1745         # 10 deg
                      diameter_m: 0.0362
                      part_offset_m: 0.016
                      f_touch_n: 2.0
                      f_insert_n: 5.0
                      d_max_m: 0.04
                      model: trees/data/bearing_predictor.joblib
                      threshold: 0.98            # the model's --threshold auto (docs/verification.md)
                  - OpenGripper: {name: open_after}
                  - SetGripperOpen: {name: finger_sep, width_m: 0.010}
                  - TampWithForceLimit:
                      name: tamp
                      pose: "{hole_pose}"
                      offset_m: [0, 0, 0.03]
                      dz_m: 0.03
                      guard: {MaxForce: {name: touch, limit_n: 15.0}}
                  - check_bearing_seat: {name: check, hole_pose: "{hole_pose}"}
            - sequence:
                name: recover_predicted
                children:
                  - EndedBy: {name: predicted, action: watch, ended_by: guard}   # only after the predictor's abort
                  - timeout:
                      name: retry_straight
                      duration_s: 60.0           # bound in HAL time (the spiral insertion takes ~10-20 s)
                      child:
                        sequence:
                          name: retry
                          children:
                            # the bearing is still held: lift it clear of the hole, slowly
                            - MoveRel: {name: lift_out, delta_m: [0, 0, 0.03], speed_mps: 0.01}
                            - insert_part_spiral:
                                name: insert_retry
                                insert_pose: "{hole_pose}"
                                dz_m: 0.03
                                f_touch_n: 2.0
                                f_drop_n: 1.0
                                f_insert_n: 5.0
                                d_max_m: 0.04
                                push_max_m: 0.02
                            - OpenGripper: {name: release}
                            - MoveRel: {name: retract, delta_m: [0, 0, 0.04], speed_mps: 0.05}
                            - SetGripperOpen: {name: finger_sep_retry, width_m: 0.010}
                            - check_bearing_seat: {name: check_retry, hole_pose: "{hole_pose}"}
            - timeout:
                name: recover_jam
                duration_s: 90.0             # bound in HAL time (a first attempt takes ~20 s)
                child:
                  sequence:
                    name: recover
                    children:
                      # over the hole's centre, at the height where the tips touched the flange
                      - ComposePose: {name: regrasp_pose, xy: "{hole_pose}", z: "{flange_touch_b}", pose: "{regrasp_at}"}
                      # a jam that does not come out when pulled ends the recovery (FAILURE) at
                      # 40 N, half the safety layer's 80 N cap, instead of the arm pulling on it
                      # until the protective stop (all 20 robust bearing trials at c7f529e)
                      - until:
                          name: pull_out
                          on_trip: failure
                          guard: {MaxForce: {name: stuck, limit_n: 40.0}}
                          do:
                            sequence:
                              name: regrasp_and_insert
                              children:
                                - Pickpart: {name: regrasp, pose: "{regrasp_at}", diameter_m: 0.050,
                                             pick_depth_m: 0.005}  # the touch was tips-on-flange: close 5 mm lower
                                - insert_part_spiral:
                                    name: insert_straight
                                    insert_pose: "{hole_pose}"
                                    dz_m: 0.03
                                    f_touch_n: 2.0
                                    f_drop_n: 1.0
                                    f_insert_n: 5.0
                                    d_max_m: 0.04
                                    push_max_m: 0.02
                      - OpenGripper: {name: release}
                      - MoveRel: {name: retract, delta_m: [0, 0, 0.04], speed_mps: 0.05}
                      - SetGripperOpen: {name: finger_sep_again, width_m: 0.010}
                      - check_bearing_seat: {name: check_again, hole_pose: "{hole_pose}"}
            # the recovery failed too: let go before failing, as trees/robust/bearing.yaml does
            # (without it, all 100 trials of the 2026-12-24 predictor campaign at 79ccd00 ended
            # with the fingers closed on a tipped bearing, docs/verification.md)
            - force_failure:
                name: let_go
                child: {OpenGripper: {name: release_after_failure}}
      - Verified: {name: verified, evidence: "flange seated: height and level checked by touch"}
      - MoveAbs: {name: finish, pose: "{x_safe}"}
