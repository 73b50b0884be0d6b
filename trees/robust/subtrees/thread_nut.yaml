# The robust nut's Thread (trees/robust/nut.yaml: the first attempt, after a re-seat and after a
# re-pick): turn the nut down the stud until the finger-tight torque stops it, and fail when it
# stopped for any other reason (max_steps turns without the torque, or the fingers closing on
# no nut). Needs the nut on the stud's lead-in and the stud located ({stud_pose}). The values
# are the ones chosen in docs/trees.md ("Robust nut: faster first turns", "a Thread that
# notices the nut is gone").
subtree: thread_nut
ports:
  stud_pose: Pose              # the probed stud top ({/stud_probed})
  offset_m: [0.0, 0.0, 0.013]  # pad tips ~2.5 mm above the nut bottom, clear of the washer when it seats
  max_steps: 40                # turns without the torque before giving up (Thread's default)
  angular_speed_radps: 1.0     # twice Thread's 0.5: the catch takes up to ~14 turns of 120 deg and each is
                               # two wrist moves; development seeds 650000-650009: 9/10 assembled,
                               # 143-229 s (docs/trees.md, "Robust nut: faster first turns"); the tighten
                               # stays at 0.5, and the torque audit is what makes a faster turn safe to verify
  hold_force_n: 5.0            # beyond the paper: once a turn ends pressing the nut harder than this, add no
                               # descent until it comes down (the paper's open-loop descent drove the pads
                               # 4-5 mm down the flats of a nut that took 2-3 turns to catch; their tips then
                               # reached the washer 2.7 mm before the nut seated). docs/trees.md
  min_grip_width_m: 0.015      # beyond the paper: the fingers closing under 15 mm hold no nut (its flats are
                               # 19 mm: 18.6-21.6 mm at every grip of the 38 assembled trials of 4232e02; the
                               # stud is 12). The nuts that fell off the stud at the first release (seeds
                               # 670016, 670026) were turned 39 more times on empty fingers, ~210 s each;
                               # now the Thread fails at once
  limit_nm: 0.4                # Tz_limit, finger tight
root:
  sequence:
    name: thread_nut
    children:
      - Thread:
          name: thread
          pose: "{stud_pose}"
          offset_m: "{offset_m}"
          max_steps: "{max_steps}"
          n_flats: 2
          pitch_m: 0.00175
          angular_speed_radps: "{angular_speed_radps}"
          hold_force_n: "{hold_force_n}"
          min_grip_width_m: "{min_grip_width_m}"
          guard: {MaxTorqueZ: {name: finger_tight, limit_nm: "{limit_nm}"}}
      - EndedBy: {name: torque_reached, action: thread, ended_by: guard}   # not max_steps
