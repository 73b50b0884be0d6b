# The simulated cell, drawn anew for every trial: cells/sim.yaml's camera, sensors and sigmas,
# but each trial's calibration errors (hand-eye, intrinsics, TCP offset, arm joint offsets;
# docs/sensors.md, "Calibration") are drawn from the trial's own seed instead of the one draw
# (calibration seed 0) every trial of cells/sim.yaml shares. A campaign of N trials on it is N
# cells, so its rate is the rate over cells drawn at these sigmas: what to compare with the
# paper's real cell, itself one unknown draw (docs/results/, the fidelity reports). Everything
# else is cells/sim.yaml's (a test keeps them in step).
name: sim-cells
hal: sim
control_period_s: 0.002
sim:
  calibration: {seed: trial}

safety:                          # hal/safety.py: refused before the arm sees it
  workspace_min_m: [0.15, -0.40, 0.025]
  workspace_max_m: [0.75, 0.40, 0.60]
  max_step_m: 0.005
  max_step_rad: 0.05
  max_speed_mps: 0.25
  max_accel_mps2: 1.5
  max_angular_speed_radps: 1.0
  max_force_n: 80.0
  max_torque_nm: 6.0
  max_raw_force_n: 100.0          # raw wrist reading relative to the start of the run
  max_raw_torque_nm: 8.0
  max_grip_force_n: 100.0
  max_grip_speed_mps: 0.15
  stale_after_s: 0.02

# Values the trees read. View poses put the palm camera (48 mm above the TCP, which sits
# between the pad centres 12 mm above the finger tips, and 35 mm along lab +Y of it; sim/data/cell.yaml) 0.17 m above the nominal feature
# (sim/data/board.yaml); the circle locator's re-centring loop removes the rest.
blackboard:
  x_safe: [0.45, 0.0, 0.30, 3.141592653589793, 0, 0]
  hole_view: [0.380, 0.005, 0.162, 3.141592653589793, 0, 0]
  hole_view_distance_m: 0.17
  bearing_view: [0.375, -0.235, 0.178, 3.141592653589793, 0, 0]
  bearing_view_distance_m: 0.17
  shaft_view: [0.520, 0.005, 0.164, 3.141592653589793, 0, 0]   # closer: the 6 mm shaft top is small
  shaft_view_distance_m: 0.12
  pulley_view: [0.450, -0.235, 0.172, 3.141592653589793, 0, 0]
  pulley_view_distance_m: 0.17
  stud_view: [0.450, 0.135, 0.127, 3.141592653589793, 0, 0]   # closer, as the shaft
  stud_view_distance_m: 0.12
  nut_view: [0.525, -0.235, 0.172, 3.141592653589793, 0, 0]
  nut_view_distance_m: 0.17
