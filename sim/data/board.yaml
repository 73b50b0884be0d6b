# Task board, kitting tray and parts of the simulated cell (paper section 3.1).
# Loaded by sim.board.load_board_config(); build_board(..., config={...}) deep-merges overrides.
# Units: metres, radians (angles in this file are in DEGREES only where the key ends in _deg),
# kilograms, newtons, seconds. Robot base frame: origin at the robot base, table top at z = 0.
# Where a number is a choice rather than a catalogue value, the comment says so and why.

solver:
  # What the board needs from the global <option> (owned by the cell, sim/scene.py).
  # sim.board.apply_solver_settings(spec) applies exactly these to a spec.
  timestep_s: 0.001            # sim-notes: <= 1 ms for the 0.1 mm bearing clearance
  integrator: implicitfast
  cone: elliptic               # torsional friction in the finger pads
  impratio: 10
  multiccd: true               # several contacts per convex pair (flat faces on boxes)
  ccd_tolerance: 1.0e-6        # the convex collider's (GJK/EPA) stopping tolerance, m: MuJoCo's
                               # default. At it a cylinder's flat face on a box can get a phantom
                               # contact millimetres deep on the box's side face (docs/bench-tests.md
                               # "Phantom contacts and rattle"), so the bearing meets the board
                               # through prisms (parts.bearing.collision_segments). Kept, because at
                               # 1e-7 and finer the released cocked pulley's jam, which the hand
                               # calculation says must hold, unwinds unless noslip runs ~30 iterations
  ccd_tolerance_by_task: {}    # per task (bearing, pulley, nut, all), overriding the above
  noslip_iterations: 3         # without it MuJoCo's soft friction lets a wedged bearing creep
                               # into the hole within ~10 s of release (tried: 2 deg wedge,
                               # seated after 10 s with 0, stayed jammed with 3 and with 10);
                               # costs ~40 % wall time on a resting scene (0.098 -> ~0.15 ms/step)
  diagexact: false             # true: MuJoCo's exact constraint diagonal (mjENBL_DIAGEXACT) for
                               # the whole trial. Off: it flips single bearing trials (seed 1:
                               # jammed without, assembled with) and the bearing/pulley campaign
                               # was run without it; the nut switches it on while threaded
                               # (threading.exact_diagonal_when_engaged)
  # Contact softness used on every board/part contact pair (set per pair, not globally):
  # solimp width 1e-4 m (sim-notes: the default 1 mm is 10x the bearing clearance).
  solimp: [0.95, 0.99, 0.0001, 0.5, 2.0]
  solref: [0.002, 1.0]         # 2 x timestep: the stiffest stable time constant at 1 ms
  margin_m: 0.0

board:
  nominal_centre_xy_m: [0.45, 0.10]   # plate centre (brief: near x = 0.45, y = 0.10)
  nominal_yaw_rad: 0.0
  plate:
    size_m: [0.30, 0.30]       # plate footprint
    thickness_m: 0.010         # 10 mm acetal (paper)
    standoff_height_m: 0.030   # four 30 mm standoffs -> plate top at z = 0.040
    standoff_radius_m: 0.006
    standoff_inset_m: 0.020    # standoff axis from the plate edges
    mass_note: static          # the plate is bolted down: a static body
  # Feature positions on the plate, in the plate frame (origin at the plate centre, top face).
  # Chosen (the paper gives no layout): >= 0.12 m apart so the open gripper (85 mm) fits.
  layout_m:
    hole: [-0.070, -0.060]
    shaft: [0.070, -0.060]
    stud: [0.000, 0.070]
  hole:
    diameter_m: 0.0362         # 36 mm +0.2 mm sliding fit (paper): drawn per trial (tolerances below)
    wall_boxes: 64             # sim-notes: N = 64 -> corners 0.022 mm off the circle
    wall_radial_m: 0.004       # radial extent of each wall box (ring out to r = 22.1 mm)
    cutout_half_m: 0.0208      # plate tiles around a square cut-out of this half side ...
    corner_tile_inset_m: 0.019 # ... and 4 corner tiles whose inner faces are 19 mm off the axis
    chamfer_boxes: 32          # the edge break's cone: 0.087 mm corner error at N = 32
    top_ring_boxes: 16         # plate surface between the edge break and the tiles
    edge_chamfer_m: 0.0003     # 45 deg edge break at the hole's top edge: a light deburr
                               # (chosen: machined edges are broken 0.2-0.5 mm; the paper
                               # gives no value). Bearing results are sensitive to it: see
                               # docs/sim-board.md "Edge breaks"
  shaft:                       # PSSFAN6-50-F10-B8-P4, stands on the plate
    diameter_m: 0.006                # drawn per trial (tolerances: g6)
    length_m: 0.052            # protrudes 52 mm above the plate top (brief)
    chamfer_m: 0.0003          # C0.3 end chamfer (Misumi shafts are chamfered; C value chosen)
    chamfer_segments: 32
  stud:                        # SCB12-25 cap screw through the plate, thread up; SPWF12 washer
    major_diameter_m: 0.012          # drawn per trial (tolerances: 6g)
    protrusion_m: 0.015        # 25 mm screw - 10 mm plate
    tip_diameter_m: 0.0098     # screw point chamfered to below the minor diameter (ISO 4753)
    tip_chamfer_m: 0.0011      # 45 deg lead-in from 12 mm down to 9.8 mm: the "slight taper"
    lip_height_m: 0.0003       # the "sharp, raised lip" on the stud top, modelled as a thin
    lip_width_m: 0.0004        #   ring at the top of the lead-in with its own friction pair
    pitch_m: 0.00175           # M12 coarse
    chamfer_segments: 32
  washer:                      # SPWF12: M12 plain washer
    inner_diameter_m: 0.013          # washer sizes drawn per trial (tolerances: ISO 7089)
    outer_diameter_m: 0.024
    thickness_m: 0.0025

tray:
  nominal_centre_xy_m: [0.45, -0.20]  # brief: near x = 0.45, y = -0.20
  size_m: [0.24, 0.12]
  thickness_m: 0.010
  standoff_height_m: 0.030     # same build as the board: tray top at z = 0.040
  # Where the parts are placed by hand, tray frame (origin at tray centre, top face).
  slots_m:
    bearing: [-0.075, 0.0]
    pulley: [0.0, 0.0]
    nut: [0.075, 0.0]

parts:
  bearing:                     # SBARB6200ZZ-30: 6200ZZ bearing in a flanged steel housing
    body_diameter_m: 0.0360    # housing OD, the 36 mm fit diameter: drawn per trial (tolerances, g6)
    body_length_m: 0.010       # below the flange: flush with the plate bottom when seated
    flange_diameter_m: 0.050   # chosen: Misumi-like flange, 7 mm wider than the hole each side
    flange_thickness_m: 0.006  # chosen: thick enough to grasp (Pickpart grasps the flange)
    bore_diameter_m: 0.010     # 6200 bearing bore (visual only)
    mass_kg: 0.16              # steel housing + bearing, ~= 7850 kg/m^3 x volume
    chamfer_m: 0.0005          # 45 deg lead-in chamfer on the housing's lower edge (chosen:
                               # a usual C0.5 on a housing's fit diameter; not in the paper)
    chamfer_segments: 32       # the chamfer frustum's sides (inscribed in the 18 mm radius)
    collision_segments: 128    # the housing, and the flange where the board and tray meet it, as
                               # 128-gon prisms (the pads meet the round flange): cylinders get
                               # phantom contacts on boxes at ccd_tolerance 1e-6 (docs/bench-tests.md
                               # "Phantom contacts and rattle"). 64 had none either, but stands
                               # +-10.8 um off the radius, more than the fit's 4.5 um smallest
                               # radial clearance; 128: +-2.7 um. 0: the cylinders, as before
                               # 2026-12-25
  pulley:                      # MBRFA30-2-P6 (aluminium), bore P6
    outer_diameter_m: 0.032
    width_m: 0.010             # chosen: the bore length
    bore_diameter_m: 0.006014  # drawn per trial (tolerances: H7 on a g6 shaft, 0.004-0.024 mm clearance);
                               # mid-range 0.014 mm (0.007 mm radial). The solver resolves it
                               # (tried 0.006, 0.010, 0.025 mm radial: slides on, seats, spins)
    bore_boxes: 32             # bore corners 0.015 mm outside the circle at N = 32
    support_every: 4           # rests on plate/tray through every 4th ring box (contacts 128 -> 32)
    mass_kg: 0.020             # 2700 kg/m^3 x volume
  nut:                         # SLBNR12: M12 hex nut (chosen ISO-like shape)
    across_flats_m: 0.019
    height_m: 0.010
    bore_diameter_m: 0.0101    # M12 internal-thread minor diameter: it cannot slide down the
                               # 12 mm stud; it rests on the lead-in until it is threaded
    bore_boxes: 24
    countersink_diameter_m: 0.0125  # both faces of a hex nut are countersunk to d_a = 12.0-13.0 mm
                               # for M12 (ISO 4032, "d_a"), 90-120 deg: the zone centre, 90 deg
                               # (chosen within the range; the stud's lead-in is 90 deg too). The
                               # paper: "the taper on the stud and the nut" let the nut rest on the
                               # stud. Without it a nut more than 0.15 mm off ((10.1 - 9.8) / 2) sat
                               # on the stud's tip face instead of its lead-in. 0: no countersink.
    countersink_boxes: 24
    support_every: 4           # rests on the tray through the 6 flats + every 4th ring box
    mass_kg: 0.011

friction:
  # Per contact pair: [slide, torsional (m), rolling (m)], condim. Explicit <pair>s from
  # these; a pair not listed here uses MuJoCo's per-geom rule. Sources: handbook values for
  # steel/aluminium on acetal (0.2-0.35) and steel on steel (dry 0.5-0.8, oiled 0.1).
  # Finger pads vs the parts (docs/bench-tests.md "Grasp"). The paper names no pad material.
  # Two data bound the slide friction: hard plastic on steel is 0.20-0.45 static dry (Lust
  # CDA3000 engineering guide, table 7.21), but the paper's Thread reached its finger-tight Tz
  # guard through the fingers, which in this model (flats gripped at 40 N, mean lever ~10.5 mm)
  # needs mu >= 0.48 for the trees' 0.4 Nm. Polyurethane pads are "generally above 0.5"
  # (tzcasters.com polyurethane notes; softer is higher, gallaghercorp.com): 0.5 taken, the low
  # end. Torsional, per contact point: the spin friction of that point's Hertz strip,
  # (3 pi / 16) mu b, b = 1.5 mm the half-width of a 40 N line 9 mm long on the 16 mm pulley rim
  # for a ~90A polyurethane (E* ~ 40 MPa): 4.4e-4 m. Before: 1.0 / 0.005 m (sim-notes, chosen),
  # which held a gripped pulley against 0.56 Nm of tilt torque (bench test: then ~0.19 Nm).
  # With the tapered fingertips (cell.yaml gripper.tip_radius_m 2 mm) the pulley and the nut meet
  # the tip's rounded edge. Pulley: crossed cylinders (tip R 2 mm, rim R 16 mm), Hertz at 40 N,
  # E* 40 MPa: an ellipse a 3.2 mm (along the rim) x b 0.82 mm, approach 0.46 mm. The pad is made
  # compliant to match (solimp below: the tip sinks 0.35-0.46 mm into the 32-gon rim at 40 N, so
  # MuJoCo's contact points spread over ~the ellipse's length); torsional per point from the
  # short axis, (3 pi / 16) mu b = 2.4e-4 m. Nut: a line across the flat (L ~ 11 mm), Hertz
  # strip b = sqrt(4 F R / (pi L E*)) = 0.48 mm -> 1.42e-4 m; the line's approach, (P / pi E*)
  # (2 ln(4 R / b) - 1), 0.134 mm (python -m sim.hertz). The board's stiff contact sank 0.09 mm
  # there, and a held nut pushed sideways with 20 N rattled between the stiff pads (moved 2.49 mm
  # and tilted 3.1 deg in two jerks, contact forces to 113 N; the bench test in
  # docs/bench-tests.md "Phantom contacts and rattle"). Softened to [0.97, 0.99, 3e-4]: it sinks
  # 0.15 mm (1.13 x the line's approach) and holds still under the push. In the sweep there
  # (13 settings) the four that rattled all had d_max 0.99 within 0.1-0.2 mm; of the nine that
  # did not, this one sank closest to the approach (the others 0.17-0.72 mm). A choice, shown
  # with its sweep in docs/bench-tests.md "Phantom contacts and rattle" (1b).
  # Bearing: gripped with the tips 1.4 mm above the flange's bottom (Pickpart pick_depth_m
  # -6 mm), so the tip's edge meets the flange's rim as it meets the pulley's: crossed cylinders
  # (tip R 2 mm, rim R 25 mm), Hertz at 40 N an ellipse 4.0 x 0.77 mm, approach 0.43 mm
  # (python -m sim.hertz). Same pad, same contact: it takes the pulley pair's softness and sinks
  # 0.31 mm. The round rim gives one contact point per pad (the pulley's 32-gon gives 8), so the
  # point carries the whole patch's spin friction, mu x mean|r| = 0.5 x 1.56 mm = 7.8e-4 m.
  # Before: the board's stiff contact (0.05 mm), with the pulley's old flat-pad 4.4e-4 m; at
  # MuJoCo's stiffest time constant on both pads at once, a held bearing that met the hole
  # rattled between them (single-step contact forces of 0.4-4.6 kN, safety stops;
  # docs/bench-tests.md "Phantom contacts and rattle").
  finger_bearing: {friction: [0.5, 0.00078, 0.0001], condim: 4,   # tip edge vs steel flange rim
                   solimp: [0.8, 0.9, 0.001, 0.5, 2.0], solref: [0.002, 1.0]}
  finger_pulley: {friction: [0.5, 0.00024, 0.0001], condim: 4,    # fingertip vs aluminium rim
                  solimp: [0.8, 0.9, 0.001, 0.5, 2.0], solref: [0.002, 1.0]}
  finger_nut: {friction: [0.5, 0.000142, 0.0001], condim: 4,      # fingertip vs steel flats
               solimp: [0.97, 0.99, 0.0003, 0.5, 2.0], solref: [0.002, 1.0]}
  finger_plate: {friction: [0.6, 0.005, 0.0001], condim: 4}     # pad tips vs acetal/washer
  part_plate: {friction: [0.30, 0.0005, 0.00001], condim: 3}    # parts resting on acetal
  part_tray: {friction: [0.30, 0.0005, 0.00001], condim: 3}
  bearing_hole_wall: {friction: [0.30, 0.0005, 0.00001], condim: 3}  # steel vs acetal, dry
  pulley_shaft:
    lubricated: {friction: [0.10, 0.0005, 0.00001], condim: 3}  # silicone-lubricated (paper)
    dry: {friction: [0.45, 0.0005, 0.00001], condim: 3}         # aluminium on steel, dry
  nut_stud_lip: {friction: [0.70, 0.0005, 0.00001], condim: 3}  # the sharp raised lip
  nut_stud_thread: {friction: [0.35, 0.0005, 0.00001], condim: 3}  # thread flanks, lead-in
  nut_washer: {friction: [0.20, 0.0005, 0.00001], condim: 3}
  pulley_board: {friction: [0.30, 0.0005, 0.00001], condim: 3}  # pulley vs washer/stud/standoffs
  default_variant: lubricated  # the paper lubricated the pulley bore for its 20 trials

threading:
  # sim/threading.py: helical coupling switched on when the nut sits coaxially on the stud.
  engage_offset_m: derived     # nut axis within (d - D1) / 2 of the stud axis (its thread crest
                               # overlaps the stud's tooth all round: 0.947 mm basic, 0.63-0.93 mm
                               # with the drawn 6g / 6H sizes) ...
  engage_tilt_deg: derived     # ... and within asin(P / (2 D1)) of it (beyond, the crest's raised
                               # end meets the stud's next tooth: 4.97 deg basic, 4.81-4.97 drawn;
                               # the diameter and pivot are choices, docs/sim-board.md "Threading");
                               # sim/threading.py engagement_window. Numbers override (m, deg):
                               # until 2026-12-25 they were the chosen 0.0004 and 2.0
  square_turns: 0.5            # once caught, the locks square the nut to the stud in proportion to
                               # the turn, over half a turn: the engaged arc reaches across the
                               # diameter (a geometric choice; linear, chosen). 0: at once, as before
  engage_height_m: contact     # ... touching the stud's lead-in or thread (a MuJoCo contact, not the
                               # lip): its crest, the countersink's inner rim, rests on the lead-in's
                               # cone, which is the chamfered teeth (sim/threading.py
                               # engagement_height). Numbers (m, both keys) give a window on the
                               # lower face, this far below the tip and engage_height_above_m above
                               # it: until 2026-12-25 the chosen 0.0020 and 0.0005
  engage_height_above_m: contact
  engage_turn_deg: 15.0        # ... while turned this far clockwise (threads catch) ...
  nut_thread_start_rad: 0.0    # ... and past the point where the nut's thread start meets the
                               # stud's: the nut's start angle from its placement x axis, drawn
                               # uniform in 0..2 pi per trial (the nominal board: 0)
  thread_friction_nm: 0.0      # free-running torque with no axial load: a plain nut has none
                               # (was 0.02, chosen to make it self-locking; the load term below
                               # does that: mu_G 0.15 > tan(lead) = P / (pi d2) = 0.051)
  thread_mu: 0.15              # thread friction mu_G from torque-tension data: nut factor K ~ 0.2
                               # for as-received steel (T = K F d; machinedesign.com "nut factor",
                               # calculator.academy), split as T = F (0.16 P + 0.58 d2 mu_G +
                               # mu_K Dkm / 2) (DIN 946) with mu_G = mu_K, Dkm 16 mm: mu = 0.148
  pitch_diameter_m: 0.010863   # M12x1.75 basic pitch diameter d2 (ISO 724)
  coupling_solref: [0.002, 1.0]  # sim-notes: ~0.4 mm lag at 0.05 Nm with solref 0.002
  # impedance near 1: the thread (and the seat limit) must hold against the fingers and the
  # arm, hundreds of times the nut's own weight; MuJoCo's default 0.9-0.95 let a 10 g nut
  # be pushed straight down the stud by the hand (tried: 2.8 m/s through the thread)
  coupling_solimp: [0.99, 0.999, 0.0001, 0.5, 2.0]
  seat_clearance_m: 0.00005    # hinge seat 0.05 mm above the washer: the nut lands on it
  disengage_above_m: 0.0005    # unscrewed this far above the engagement height: free again
  exact_diagonal_when_engaged: true  # while threaded, every constraint's softness comes from
                               # the exact diagonal of J M^-1 J' (mjENBL_DIAGEXACT), not from
                               # MuJoCo's invweight0 guess, which is orders of magnitude off for
                               # the locked 11 g nut between the pads: opening the fingers on it
                               # blew up within a period (nut jump 2.2 mm, wrist 11 Nm: the nut
                               # trials' protective stops). With it: < 0.001 mm, 0.05 Nm.

tolerances:
  # sim/tolerances.py: each trial draws these sizes uniformly from their zones (the nominal
  # board, perturb=False, takes the zone centres) and writes them over the values above.
  # lower_um / upper_um: deviations from nominal_m in micrometres, as ISO 286-2 tables them.
  # docs/sim-board.md "Sizes from the tolerance zones" lists the sources and what was assumed.
  hole_diameter:        # the acetal plate's hole: 36 +0.2 mm, a sliding fit (paper, sec. 3.1)
    {key: board.hole.diameter_m, nominal_m: 0.036, lower_um: 0, upper_um: 200,
     source: "paper: 36 +0.2 mm"}
  bearing_housing_od:   # SBARB6200ZZ-30 housing fit diameter: g6 at 36 mm (ISO 286-2, 30-50 mm:
                        #   -9 / -25 um): clearance in the hole 0.009 .. 0.225 mm
    {key: parts.bearing.body_diameter_m, nominal_m: 0.036, lower_um: -25, upper_um: -9,
     source: "ISO 286-2 g6 (assumed: the SBARB drawing's class is not in a public source found)"}
  shaft_diameter:       # PSSFAN6 linear shaft: g6 at 6 mm (3-6 mm: -4 / -12 um); Misumi's economy
                        #   shafts are g7 (-4 / -16 um, misumi-ec.com E-PSSFAR page)
    {key: board.shaft.diameter_m, nominal_m: 0.006, lower_um: -12, upper_um: -4,
     source: "ISO 286-2 g6 (Misumi standard shafts; economy line g7 -4/-16 um)"}
  pulley_bore:          # MBRFA30-2-P6: bore P6 = 6 mm round bore, H7 (ISO 286-2, 3-6 mm: 0 / +12 um)
    {key: parts.pulley.bore_diameter_m, nominal_m: 0.006, lower_um: 0, upper_um: 12,
     source: "ISO 286-2 H7 (assumed: Misumi's pulley bore tolerance; drawing not found)"}
  stud_major_diameter:  # SCB12-25 cap screw, M12x1.75 6g (ISO 965-2: d 11.701 .. 11.966 mm)
    {key: board.stud.major_diameter_m, nominal_m: 0.012, lower_um: -299, upper_um: -34,
     source: "ISO 965-2 M12x1.75 6g major diameter"}
  nut_minor_diameter:   # SLBNR12 nut, M12x1.75 6H (ISO 965-2: D1 10.106 .. 10.441 mm)
    {key: parts.nut.bore_diameter_m, nominal_m: 0.010106, lower_um: 0, upper_um: 335,
     source: "ISO 965-2 M12x1.75 6H minor diameter"}
  washer_inner_diameter:  # SPWF12 plain washer, as ISO 7089 M12: d1 13.00 .. 13.27 mm
    {key: board.washer.inner_diameter_m, nominal_m: 0.013, lower_um: 0, upper_um: 270,
     source: "ISO 7089 M12 d1"}
  washer_outer_diameter:  # ISO 7089 M12: d2 23.48 .. 24.00 mm
    {key: board.washer.outer_diameter_m, nominal_m: 0.024, lower_um: -520, upper_um: 0,
     source: "ISO 7089 M12 d2"}
  washer_thickness:       # ISO 7089 M12: h 2.3 .. 2.7 mm
    {key: board.washer.thickness_m, nominal_m: 0.0025, lower_um: -200, upper_um: 200,
     source: "ISO 7089 M12 h"}

uncertainty:
  # sim/uncertainty.py draws all of these from the rng passed to build_board.
  board_xy_sigma_m: 0.001      # board bolted to the table: 1 mm (1 sigma) from the cell file
  board_xy_clip_m: 0.003
  board_yaw_sigma_deg: 0.3
  board_yaw_clip_deg: 1.0
  tray_xy_sigma_m: 0.002       # tray put down by hand
  tray_xy_clip_m: 0.005
  tray_yaw_sigma_deg: 1.0
  tray_yaw_clip_deg: 3.0
  part_xy_radius_m: 0.004      # each part placed by hand: uniform in a 4 mm radius disc
  part_yaw_deg:                # rotation about the part's own axis
    bearing: 180.0             #   axisymmetric: any yaw (uniform +-180)
    pulley: 180.0
    nut: 8.0                   #   flats placed roughly parallel to lab Y: uniform +-8 deg
  friction_jitter: 0.10        # every pair's slide friction scaled by U(1-j, 1+j) per trial

outcome:
  # sim/outcome.py tolerances (paper criteria, section 5). Rotation about lab Z is ignored.
  seat_gap_m: 0.0005           # flange/pulley/nut within 0.5 mm of its seat ("resting on")
  tilt_deg: 2.0                # part axis within 2 deg of the feature axis
  radial_m: 0.0010             # part axis within 1 mm of the feature axis (bearing: in hole)
  rest_speed_mps: 0.005        # a part moving faster than this has not come to rest
  near_m: 0.040                # a part this close (xy) to its feature counts as "near it"
  free_spin_torque_nm: 0.002   # pulley "free to rotate": this torque about the shaft ...
  free_spin_time_s: 0.1        # ... for this long (on a copy of the state) ...
  free_spin_min_deg: 5.0       # ... turns it at least this far
  let_go_s: 2.0                # a part still touching a finger pad at the end is `other` (the robot
                               # still has it); its details' `let_go` is what it does when let go: on
                               # a copy of the state, pads removed and the arm held still, settled
                               # 0.3 s at least, up to this long (sim/board.py BoardRuntime.let_go).
                               # 0: not computed
  nut_seat_torque_nm: 0.2      # nut success: the seat (washer) carried at least this torque while
                               # threaded, i.e. the nut was turned down against it. The paper judged
                               # "finger tight" through Thread's Tz guard (0.4 Nm in the trees, read
                               # at the wrist through the pads and the 0.02 Nm thread friction);
                               # half of it, chosen: a nut resting on the washer carries ~3e-5 Nm

contacts:
  # sim/contacts.py: explicit contact pairs switched on only where their geoms can touch
  # (a speed measure; the contacts MuJoCo finds are the same, see docs/sim-cell.md "Speed").
  gate_pairs: false            # off: measured, it pays only in the bearing's contact phase (5.3 vs
                               # 4.1 x real time) and costs 10-15 % in the pick and carry phases
                               # (its watch, ~7 us per physics step); docs/sim-cell.md "Speed"
  allowance_m: 0.0002          # a pair is on when its geoms' bounds are closer than this; re-checked
                               # when the geoms have moved by a pair's gap (so never too late)
  min_group_pairs: 16          # only body pairs with this many pairs are gated (the pads' few
                               # pairs cost less to test than to watch)
