# Is the part in the fingers, and held square? Beyond the paper (issue #10: "part tilted in
# the grasp"). Right after the pick, with the part lifted lift_m off the tray: first the
# fingers' measured width (closed on the part, not on nothing); then the part is set back down
# on the spot it came from until the wrist feels the tray (F_t). A part held square meets it
# lift_m below where it was lifted to, since its bottom stood on the tray when the fingers
# closed; one tilted by theta about the finger axis reaches below that by about r sin(theta)
# (its rim, r from its axis), so it meets the tray earlier: for the 32 mm pulley 1 mm is
# 3.6 deg. Self-referenced: the camera's height error and the tray's height cancel. This sees a
# tilt present after the pick, not one that comes later (in the insertion).
# On success the part is lifted off the tray again. When the part is not square it is left
# standing on the tray, still held, for the caller to put back and pick again. Writes
# {/lifted_tcp}, {/grasp_touch}.
subtree: check_grasp_square
ports:
  lift_m: 0.005              # the pick's lift (Pickpart lift_m): change both together
  min_width_m: 0.030         # GripWidth: the fingers closed on the 32 mm pulley stand 31.2 mm apart
  max_width_m: 0.034         #   (the pads sink in); shut on nothing they close fully
  tolerance_m: 0.001         # largest |measured - lift_m| (the tilt this allows: asin(tol / r))
  travel_m: 0.010            # longest descent to the tray (twice the lift)
  touch_speed_mps: 0.01      # guarded moves (authors' code: 0.01 m/s)
  settle_s: 0.15             # before the bias (benchmarks/bias_settle.py)
  f_touch_n: 2.0             # the touch's start alone reads up to 1.0 N on the soft wrist (the
                             #   hand accelerated at 0.5 m/s^2 rings): at 1 N, 3 of 300 bearing
                             #   checks tripped before the tray (852a250); the pulley's 100 came
                             #   within 0.02 N (0228a4a). 2 N since 2026-12-24
  up_m: 0.05                 # lift after a square grasp
  up_speed_mps: 0.1
  up_accel_mps2: 0.5         # MoveRel's default
root:
  sequence:
    name: check_grasp
    children:
      - GripWidth: {name: holds, min_m: "{min_width_m}", max_m: "{max_width_m}"}
      - MeasureTcp: {name: lifted, pose: "{/lifted_tcp}"}
      - BiasWrench: {name: bias, settle_s: "{settle_s}"}
      - until:
          name: touch_tray
          on_complete: failure     # the whole travel without meeting the tray: something else is wrong
          guard: {MaxDownForce: {name: tray_contact, force_n: "{f_touch_n}"}}
          do: {MoveRel: {name: down, axis: -z, distance_m: "{travel_m}", speed_mps: "{touch_speed_mps}"}}
      - MeasureTcp: {name: at_tray, pose: "{/grasp_touch}"}
      - HeightAbove: {name: square, pose: "{/lifted_tcp}", reference: "{/grasp_touch}",
                      expected_m: "{lift_m}", tolerance_m: "{tolerance_m}"}
      - MoveRel: {name: up, axis: z, distance_m: "{up_m}", speed_mps: "{up_speed_mps}", accel_mps2: "{up_accel_mps2}"}
