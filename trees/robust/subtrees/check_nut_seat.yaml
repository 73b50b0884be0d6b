# Is the nut's top face where a nut on the washer has it? (The calling tree checks first, with
# EndedBy, that the thread stopped on its torque limit, not on max_steps.) Finger tips 16 mm
# apart (clear of the 12 mm stud, on the 19 mm nut's top face) touch the plate beside the stud,
# then the nut's top; the TCP heights at the contacts give the nut top above the plate. A nut
# one turn short stands a pitch (1.75 mm) high. Needs the fingers set to 16 mm and the stud
# located ({stud_pose}: its top). Writes {/plate_touch}, {/nut_touch}.
subtree: check_nut_seat
ports:
  stud_pose: Pose
  nut_top_m: 0.0125          # seated: 2.5 mm washer + 10 mm nut above the plate (sim/data/board.yaml)
  seat_tolerance_m: 0.0004   # the seat spec (0.5 mm, sim/data/board.yaml seat_gap_m) less a 0.1 mm guard band
  touch_speed_mps: 0.01      # guarded moves (authors' code: 0.01 m/s)
  trip_count: 2              # the touches stop on 2 of the last 3 wrist samples past F_t, not on one: seed
  trip_window: 3             # 772082 (578fdb9) read one sample of -1.045 N between -0.38 and -0.39 N 22 ms
                             # into the nut touch, and a seated nut was judged 11.7 mm high (docs/results/
                             # robust-2026-12-24/README.md); the later stop, 2-4 ms at 10 mm/s, is the same
                             # for both touches and cancels in the height compared
root:
  sequence:
    name: check
    children:
      # the plate, 40 mm from the stud's axis along lab +Y (clear of the 24 mm washer); the stud
      # top is 15 mm above the plate
      - MoveAbs: {name: over_plate, pose: "{stud_pose}", offset_m: [0, 0.040, 0.03], speed_mps: 0.1}  # from high above
      - MoveAbs: {name: above_plate, pose: "{stud_pose}", offset_m: [0, 0.040, 0.009], speed_mps: 0.1}
      - BiasWrench: {name: bias_plate, settle_s: 0.3}
      - until:
          name: touch_plate
          on_complete: failure
          guard: {WrenchThreshold: {name: plate_contact, axis: fz, trip_when: below, limit: -1.0,
                                     trip_count: "{trip_count}", trip_window: "{trip_window}"}}  # F_t
          do: {MoveRel: {name: down, delta_m: [0, 0, -0.025], speed_mps: "{touch_speed_mps}"}}
      - MeasureTcp: {name: at_plate, pose: "{/plate_touch}"}
      - MoveRel: {name: up_plate, delta_m: [0, 0, 0.03], speed_mps: 0.05}
      - MoveAbs: {name: above_nut, pose: "{stud_pose}", offset_m: [0, 0, 0.022], speed_mps: 0.1}
      - BiasWrench: {name: bias_nut, settle_s: 0.3}
      - until:
          name: touch_nut
          on_complete: failure
          guard: {WrenchThreshold: {name: nut_contact, axis: fz, trip_when: below, limit: -1.0,
                                     trip_count: "{trip_count}", trip_window: "{trip_window}"}}  # F_t
          do: {MoveRel: {name: down, delta_m: [0, 0, -0.025], speed_mps: "{touch_speed_mps}"}}
      - MeasureTcp: {name: at_nut, pose: "{/nut_touch}"}
      - MoveRel: {name: up_nut, delta_m: [0, 0, 0.03], speed_mps: 0.05}
      - HeightAbove: {name: seated, pose: "{/nut_touch}", reference: "{/plate_touch}",
                      expected_m: "{nut_top_m}", tolerance_m: "{seat_tolerance_m}"}
