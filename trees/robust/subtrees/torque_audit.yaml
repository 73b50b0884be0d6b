# Beyond the paper: a residual-torque audit of a nut that a Thread has just tightened (the
# "turn on a little and see whether it resists at once" check of fastening audits). The hand
# must still be where the Thread's torque guard tripped, the fingers open to the release width,
# so they close on the flats at the angle they let go. Close, settle and bias, then turn on in
# the tightening direction (+ about tool Z), slowly, by at most angle_rad: a seated nut holds
# the limit torque within a few degrees and the guard trips (success); a nut that is not on its
# seat turns on (15 deg lowers an M12 nut 0.07 mm) and the turn completes (failure). Why the
# Thread's own trip is not proof: a torque spike while turning (faster turns, the pads'
# friction on the washer) trips it too (docs/verification.md, "The nut's torque audit").
subtree: torque_audit
ports:
  limit_nm: 0.4              # the Thread's Tz_limit: a seated nut resists at least what tightened it
  angle_rad: 0.26            # turn on at most 15 deg
  angular_speed_radps: 0.1   # slow: the torque read is the nut's, not the wrist's acceleration
  grip_force_n: 40.0         # the Thread's grip force
root:
  sequence:
    name: audit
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
