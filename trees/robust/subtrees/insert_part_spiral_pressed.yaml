# Beyond the paper: Algorithm 1 (../../subtrees/insert_part_spiral.yaml) with a press between
# the touch and the spiral. Measured (benchmarks/touch_hold.py, docs/bench-tests.md "Touch and
# hold"): a touch at 10 mm/s trips on the velocity-dependent part of the contact force, and
# once the arm has stopped the force left is below F_t; with F_d = F_t (the paper's 1 N, 1 N)
# the spiral then ends within tens of ms, before it has searched. The press goes on down at a
# fifth of the speed until Fz < -F_p, so the force left is about F_p, and the spiral keeps
# pressing with F_p (MoveSpiral press_force_n: Z regulated on the wrist reading); its guard keeps
# the paper's F_d. The press waits touch_settle_s first: the touch's impact (tens of ms)
# would otherwise end the press at once. F_p - F_d = 1 N is four standard deviations of the sensor's Fz noise.
subtree: insert_part_spiral_pressed
ports:
  insert_pose: Pose          # x_i: the feature to insert on/into (TCP orientation)
  dz_m: 0.02                 # start this far above x_i
  f_touch_n: 1.0             # F_t: contact when Fz < -F_t
  f_press_n: 2.0             # F_p: the press stops when Fz < -F_p (set it above F_d)
  f_drop_n: 1.0              # F_d: the spiral stops when Fz > -F_d (pressure lost)
  f_insert_n: 2.0            # F_i: the final push stops when Fz < -F_i
  d_max_m: 0.05              # Delta_max: longest guarded travel down to contact
  press_max_m: 0.002         # longest press travel after the touch
  push_max_m: 0.05           # longest final push
  torque_limit_nm: 0.9       # MaxSpiralForces: |Tx| or |Ty| above this stops the spiral
  pitch_m: 0.0005            # spiral: radial growth per turn
  r_max_m: 0.004             # spiral: largest radius
  spiral_speed_mps: 0.002    # spiral: path speed
  guarded_speed_mps: 0.01    # guarded moves (authors' code: 0.01 m/s)
  push_speed_mps: 0.01       # the final push (the paper's guarded speed)
  press_speed_mps: 0.002     # press: slow, so little of its force is velocity-dependent
  settle_s: 0.5              # settle before biasing the wrist sensor
  touch_settle_s: 0.1        # wait after the touch for its impact to decay before the press
root:
  sequence:
    name: insert
    children:
      - MoveAbs: {name: above, pose: "{insert_pose}", offset_z_m: "{dz_m}", speed_mps: 0.05}
      - BiasWrench: {name: bias, settle_s: "{settle_s}"}
      - until:
          name: touch
          guard: {MaxDownForce: {name: contact, force_n: "{f_touch_n}"}}
          do: {MoveRel: {name: down, axis: -z, distance_m: "{d_max_m}", speed_mps: "{guarded_speed_mps}"}}
      - WaitFor: {name: touch_settle, duration_s: "{touch_settle_s}"}
      - until:
          name: press
          guard: {MaxDownForce: {name: pressed, force_n: "{f_press_n}"}}
          do: {MoveRel: {name: down, axis: -z, distance_m: "{press_max_m}", speed_mps: "{press_speed_mps}"}}
      - until:
          name: spiral
          guard: {MaxSpiralForces: {name: spiral_forces, torque_limit_nm: "{torque_limit_nm}", f_drop_n: "{f_drop_n}"}}
          do: {MoveSpiral: {name: search, pitch_m: "{pitch_m}", r_max_m: "{r_max_m}", speed_mps: "{spiral_speed_mps}",
                            press_force_n: "{f_press_n}"}}
      - until:
          name: push
          guard: {MaxDownForce: {name: seated, force_n: "{f_insert_n}"}}
          do: {MoveRel: {name: down, axis: -z, distance_m: "{push_max_m}", speed_mps: "{push_speed_mps}"}}
