# Is the bearing seated? Finger tips (10 mm apart) touch the plate beside the hole, then the
# flange top on either side of the bore; the TCP heights at the contacts, from the arm, give
# the flange's height above the plate at two points 24 mm apart. Needs the hole located
# ({hole_pose}) and the finger tips clear above the parts (after a release, a retract): it sets
# the fingers to finger_sep_m itself, while the arm moves over the plate. Writes {/plate_touch},
# {/flange_touch_a}, {/flange_touch_b}.
subtree: check_bearing_seat
ports:
  hole_pose: Pose
  flange_thickness_m: 0.006  # seated: flange top this far above the plate (sim/data/board.yaml)
  seat_tolerance_m: 0.0004   # the seat spec (0.5 mm, sim/data/board.yaml seat_gap_m) less a 0.1 mm guard band
  level_tolerance_m: 0.00074 # 2 deg over the 24 mm between the touches (the tilt spec) less 0.1 mm
  touch_speed_mps: 0.01      # guarded touches (authors' code: 0.01 m/s; 0.005 before 2026-12-24, docs/trees.md
                             # "Bearing: touches at 10 mm/s"): the plate and flange touches stop alike, so the
                             # stop distance cancels in the heights compared
  move_speed_mps: 0.1        # the moves between the touches, over the plate and the flange (free space)
  settle_s: 0.3              # settle before each bias (at rest, in free space)
  over_m: 0.06               # the moves between the touches run with the TCP this high above the plate top
                             # (the tips 12 mm lower): over everything a bearing that missed or jammed can
                             # lift (docs/trees.md, "Bearing: faster where nothing touches")
  plate_touch_from_m: 0.024  # the plate touch starts with the TCP this high above the plate top (the tips
                             # 12 mm below the TCP: 12 mm of touch travel)
  finger_sep_m: 0.010        # the finger tips this far apart for the touches
  finger_speed_mps: 0.05     # empty fingers (the 2F-85's range is 0.02-0.15 m/s)
  plate_lead_m: 0.0          # the first this much of the plate touch at lead_speed_mps (guarded alike; a
                             # contact in the lead sends the tips lead_back_m up, and the slow touch
                             # finds it from there): the touch's start can stay high and the touch be quick
  flange_lead_m: 0.0         # the same for each flange touch
  lead_speed_mps: 0.05
  lead_back_m: 0.003
  flange_touch_from_m: 0.036 # the flange touches start with the TCP this high above the plate top (the tips
                             # 18 mm above a seated flange's top); the guarded move down to it stops on a
                             # flange that stands higher
  down_speed_mps: 0.05       # that guarded move down (10 N), from over_m to flange_touch_from_m
root:
  sequence:
    name: check
    children:
      # the plate, 40 mm from the hole's axis along lab +Y (clear of the 50 mm flange),
      # from high above, so the tips never sweep over a part that stands high (a jammed flange);
      # the fingers set while the arm moves
      - parallel:
          name: to_plate
          children:
            - SetGripperOpen: {name: fingers, width_m: "{finger_sep_m}", speed_mps: "{finger_speed_mps}"}
            - MoveAbs: {name: over_plate, pose: "{hole_pose}", offset_m: [0, 0.040, 0], offset_z_m: "{over_m}", speed_mps: "{move_speed_mps}"}
      - MoveAbs: {name: above_plate, pose: "{hole_pose}", offset_m: [0, 0.040, 0], offset_z_m: "{plate_touch_from_m}",
                 speed_mps: "{move_speed_mps}"}
      - BiasWrench: {name: bias_plate, settle_s: "{settle_s}"}
      - fallback:
          name: lead_plate
          children:
            - until:
                name: lead_plate_free
                on_trip: failure
                guard: {WrenchThreshold: {name: early_plate, axis: fz, trip_when: below, limit: -2.0}}
                do: {MoveRel: {name: lead_plate_move, axis: -z, distance_m: "{plate_lead_m}", speed_mps: "{lead_speed_mps}"}}
            - MoveRel: {name: lead_plate_back, axis: z, distance_m: "{lead_back_m}", speed_mps: "{lead_speed_mps}"}
      - until:
          name: touch_plate
          on_complete: failure
          guard: {WrenchThreshold: {name: plate_contact, axis: fz, trip_when: below, limit: -2.0}}   # the bearing's F_touch (trees/bearing.yaml)
          do: {MoveRel: {name: down, delta_m: [0, 0, -0.025], speed_mps: "{touch_speed_mps}"}}
      - MeasureTcp: {name: at_plate, pose: "{/plate_touch}"}
      - MoveAbs: {name: up_plate, pose: "{hole_pose}", offset_m: [0, 0.040, 0], offset_z_m: "{over_m}", speed_mps: "{move_speed_mps}"}
      # the flange top, 12 mm to either side of the axis along lab Y (b, on the plate's side,
      # first). Over it high (the tips 33 mm above the plate at over_m 0.045), then down to the
      # touch's start in a guarded move: a bearing tipped 20 deg in the hole lifts its flange's
      # high side above where the touch starts, and an unguarded sideways move into it ended in
      # the safety layer's 6 Nm stop (development seeds 650025 and 650036); guarded, the check
      # fails instead, and the tree recovers or reports not assembled
      - MoveAbs: {name: over_flange_b, pose: "{hole_pose}", offset_m: [0, 0.012, 0], offset_z_m: "{over_m}", speed_mps: "{move_speed_mps}"}
      - until:
          name: to_flange_b
          on_trip: failure
          guard: {MaxForce: {name: blocked_b, limit_n: 10.0}}
          do: {MoveAbs: {name: above_flange_b, pose: "{hole_pose}", offset_m: [0, 0.012, 0], offset_z_m: "{flange_touch_from_m}",
                          speed_mps: "{down_speed_mps}"}}
      - BiasWrench: {name: bias_b, settle_s: "{settle_s}"}
      - fallback:
          name: lead_b
          children:
            - until:
                name: lead_b_free
                on_trip: failure
                guard: {WrenchThreshold: {name: early_b, axis: fz, trip_when: below, limit: -2.0}}
                do: {MoveRel: {name: lead_b_move, axis: -z, distance_m: "{flange_lead_m}", speed_mps: "{lead_speed_mps}"}}
            - MoveRel: {name: lead_b_back, axis: z, distance_m: "{lead_back_m}", speed_mps: "{lead_speed_mps}"}
      - until:
          name: touch_flange_b
          on_complete: failure
          guard: {WrenchThreshold: {name: flange_contact_b, axis: fz, trip_when: below, limit: -2.0}}   # the bearing's F_touch (trees/bearing.yaml)
          do: {MoveRel: {name: down, delta_m: [0, 0, -0.03], speed_mps: "{touch_speed_mps}"}}
      - MeasureTcp: {name: at_flange_b, pose: "{/flange_touch_b}"}
      - MoveAbs: {name: up_b, pose: "{hole_pose}", offset_m: [0, 0.012, 0], offset_z_m: "{over_m}", speed_mps: "{move_speed_mps}"}
      - MoveAbs: {name: over_flange_a, pose: "{hole_pose}", offset_m: [0, -0.012, 0], offset_z_m: "{over_m}", speed_mps: "{move_speed_mps}"}
      - until:
          name: to_flange_a
          on_trip: failure
          guard: {MaxForce: {name: blocked_a, limit_n: 10.0}}
          do: {MoveAbs: {name: above_flange_a, pose: "{hole_pose}", offset_m: [0, -0.012, 0], offset_z_m: "{flange_touch_from_m}",
                          speed_mps: "{down_speed_mps}"}}
      - BiasWrench: {name: bias_a, settle_s: "{settle_s}"}
      - fallback:
          name: lead_a
          children:
            - until:
                name: lead_a_free
                on_trip: failure
                guard: {WrenchThreshold: {name: early_a, axis: fz, trip_when: below, limit: -2.0}}
                do: {MoveRel: {name: lead_a_move, axis: -z, distance_m: "{flange_lead_m}", speed_mps: "{lead_speed_mps}"}}
            - MoveRel: {name: lead_a_back, axis: z, distance_m: "{lead_back_m}", speed_mps: "{lead_speed_mps}"}
      - until:
          name: touch_flange_a
          on_complete: failure
          guard: {WrenchThreshold: {name: flange_contact_a, axis: fz, trip_when: below, limit: -2.0}}   # the bearing's F_touch (trees/bearing.yaml)
          do: {MoveRel: {name: down, delta_m: [0, 0, -0.03], speed_mps: "{touch_speed_mps}"}}
      - MeasureTcp: {name: at_flange_a, pose: "{/flange_touch_a}"}
      - MoveAbs: {name: up_a, pose: "{hole_pose}", offset_m: [0, -0.012, 0], offset_z_m: "{over_m}", speed_mps: "{move_speed_mps}"}
      - HeightAbove: {name: seated_a, pose: "{/flange_touch_a}", reference: "{/plate_touch}",
                      expected_m: "{flange_thickness_m}", tolerance_m: "{seat_tolerance_m}"}
      - HeightAbove: {name: seated_b, pose: "{/flange_touch_b}", reference: "{/plate_touch}",
                      expected_m: "{flange_thickness_m}", tolerance_m: "{seat_tolerance_m}"}
      - HeightAbove: {name: level, pose: "{/flange_touch_a}", reference: "{/flange_touch_b}",
                      expected_m: 0.0, tolerance_m: "{level_tolerance_m}"}
