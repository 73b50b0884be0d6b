# Beyond the paper (issues #10, #9): Algorithm 4 (trees/pulley.yaml) with a pressed spiral
# (subtrees/insert_part_spiral_pressed.yaml: press to F_p after the touch, keep pressing while
# spiralling), followed by a
# check with the cell's sensors: the pulley's top face touched with the finger tips and its
# height above the plate (touched beside the shaft) compared with the pulley's width
# (subtrees/check_pulley_seat.yaml). The paper's three tamps and twist run only when that
# check fails, and are checked again; when that fails too, a pulley that fell off the shaft is
# looked for around it, picked, inserted and checked once more (repick). Only a passed check
# reaches Verified, so `bt-assembly run` exits 0 only then. After the pick, the grasp is checked
# (subtrees/check_grasp_square.yaml: in the fingers and square; else put back and picked again).
# The paper's pulley: 32 mm (MBRFA30-2-P6) onto the 6 mm shaft, spiral search, three tamps and a
# twist. Deviation from the paper's listing: the trees open the gripper
# before going to the safe pose (moving away while holding would pull the pulley off).
tree: pulley_robust
task: pulley
include: [subtrees/insert_part_spiral_pressed.yaml, subtrees/check_pulley_seat.yaml, subtrees/check_grasp_square.yaml]
root:
  sequence:
    name: pulley
    children:
      - MoveAbs: {name: start, pose: "{x_safe}"}
      - OpenGripper: {name: open}
      - MoveAbs: {name: to_shaft_view, pose: "{shaft_view}"}
      - CircleLocator: {name: locate_shaft, diameter_m: 0.006, distance_m: "{shaft_view_distance_m}",
                        pose: "{shaft_pose}"}
      - MoveAbs: {name: to_pulley_view, pose: "{pulley_view}"}
      - CircleLocator: {name: locate_pulley, diameter_m: 0.032, distance_m: "{pulley_view_distance_m}",
                        pose: "{pulley_pose}"}
      - Pickpart: {name: pick, pose: "{pulley_pose}", diameter_m: 0.032, pick_depth_m: -0.003,  # pad tips 1 mm above the tray
                   lift_m: 0.005}        # the grasp check's lift_m: the four 0.005s change together
      # beyond the paper: a pulley not in the fingers, or tilted in them after the pick (as the
      # paper's pivoted), is found by its grip width and by setting it back on the tray
      # (subtrees/check_grasp_square.yaml), and put back and picked again, once
      - fallback:
          name: grasp
          children:
            - check_grasp_square: {name: check_grasp, lift_m: 0.005}
            - timeout:
                name: regrasp
                duration_s: 40         # open, view, look, pick and check: ~15 s
                child:
                  sequence:
                    name: put_back_and_pick_again
                    children:
                      - OpenGripper: {name: put_back}       # it stands on the tray: let it settle there
                      - MoveRel: {name: clear, axis: z, distance_m: 0.05, speed_mps: 0.1}
                      - MoveAbs: {name: to_pulley_view_again, pose: "{pulley_view}"}
                      - CircleLocator: {name: locate_pulley_again, diameter_m: 0.032, distance_m: "{pulley_view_distance_m}",
                                        pose: "{pulley_pose}"}
                      - Pickpart: {name: pick_again, pose: "{pulley_pose}", diameter_m: 0.032, pick_depth_m: -0.003,
                                   lift_m: 0.005}
                      - check_grasp_square: {name: check_grasp_again, lift_m: 0.005}
            - force_failure:
                name: let_go_of_tilted
                child: {OpenGripper: {name: release_tilted}}
      - insert_part_spiral_pressed:
          name: insert
          insert_pose: "{shaft_pose}"
          dz_m: 0.02
          f_touch_n: 1.0           # F_t
          f_press_n: 2.0           # F_p (beyond the paper: press before the spiral)
          f_drop_n: 1.0            # F_d
          f_insert_n: 6.0          # F_i (the paper: 2 N). After the spiral the held pulley sits
                                   # on the shaft's top edge; at 2 N the push stopped within
                                   # 0.3 mm and 3 of 10 released pulleys fell off the shaft
                                   # (dropped); at 6 N 4 of 10 are pushed 25 mm down the shaft
                                   # while held, the other 6 still stop on the edge and are tamped
                                   # down, 10 of 10 assembled. Chosen on development seeds
                                   # 620000-620009 (docs/trees.md); reported seeds are others.
          d_max_m: 0.06            # from 20 mm above the shaft top down to the plate
          push_max_m: 0.025        # keeps the push's target above the cell's workspace floor (z 0.025 m)
      - OpenGripper: {name: release}
      - MoveAbs: {name: safe, pose: "{x_safe}"}
      # check first; tamp and twist only a pulley the check did not find seated, and check
      # again. Pushed 25 mm down the shaft at F_i 6 N and released there, the pulley is seated
      # at the release in most trials (traced on development seeds 730000-730019, docs/trees.md
      # "Pulley: check before the tamps"); the tamps and the twist cost about 37 s each time
      - SetGripperOpen: {name: finger_sep_check, width_m: 0.018}   # tips on the face, clear of the shaft
      - fallback:
          name: seated
          children:
            - check_pulley_seat: {name: check, shaft_pose: "{shaft_pose}"}
            - sequence:
                name: tamp_and_check
                children:
                  - SetGripperOpen: {name: finger_sep, width_m: 0.010}           # d_fingerSep
                  # three tamps along lab Y (perpendicular to the finger opening), then on the shaft
                  - TampWithForceLimit: {name: tamp_minus, pose: "{shaft_pose}", offset_m: [0, -0.010, 0.03], dz_m: 0.06,
                                         guard: {MaxForce: {name: touch, limit_n: 10.0}}}
                  - TampWithForceLimit: {name: tamp_plus, pose: "{shaft_pose}", offset_m: [0, 0.010, 0.03], dz_m: 0.06,
                                         guard: {MaxForce: {name: touch, limit_n: 10.0}}}
                  - TampWithForceLimit: {name: tamp_centre, pose: "{shaft_pose}", offset_m: [0, 0, 0.03], dz_m: 0.06,
                                         guard: {MaxForce: {name: touch, limit_n: 10.0}}}
                  - OpenGripper: {name: open_for_twist}
                  - Twist: {name: twist, pose: "{shaft_pose}", offset_m: [0, 0, -0.012], theta_osc_rad: 0.35, n_osc: 3}
                  - SetGripperOpen: {name: finger_sep_check_again, width_m: 0.018}
                  - check_pulley_seat: {name: check_tamped, shaft_pose: "{shaft_pose}"}
            # beyond the paper: a pulley that fell off the shaft (the simulator's `dropped`, the
            # paper's commonest pulley failure) is looked for on the plate around the shaft, picked
            # up again, inserted and checked once more; one attempt, bounded in HAL time
            - timeout:
                name: repick
                duration_s: 120        # look, pick, spiral (~12 s), release and check: ~60 s
                child:
                  sequence:
                    name: find_and_reinsert
                    children:
                      - MoveAbs: {name: to_shaft_view_again, pose: "{shaft_view}"}
                      # a pulley lying flat: its top 10 mm above the plate, 42 mm below the shaft's
                      # top (52 mm above the plate, sim/data/board.yaml), to which the view distance is
                      - Script: {name: dropped_distance, code: "dropped_distance_m := shaft_view_distance_m + 0.042"}
                      - CircleLocatorNear: {name: locate_dropped_pulley, diameter_m: 0.032, distance_m: "{dropped_distance_m}",
                                            around_pose: "{shaft_pose}",
                                            exclude_radius_m: 0.018,   # not one still on the shaft (16 mm + the shaft's 3 mm, less 1)
                                            search_radius_m: 0.15, pose: "{dropped_pose}"}
                      - Pickpart: {name: repick_pulley, pose: "{dropped_pose}", diameter_m: 0.032, pick_depth_m: -0.003}
                      - insert_part_spiral_pressed:
                          name: insert_again
                          insert_pose: "{shaft_pose}"
                          dz_m: 0.02
                          f_touch_n: 1.0
                          f_press_n: 2.0
                          f_drop_n: 1.0
                          f_insert_n: 6.0
                          d_max_m: 0.06
                          push_max_m: 0.025
                      - OpenGripper: {name: release_again}
                      - MoveAbs: {name: safe_again, pose: "{x_safe}"}
                      - SetGripperOpen: {name: finger_sep_repicked, width_m: 0.018}
                      - check_pulley_seat: {name: check_repicked, shaft_pose: "{shaft_pose}"}
            # the re-pick failed or ran out of time: let go, and still fail
            - force_failure:
                name: let_go
                child: {OpenGripper: {name: release_after_failure}}
      - Verified: {name: verified, evidence: "pulley top at its seat height, touched"}
      - MoveAbs: {name: finish, pose: "{x_safe}"}
