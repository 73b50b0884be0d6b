# Beyond the paper: a residual-torque audit of a nut that a Thread has just tightened (the "turn
# on a little and see whether it resists at once" check of fastening audits). The hand must
# still be where the Thread's torque guard tripped, the fingers open to the release width, so
# they close on the flats at the angle they let go. Close, settle and bias, then turn on in the
# tightening direction (+ about tool Z), slowly, by at most angle_rad: a seated nut resists at
# once and the guard trips (success); a nut that is not on its seat turns on with the wrist at
# its running torque and the turn completes (failure). The test is how soon the torque comes,
# not how high it goes. Either way the fingers open before the subtree ends, so a failed audit
# never leaves the nut held. Why the Thread's own trip is not proof: a torque spike while
# turning (faster turns, the pads' friction on the washer) trips it too (docs/verification.md,
# "The nut's torque audit").
subtree: torque_audit
ports:
  limit_nm: 0.3              # below the Thread's 0.4 Nm Tz_limit: what a seated nut reads here is capped by
                             # the grip (the pads slip on its flats at 0.36-0.38 Nm in some trials), so the
                             # limit sits under that cap (docs/verification.md, "The nut's torque audit")
  angle_rad: 0.035           # 2 deg: a seated nut reaches the limit within it; a loose one turns on with
                             # the wrist at its running torque, rising slowly (development seed 620001:
                             # 0.12-0.17 Nm at 1-2 deg; over 15 deg at 0.3 Nm it passed, a wrong verdict)
  angular_speed_radps: 0.1   # slow: the torque read is the nut's, not the wrist's acceleration
  grip_force_n: 40.0         # the Thread's grip force
root:
  fallback:
    name: audit
    children:
      - sequence:
          name: turn_on_check
          children:
            - CloseGripper: {name: regrip, force_n: "{grip_force_n}"}
            - BiasWrench: {name: bias, settle_s: 0.3}
            - until:
                name: turn_on
                on_complete: failure     # turned angle_rad without reaching the limit: not seated
                guard: {MaxTorqueZ: {name: holds, limit_nm: "{limit_nm}"}}
                do: {MoveRel: {name: turn, rotation_axis: z, angle_rad: "{angle_rad}", frame: tool, speed_mps: 0.01,
                               angular_speed_radps: "{angular_speed_radps}"}}
            - OpenGripper: {name: release}
      - force_failure:               # the audit failed: let go of the nut, and still fail
          name: let_go
          child: {OpenGripper: {name: release_after_failure}}
