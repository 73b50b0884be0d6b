# The robust bearing's insertion (trees/robust/bearing.yaml): straight down over the probed
# hole centre, touch (2 N), settle and bias, push to 20 N, release and retract; then the seat
# check (subtrees/check_bearing_seat.yaml); when it found flange a seated and b high, b touched
# again; only when that fails too two tamps at 30 N (8 mm to +X, to -X) and the check again.
# Fails when the second check fails, and at once, over the hole, when the fingers are not closed
# on the bearing (holds). Needs the
# bearing held (Pickpart with pick_depth_m -0.006: the TCP 6 mm above the flange top) and
# writes what the check writes ({/plate_touch}, {/flange_touch_a}, {/flange_touch_b}; the second
# touch of b writes {/flange_touch_b} again), having removed those of an earlier insertion.
subtree: insert_bearing_straight
include: [check_bearing_seat.yaml]
ports:
  hole_pose: Pose            # the probed hole centre ({/hole_probed}), at the plate top
  min_width_m: 0.047         # the fingers closed on the bearing's 50 mm flange (check_grasp_square's
  max_width_m: 0.052         #   window in trees/robust/bearing.yaml); shut on nothing they close fully
root:
  sequence:
    name: straight_in
    children:
      - MoveAbs: {name: above, pose: "{hole_pose}", offset_z_m: 0.03}
      # still held, over the hole: a bearing that left the fingers on the way would send the
      # empty fingers down the hole and the push's target below the workspace floor (the safety
      # layer's stop, traced with a drop forced on the way)
      - GripWidth: {name: holds, min_m: "{min_width_m}", max_m: "{max_width_m}"}
      - BiasWrench: {name: bias, settle_s: 0.15}
      # down 6 mm at 50 mm/s, to 24 mm above the hole's top: a touch on the hole's edge ends with
      # the TCP 19.4-21.3 mm above it (docs/trees.md "Bearing: faster where nothing touches" and
      # "Bearing: under the paper's 20 s"; at most 21.26 mm in the 300 trials at f449b37); a
      # contact sooner (or a move that fails otherwise) backs the bearing 3 mm up, and the touch
      # at 10 mm/s finds the contact from there (none of those 300 trials needed it)
      - fallback:
          name: approach
          children:
            - until:
                name: approach_free
                on_trip: failure
                guard: {MaxDownForce: {name: early_contact, force_n: 2.0}}
                do: {MoveRel: {name: near, axis: -z, distance_m: 0.006, speed_mps: 0.05}}
            - MoveRel: {name: approach_back, axis: z, distance_m: 0.003, speed_mps: 0.05}
      - until:
          name: touch
          guard: {MaxDownForce: {name: contact, force_n: 2.0}}
          do: {MoveRel: {name: down, axis: -z, distance_m: 0.03, speed_mps: 0.01}}
      - BiasWrench: {name: bias_push, settle_s: 0.15}
      - until:
          name: push
          guard: {MaxDownForce: {name: seated, force_n: 20.0}}
          do: {MoveRel: {name: down, axis: -z, distance_m: 0.02, speed_mps: 0.01}}
      - SetGripperOpen: {name: release, width_m: 0.060}
      - MoveRel: {name: retract, delta_m: [0, 0, 0.04], speed_mps: 0.25, accel_mps2: 1.2}
      # the check's entries from an earlier insertion in this trial (the first one's, when a
      # re-picked bearing goes in again) must not stand in for a reading this check did not take
      - UnsetBlackboard: {name: forget_plate, key: "@plate_touch"}
      - UnsetBlackboard: {name: forget_a, key: "@flange_touch_a"}
      - UnsetBlackboard: {name: forget_b, key: "@flange_touch_b"}
      # check first; tamp only a bearing the check did not find seated, and check
      # again. Held to 0.7 mm above its seat and released there, the bearing is
      # seated by the push in most trials (all 96 assembled bearings of 100 at
      # c5876c2 went in on the first insertion); the tamps and the check again cost about
      # 7.4-7.8 s each time (13aaa6e; 11 s with the third tamp, before 2026-12-24)
      - fallback:
          name: seated
          children:
            # the touches start 3 mm above the plate and above a seated flange:
            # a flange standing higher stops the guarded move down to the touch's
            # start, and the check fails; the later checks start at the subtree's
            # heights, so a jam's flange is touched and its height is known to the
            # recovery's regrasp
            # the guarded moves down to the flange touches' starts at 0.1 m/s (the subtree's 0.05
            # before 2026-12-24): where they met a jammed flange, the largest |F| read in a tick
            # before the 10 N guard stopped them was 7.1-9.5 N at 0.1 m/s, 8.2-9.3 N at 0.05
            # (development seeds 3, 4 and 6 with a 3 mm miss injected; docs/trees.md "Bearing:
            # two tamps, a lead, faster guarded moves")
            - check_bearing_seat: {name: check, hole_pose: "{hole_pose}", move_speed_mps: 0.25, over_m: 0.045, settle_s: 0.15,
                        finger_speed_mps: 0.15, plate_touch_from_m: 0.015, flange_touch_from_m: 0.021, down_speed_mps: 0.1}
            # flange a (touched second) seated and b (touched first) high: touch b again before
            # any tamp. A bearing bound 0.5 mm high after the release goes home under the 2 N of
            # the check's own touch, which reads its height where the guard trips, before the
            # push: in all 12 such development trials it was seated by then (docs/trees.md,
            # "Bearing: the check's own touch seats many of the bearings it then fails"). The
            # moves, touch and tolerances are check_bearing_seat's flange b with the ports above
            - sequence:
                name: touch_b_again
                children:
                  - HeightAbove: {name: a_seated, pose: "{/flange_touch_a}", reference: "{/plate_touch}",
                                  expected_m: 0.006, tolerance_m: 0.0004}
                  # and b high, by 0.4-2.0 mm (6.4-8.0 mm over the plate: the 12 read 6.40-6.68):
                  # not a check that failed only on its level, nor a flange b standing far up
                  - HeightAbove: {name: b_high, pose: "{/flange_touch_b}", reference: "{/plate_touch}",
                                  expected_m: 0.0072, tolerance_m: 0.0008}
                  - MoveAbs: {name: over_b, pose: "{hole_pose}", offset_m: [0, 0.012, 0], offset_z_m: 0.045, speed_mps: 0.25}
                  - until:
                      name: to_b
                      on_trip: failure
                      guard: {MaxForce: {name: blocked_b, limit_n: 10.0}}
                      do: {MoveAbs: {name: above_b, pose: "{hole_pose}", offset_m: [0, 0.012, 0], offset_z_m: 0.021,
                                     speed_mps: 0.1}}
                  - BiasWrench: {name: bias_b, settle_s: 0.15}
                  - until:
                      name: touch_b
                      on_complete: failure
                      guard: {WrenchThreshold: {name: flange_contact_b, axis: fz, trip_when: below, limit: -2.0}}
                      do: {MoveRel: {name: down, delta_m: [0, 0, -0.03], speed_mps: 0.01}}
                  - MeasureTcp: {name: at_b, pose: "{/flange_touch_b}"}
                  - MoveAbs: {name: up_b, pose: "{hole_pose}", offset_m: [0, 0.012, 0], offset_z_m: 0.045, speed_mps: 0.25}
                  - HeightAbove: {name: seated_b, pose: "{/flange_touch_b}", reference: "{/plate_touch}",
                                  expected_m: 0.006, tolerance_m: 0.0004}
                  - HeightAbove: {name: level, pose: "{/flange_touch_a}", reference: "{/flange_touch_b}",
                                  expected_m: 0.0, tolerance_m: 0.00074}
            - sequence:
                name: tamp_and_check
                children:
                  - TampWithForceLimit:
                      name: tamp_px
                      pose: "{hole_pose}"
                      offset_m: [0.008, 0, 0.03]
                      dz_m: 0.03
                      approach_speed_mps: 0.25
                      accel_mps2: 1.2
                      retract_speed_mps: 0.1
                      settle_s: 0.15
                      lead_m: 0.008            # the tips from 18 to 10 mm above the plate at 50 mm/s: a lead
                      lead_speed_mps: 0.05     # that met a jammed flange read at most 32.3 N (docs/trees.md)
                      guard: {MaxForce: {name: touch, limit_n: 30.0}}
                  - TampWithForceLimit:
                      name: tamp_nx
                      pose: "{hole_pose}"
                      offset_m: [-0.008, 0, 0.03]
                      dz_m: 0.03
                      approach_speed_mps: 0.25
                      accel_mps2: 1.2
                      retract_speed_mps: 0.1
                      settle_s: 0.15
                      lead_m: 0.008            # the tips from 18 to 10 mm above the plate at 50 mm/s
                      lead_speed_mps: 0.05
                      guard: {MaxForce: {name: touch, limit_n: 30.0}}
                  # no third tamp on the centre since 2026-12-24: in the 113 tamped trials
                  # of two recorded campaigns (885608f, seeds 793000-793299 and 793600-793899) the
                  # +X tamp stopped at a seated flange's height in 97, all then checked seated;
                  # the -X tamp went lower in 9 (3 then seated), the centre tamp never went lower
                  # than both (docs/trees.md, "Bearing: two tamps, a lead, faster guarded moves")
                  - check_bearing_seat: {name: check_tamped, hole_pose: "{hole_pose}", move_speed_mps: 0.25, over_m: 0.045, settle_s: 0.15,
                                       finger_speed_mps: 0.15, plate_touch_from_m: 0.015, flange_lead_m: 0.014, down_speed_mps: 0.1}
