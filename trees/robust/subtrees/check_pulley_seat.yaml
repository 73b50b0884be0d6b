# Is the pulley seated on the shaft? Finger tips (18 mm apart, straddling the 6 mm shaft with
# 6 mm to spare each side, so a shaft located a few mm off is not touched instead) touch the
# plate beside the shaft, then the 32 mm pulley's top face around the shaft; the TCP heights at
# the two contacts, from the arm, give the pulley's top above the plate. Needs the fingers set
# to 18 mm and the shaft located ({shaft_pose}: its top). Writes {/plate_touch}, {/pulley_touch}.
subtree: check_pulley_seat
ports:
  shaft_pose: Pose
  pulley_width_m: 0.010      # seated: top face this far above the plate (sim/data/board.yaml)
  seat_tolerance_m: 0.0004   # the seat spec (0.5 mm, sim/data/board.yaml seat_gap_m) less a 0.1 mm guard band
  touch_speed_mps: 0.01      # guarded moves (authors' code: 0.01 m/s)
  clear_z_m: 0.03            # TCP this far above the shaft top when moving over it: the tips (12 mm below
                             # the TCP) 18 mm up, clear of a pulley hanging tilted on the tip
root:
  sequence:
    name: check
    children:
      # the plate, 40 mm from the shaft's axis along lab +Y (clear of the 32 mm pulley); the
      # shaft top is 52 mm above the plate
      - MoveAbs: {name: over_plate, pose: "{shaft_pose}", offset_m: [0, 0.040, 0], offset_z_m: "{clear_z_m}", speed_mps: 0.1}  # from above the shaft top
      - MoveAbs: {name: above_plate, pose: "{shaft_pose}", offset_m: [0, 0.040, -0.028], speed_mps: 0.1}
      - BiasWrench: {name: bias_plate, settle_s: 0.3}
      - until:
          name: touch_plate
          on_complete: failure
          guard: {WrenchThreshold: {name: plate_contact, axis: fz, trip_when: below, limit: -1.0}}  # F_t
          do: {MoveRel: {name: down, delta_m: [0, 0, -0.025], speed_mps: "{touch_speed_mps}"}}
      - MeasureTcp: {name: at_plate, pose: "{/plate_touch}"}
      # back up to clear height before moving over the shaft: a pulley hanging on the shaft's
      # tip stands up to ~10 mm above it (more when tilted), and a lateral move with the tips
      # at the plate touch's height + 50 mm knocked it off the shaft (development seed 730005,
      # when this check first ran before the tamps)
      - MoveAbs: {name: up_plate, pose: "{shaft_pose}", offset_m: [0, 0.040, 0], offset_z_m: "{clear_z_m}", speed_mps: 0.05}
      # the pulley's top, from above the shaft top (a pulley hanging on the tip is touched too)
      - MoveAbs: {name: above_pulley, pose: "{shaft_pose}", offset_z_m: "{clear_z_m}", speed_mps: 0.1}
      - BiasWrench: {name: bias_pulley, settle_s: 0.3}
      - until:
          name: touch_pulley
          on_complete: failure
          guard: {WrenchThreshold: {name: pulley_contact, axis: fz, trip_when: below, limit: -1.0}}  # F_t
          # from clear_z_m (30 mm) over the shaft top down to 8 mm past a seated pulley's top (42 mm
          # below the shaft top, less the tips' 12 mm): 0.03 + 0.042 - 0.012 + 0.008; change with clear_z_m
          do: {MoveRel: {name: down, delta_m: [0, 0, -0.068], speed_mps: "{touch_speed_mps}"}}
      - MeasureTcp: {name: at_pulley, pose: "{/pulley_touch}"}
      - MoveRel: {name: up_pulley, delta_m: [0, 0, 0.05], speed_mps: 0.05}
      - HeightAbove: {name: seated, pose: "{/pulley_touch}", reference: "{/plate_touch}",
                      expected_m: "{pulley_width_m}", tolerance_m: "{seat_tolerance_m}"}
