# Beyond the paper: a residual-torque audit of a nut that a Thread has just tightened (the
# "turn on a little and see whether it resists at once" check of fastening audits). The hand
# must still be where the Thread's torque guard tripped, the fingers open to the release width,
# so they close on the flats at the angle they let go. Close, settle and bias, then turn on in
# the tightening direction (+ about tool Z), slowly, by at most angle_rad: a seated nut resists
# with its seat's friction and the guard trips (success); a nut that is not on its seat turns
# on at its running torque (15 deg lowers an M12 nut 0.07 mm) and the turn completes
# (failure). Either way the fingers open before the subtree ends, so a failed audit never
# leaves the nut held. Why the Thread's own trip is not proof: a torque spike while turning
# (faster turns, the pads' friction on the washer) trips it too (docs/verification.md, "The
# nut's torque audit").
subtree: torque_audit
ports:
  limit_nm: 0.4              # the Thread's Tz_limit. Knife-edge on this cell both ways (docs/verification.md,
                             # "The nut's torque audit"): a seated nut slips on at its seat friction, about
                             # the torque that tightened it (0.37-0.40 Nm read), and one seated nut failed
                             # the audit (seed 660008); at 0.3 Nm a nut 0.31 mm above the washer passed it
                             # (development seed 620001, both Threads at 1.0 rad/s): a wrong verdict
  angle_rad: 0.26            # turn on at most 15 deg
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
