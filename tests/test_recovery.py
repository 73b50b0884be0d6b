"""Recovery on the simulated cell (issue #10): a seeded case that fails the first way. Slow: a
whole robust task tree runs with physics (about a minute on an idle machine).

The seeds are development seeds (not reported ones). The robust tree's straight insertion over the
probed hole centre assembles most bearings, so the first attempt's failure is injected: the
insertion's approach is moved 3 mm off the probed centre (--set), more than the ~0.9 mm the
chamfers capture, and the bearing comes down on the hole's edge. Since the tree tamps only after
a failed check (2026-12-23), those tamps seated this seed's bearing, so they are disabled too
(with them, seeds 1, 2 and 4 were all tamped in with the miss injected).

The recovery does not always work (docs/results/bearing-recovery: 4 of 15 saved with the miss
injected). These tests show that it can, on one seed where it does. Until the wrist sensor's
data-sheet noise (c416049) that seed was 1; then 4 (of seeds 1-6, the only one saved). Since the
check's touches run at 10 mm/s (2026-12-24) seed 4 is not saved. With the probe at 10 mm/s too
(e1af40c), of seeds 1, 3, 5, 6, 7 and 8 the recovery saved 3, 5 and 7; with the probe back at
5 mm/s (c1e19ed) it saved 3 (75.6 s) and not 4 or 5 (stayed jammed, 15-18 mm high). With the
faster free moves and the first check's lower touch starts (2026-12-24, later) it saved seed 3 in
57.4 s (the first check failing on its blocked approach to the flange); with the compliant
bearing pads (d20e161) seed 4 was used; with the faster tree of 2026-12-24 (f449b37: views
reordered, leads before the touches) seed 8, since the regrasp reads flange b's height
(touched first since f449b37) seed 1, and since the fingers meet the hole's wall (e34e43f)
seed 8 again, and since the grasp check touches the tray at 2 N (885608f) seed 14 (below)."""

import math
import re

import mujoco
import numpy as np
import pytest

from bt_assembly.trial import run_trial
from sim.hand import FINGER_FACE_GEOMS, FINGER_PAD_GEOMS

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def jammed_seed(repo_root):
    off = ["bearing_robust/assemble/straight_in/above.offset_m=0.003;0;0"]
    # and the tamps after the failed first check made harmless (the TCP stops 29 mm above the
    # plate): on this seed they seat the missed bearing themselves, and the recovery is not reached
    tamps = "bearing_robust/assemble/straight_in/seated/tamp_and_check"
    off += [f"{tamps}/{name}.{port}" for name in ("tamp_px", "tamp_nx") for port in ("dz_m=0.001", "lead_m=0")]
    # development seed 1: with the compliant bearing pads (d20e161) seed 3, used before, no longer
    # recovered (its recovery's check found the flange 16 mm up), nor did 1 and 7 (11 and 14 mm);
    # 4 did. With the faster tree of 2026-12-24 (f449b37, docs/trees.md "Bearing: under the
    # paper's 20 s") of seeds 1 and 3-8 only 8 recovered; with the regrasp at the height of
    # flange b, which the check now touches first (the same day), only 1 does (8 and 6 end 8 and
    # 10 mm up, 3, 4, 5 and 7 stop rocking at the 4 Nm guard). With the fingers meeting the hole's
    # wall (e34e43f) of seeds 1 and 3-9 only 8 does again (1, 3, 4, 5, 7 and 9 stop rocking at
    # 4 Nm; 6 ends in the safety layer's 6 Nm stop during the rocking). With the grasp check
    # after the pick (852a250) 7 and 8 recovered, 3, 5 and 6 stopped at 4 Nm, and 1, 4 and 9 were
    # 11-17 mm up after the recovery; with its touch at 2 N (885608f) of seeds 1 and 3-25 only
    # 14, 16 and 21 recover (11 stop rocking at 4 Nm, 10 end 9-18 mm up). Just before the bearing's
    # prisms (ca6f3b6) 6, 7, 14 and 21 did; on the prisms (2026-12-25, docs/bench-tests.md
    # "Phantom contacts and rattle") 5, 7 and 22 do (6 stop rocking at 4 Nm, 15 end 15-19 mm up).
    # Which forced seeds recover moves with every change to the cell or the tree; the rate is the
    # campaigns' (README)
    return _forced(repo_root, "bearing", 7, off)


@pytest.fixture(scope="module")
def repo_root():
    from pathlib import Path

    return Path(__file__).resolve().parents[1]


def _forced(repo_root, task, seed, sets):
    """The robust tree of ``task`` on the simulated cell, development seed ``seed``, with the
    ``--set`` overrides that force its first failure."""
    return run_trial(repo_root / "trees" / "robust" / f"{task}.yaml", "sim", seed=seed, sets=sets).result


def _assembled(result):
    """Exit 0 with the tree's verdict, and the cell agrees."""
    assert result.outcome == "success" and result.exit_code == 0, result.message
    assert result.cell_outcome["success"] is True, result.cell_outcome


def _events(result, node_suffix, status):
    return [e for e in result.events if e["node"].endswith(node_suffix) and e.get("status") == status]


def _put_back_picked_again_and_assembled(result, part):
    """The grasp check failed (the part met the tray too early), the part was put back, looked
    at, picked and found square, and the trial assembled."""
    failed = _events(result, "grasp/check_grasp/square", "FAILURE")
    assert failed and "outside" in failed[0]["feedback"], result.message
    for node in ("put_back_and_pick_again/put_back", f"put_back_and_pick_again/locate_{part}_again",
                 "put_back_and_pick_again/pick_again", "check_grasp_again/square"):
        assert _events(result, node, "SUCCESS"), (node, result.message)
    _assembled(result)


def test_robust_bearing_finds_the_jam_and_never_reports_it_assembled(jammed_seed):
    result = jammed_seed
    # the first check fails: the bearing on the hole's edge stands high, so the guarded move down
    # to the flange touch's start is stopped on it (the first check starts its touches 3 mm above
    # a seated flange), or the flange is touched and found outside the tolerance
    assert _events(result, "assemble/straight_in/seated/check", "FAILURE"), \
        "the check after the off-centre insertion should fail"
    why = [e for e in result.events if "assemble/straight_in/seated/check/" in e["node"]
           and e.get("status") == "FAILURE" and ("/blocked_" in e["node"] or "outside" in e.get("feedback", ""))]
    assert why, "the flange stood high: a blocked approach or a height outside the tolerance"
    # the recovery was entered; whatever it does, a failed recovery ends the tree with FAILURE
    # (exit 1), never at the safety layer's caps (a fault, exit 3), and never as success
    assert [e for e in result.events if "recover_jam/" in e["node"] and e["node"].endswith("/regrasp")]
    # before it, the look beside the hole found nothing (the jammed bearing's axis is in the hole)
    assert _events(result, "find_and_reinsert/locate_dropped_bearing", "FAILURE"), result.message
    assert not _events(result, "find_and_reinsert/repick_bearing", "RUNNING")
    if not result.cell_outcome["success"]:
        assert result.exit_code == 1 and result.outcome == "failure", result.message
    else:
        assert result.outcome == "success" and result.exit_code == 0, result.message


def test_robust_bearing_recovers_from_the_jam(jammed_seed):
    """The regrasp, the rocking (until the 25 N press guard ends it with the bearing going
    down), the release, a tamp and the second check."""
    result = jammed_seed
    assert _events(result, "recover_jam/recover/grasp/regrasp", "SUCCESS"), result.message
    assert [e for e in result.events if e["node"].endswith("recover_jam/recover/rock_within/rock/rocking/rock_py")], \
        "the rocking ran"
    assert _events(result, "recover_jam/recover/check_again", "SUCCESS"), result.message
    assert result.outcome == "success" and result.cell_outcome["success"] is True


@pytest.fixture(scope="module")
def dropped_nut(repo_root):
    """The robust nut with its first insertion moved 30 mm beside the stud (development seed 1):
    the nut is released upright on the plate, and the first Thread's fingers close on nothing."""
    off = ["nut_robust/insert/above.offset_m=0.03;0;0"]
    return _forced(repo_root, "nut", 1, off)


def test_robust_nut_finds_a_dropped_nut_picks_it_again_and_threads_it(dropped_nut):
    result = dropped_nut
    first = _events(result, "thread_or_repick/first_attempt/thread", "FAILURE")
    assert first and "no nut in the fingers" in first[0]["feedback"], result.message
    # the re-seat finds no nut on the stud and hands over to the search at once
    empty = _events(result, "reseat/reseat_and_rethread/lift_or_caught/lifted/holds_nut", "FAILURE")
    assert empty and "outside" in empty[0]["feedback"], result.message
    assert not _events(result, "reseat/reseat_and_rethread/thread_reseated", "RUNNING")
    for node in ("find_and_rethread/locate_dropped_nut", "find_and_rethread/correct_dropped",
                 "find_and_rethread/repick_nut", "find_and_rethread/thread_again"):
        assert _events(result, node, "SUCCESS"), (node, result.message)
    _assembled(result)


@pytest.fixture(scope="module")
def dropped_pulley(repo_root):
    """The robust pulley with its first insertion moved 40 mm beside the shaft along -Y
    (development seed 1; along X the gripper's body came down on the shaft's top): the pulley is
    spiralled and released on the plate, and the check, the tamps and the twist, and the check
    again find no pulley on the shaft."""
    off = ["pulley_robust/insert/above.offset_m=0;-0.04;0"]
    return _forced(repo_root, "pulley", 1, off)


def test_robust_pulley_finds_a_dropped_pulley_picks_it_again_and_seats_it(dropped_pulley):
    result = dropped_pulley
    # both checks find no pulley on the shaft: the tips go down past where its top would be
    for node in ("seated/check/touch_pulley", "seated/tamp_and_check/check_tamped/touch_pulley"):
        failed = _events(result, node, "FAILURE")
        assert failed and "without 'pulley_contact' tripping" in failed[0]["feedback"], (node, result.message)
    located = _events(result, "find_and_reinsert/locate_dropped_pulley", "SUCCESS")
    assert located and "mm from around_pose" in located[0]["feedback"], result.message
    for node in ("find_and_reinsert/repick_pulley", "find_and_reinsert/insert_again",
                 "find_and_reinsert/check_repicked"):
        assert _events(result, node, "SUCCESS"), (node, result.message)
    _assembled(result)


def test_robust_bearing_touches_flange_b_again_before_it_tamps(repo_root):
    """Development seed 793616 (793604 until the bearing met the board through prisms,
    2026-12-25): the first check reads flange b 0.64 mm high, where its 2 N guard tripped, before
    the push, and flange a, touched next, seated. Flange b touched again reads seated too, and the
    bearing is verified without a tamp (docs/trees.md, "Bearing: the check's own touch seats many
    of the bearings it then fails", traced on 793645 before the prisms)."""
    result = _forced(repo_root, "bearing", 793616, [])
    assert _events(result, "straight_in/seated/check/seated_a", "SUCCESS"), result.message
    high = _events(result, "straight_in/seated/check/seated_b", "FAILURE")
    assert high, result.message
    height_mm = float(re.search(r"height ([-+][\d.]+) mm", high[0]["feedback"]).group(1))
    assert 6.4 < height_mm < 8.0, high[0]["feedback"]   # high, not low
    for node in ("straight_in/seated/touch_b_again/seated_b", "straight_in/seated/touch_b_again/level",
                 "straight_in/seated/touch_b_again"):
        assert _events(result, node, "SUCCESS"), (node, result.message)
    # nothing after it ran: no tamp, no search, no jam recovery
    assert not [e for e in result.events if any(k in e["node"] for k in ("tamp_and_check", "find_and_reinsert", "recover_jam"))]
    _assembled(result)


@pytest.fixture(scope="module", params=["0;-0.075;0", "-0.05;0;0"], ids=["75mm_-Y", "50mm_-X"])
def bearing_beside_the_hole(repo_root, request):
    """The robust bearing with its first insertion moved beside the hole (development seed 1):
    the bearing is pushed onto the plate at 20 N and released standing on it, the checks find the
    plate where the flange should be, and the tamps meet the plate. Along -X (50 mm) is the case
    an earlier re-pick, turning the grasp square to the line to the hole, jammed on the hole's
    edge (docs/trees.md, "Bearing: a bearing not in the hole")."""
    off = [f"bearing_robust/assemble/straight_in/above.offset_m={request.param}"]
    return _forced(repo_root, "bearing", 1, off)


def _found_on_the_plate_picked_again_and_assembled(result):
    located = _events(result, "find_and_reinsert/locate_dropped_bearing", "SUCCESS")
    assert located and "mm from around_pose" in located[0]["feedback"], result.message
    for node in ("find_and_reinsert/repick_bearing", "find_and_reinsert/straight_in_again"):
        assert _events(result, node, "SUCCESS"), (node, result.message)
    _assembled(result)


def test_robust_bearing_finds_a_bearing_left_beside_the_hole_picks_it_again_and_seats_it(bearing_beside_the_hole):
    result = bearing_beside_the_hole
    for node in ("straight_in/seated/check/seated_a", "straight_in/seated/tamp_and_check/check_tamped/seated_a"):
        failed = _events(result, node, "FAILURE")
        assert failed, (node, result.message)
        # the plate, not a flange 6 mm up
        height_mm = float(re.search(r"height ([-+][\d.]+) mm", failed[0]["feedback"]).group(1))
        assert abs(height_mm) < 0.5, (node, failed[0]["feedback"])
    # found beside the hole, so the jam recovery, which comes after the search, is never tried
    assert not _events(result, "assemble/recover_jam", "RUNNING"), result.message
    _found_on_the_plate_picked_again_and_assembled(result)


class _OpenFingers:
    """The injected failure of a carry: the fingers open while the arm carries the bearing to the
    hole, once the bearing is within ``within_m`` of the hole's axis, as a gripper that lost its
    grip would (its command reaches the simulated gripper, not through the tree). Reaches into the
    simulator, as only a test may."""

    def __init__(self, node: str, within_m: float):
        self.node, self.within_m = node, within_m
        self.dropped_at = None

    def observe(self, ex):
        running = ex.running_node()
        if self.dropped_at is not None or running is None or ex.path_of(running) != self.node:
            return
        hal = getattr(ex.hal, "inner", ex.hal)
        d = hal.scene.data
        at = d.body("bearing").xpos.copy()
        if math.hypot(*(at[:2] - d.site("hole_top").xpos[:2])) < self.within_m:
            hal.gripper.move_to(hal.gripper.max_width_m(), 0.15)
            self.dropped_at = at


@pytest.fixture(scope="module")
def bearing_dropped_on_the_way(repo_root):
    """The robust bearing let go 50 mm short of the hole on the way to it (development seed 1):
    it falls onto the plate and stands there, 34 mm from the hole's axis."""
    drop = _OpenFingers("bearing_robust/assemble/straight_in/above", 0.05)
    trial = run_trial(repo_root / "trees" / "robust" / "bearing.yaml", "sim", seed=1, observers=[drop])
    return trial.result, drop


def test_robust_bearing_finds_a_bearing_dropped_on_the_way_picks_it_again_and_seats_it(bearing_dropped_on_the_way):
    result, drop = bearing_dropped_on_the_way
    assert drop.dropped_at is not None, "the fingers were never opened"
    # over the hole the fingers are found open, before anything goes down the hole
    held = _events(result, "assemble/straight_in/holds", "FAILURE")
    assert held and "outside" in held[0]["feedback"], result.message
    assert not _events(result, "assemble/straight_in/touch", "RUNNING")
    _found_on_the_plate_picked_again_and_assembled(result)


@pytest.fixture(scope="module")
def missed_hole(repo_root):
    """The robust bearing with its first probe's descent moved 15 mm off the located hole along X
    (development seed 1): a finger comes down on the plate, as it would if the camera had put the
    hole that far off, and the probe fails before the bearing is picked."""
    off = ["bearing_robust/find_hole/probe_hole/into_hole/down.offset_m=0.015;0;0"]
    return _forced(repo_root, "bearing", 1, off)


def test_robust_bearing_looks_again_when_the_probe_misses_the_hole(missed_hole):
    result = missed_hole
    blocked = _events(result, "find_hole/probe_hole/into_hole", "FAILURE")
    assert blocked, f"the offset descent should be stopped by the plate: {result.message}"
    assert _events(result, "find_hole/probe_hole/into_hole/blocked", "FAILURE"), "stopped by its force guard"
    # nothing was picked before the hole was found
    picks = [e for e in result.events if e["node"] == "bearing_robust/pick" and e.get("status") == "RUNNING"]
    assert picks and picks[0]["time_s"] > blocked[0]["time_s"]
    for node in ("relocate_hole/relocate/locate_hole_again", "relocate_hole/relocate/probe_again"):
        assert _events(result, node, "SUCCESS"), (node, result.message)
    _assembled(result)


@pytest.fixture(scope="module")
def gave_up_nut(repo_root):
    """The robust nut with its first Thread allowed 2 turns only (development seed 1): it gives up
    without reaching its torque, as a Thread does after max_steps turns on a nut that has not
    caught. On this cell the nut has caught within those turns (it did after 1, and with the grip
    2 mm off the stud's axis too), so the re-seat's guarded lift is held by the thread at 15 N
    and the nut is threaded on from there."""
    off = ["nut_robust/thread_or_repick/first_attempt/thread.max_steps=2"]
    return _forced(repo_root, "nut", 1, off)


def test_robust_nut_threads_on_when_the_first_thread_gives_up(gave_up_nut):
    result = gave_up_nut
    first = _events(result, "thread_or_repick/first_attempt/thread", "FAILURE")
    assert first and "torque limit not reached after 2 turns" in first[0]["feedback"], result.message
    held = _events(result, "reseat/reseat_and_rethread/lift_or_caught/lifted/lift/held_by_thread", "FAILURE")
    assert held, "the lift must be stopped by its force guard, not pull the nut off the thread"
    for node in ("reseat/reseat_and_rethread/lift_or_caught/caught/let_go_caught",
                 "reseat/reseat_and_rethread/thread_reseated",
                 "reseat/reseat_and_rethread/thread_reseated/torque_reached"):
        assert _events(result, node, "SUCCESS"), (node, result.message)
    # the search for a dropped nut never ran
    assert not [e for e in result.events if "/repick/" in e["node"]]
    _assembled(result)


# The leads of the faster robust bearing (f449b37, docs/trees.md "Bearing: under the paper's
# 20 s"): a guarded part of a touch's way at 50 mm/s, and when it meets something, a way back
# before the slow touch. No trial of the 300 reported met anything in a lead, so the branch is
# forced here, on development seed 790002: the probe's second lead lengthened past the wall
# (9 mm against the 7.4 mm free), and the insertion's approach lengthened to 20 mm, into the
# seat (the flange meets the plate 17 mm below its start).

def _probed_centre_mm(result):
    fb = _events(result, "find_hole/probe_hole/centre", "SUCCESS")[0]["feedback"]   # "(x, y, z) mm, ..."
    return [float(v) for v in fb.split(")")[0].strip("(").split(",")]


@pytest.fixture(scope="module")
def lead_base(repo_root):
    return _forced(repo_root, "bearing", 790002, [])


def test_a_probe_lead_that_meets_the_wall_goes_back_and_the_slow_touch_finds_the_same_centre(repo_root, lead_base):
    result = _forced(repo_root, "bearing", 790002, ["bearing_robust/find_hole/probe_hole.across_lead_m=0.009"])
    trips = [e for e in result.events if e.get("kind") == "guard" and e["node"].endswith("probe_hole/lead_nx/lead_nx_free")]
    assert trips, "the lengthened lead should have met the wall"
    assert _events(result, "probe_hole/lead_nx/lead_nx_back", "SUCCESS"), "back to where the lead began"
    assert not _events(lead_base, "probe_hole/lead_nx/lead_nx_back", "SUCCESS")
    base, forced = _probed_centre_mm(lead_base), _probed_centre_mm(result)
    assert abs(forced[0] - base[0]) < 0.05 and abs(forced[1] - base[1]) < 0.05, (base, forced)
    _assembled(result)


def test_an_approach_that_meets_the_part_backs_off_and_the_touch_is_slow(repo_root):
    result = _forced(repo_root, "bearing", 790002,
                     ["bearing_robust/assemble/straight_in/approach/approach_free/near.distance_m=0.02"])
    trips = [e for e in result.events if e.get("kind") == "guard" and e["node"].endswith("straight_in/approach/approach_free")]
    assert trips, "the lengthened approach should have met the seat"
    assert _events(result, "straight_in/approach/approach_back", "SUCCESS")
    touch = [e for e in result.events if e.get("kind") == "guard" and e["node"].endswith("straight_in/touch")]
    # the slow touch's own contact: at 10 mm/s its 2 N guard trips within a fraction of a newton of
    # the limit (without the back-off it would trip at once on the approach's leftover 3.4 N)
    assert touch and -2.5 < touch[0]["measured"] < -2.0, touch
    _assembled(result)


class _Knock:
    """The injected failure of a grasp: while the pick lifts the pulley (the part 2 mm off the
    tray), a torque about the fingers' axis (lab X) for a moment, as a knock would; the grasp gives
    way at ~0.07 Nm (docs/bench-tests.md), and the pulley stays tilted in the fingers. Reaches
    into the simulator, as only a test may."""

    def __init__(self, node: str, torque_nm: float, duration_s: float):
        self.node, self.torque_nm, self.duration_s = node, torque_nm, duration_s
        self.t0 = None
        self.tilt_deg = None

    def observe(self, ex):
        d = getattr(ex.hal, "inner", ex.hal).scene.data
        body = d.body("pulley")
        running = ex.running_node()
        if self.t0 is None and running is not None and ex.path_of(running) == self.node and body.xpos[2] > 0.042:
            self.t0 = d.time
        if self.t0 is not None:
            on = d.time < self.t0 + self.duration_s
            body.xfrc_applied[3:6] = [self.torque_nm if on else 0.0, 0.0, 0.0]
            if not on and self.tilt_deg is None:
                self.tilt_deg = math.degrees(math.acos(min(1.0, abs(float(body.xmat[8])))))


@pytest.fixture(scope="module")
def tilted_pulley(repo_root):
    """The robust pulley knocked in the fingers as the pick lifts it (0.1 Nm for 0.1 s,
    development seed 790101): tilted about 20 deg. Without the grasp check, this knock ended with
    the pulley upside down and seated on the shaft (assembled by the predicate since 4df4abe), and
    a knock of 0.07 Nm for 0.03 s (13.6 deg) with the pulley dropped and the re-pick failing."""
    knock = _Knock("pulley_robust/pick", 0.1, 0.1)
    trial = run_trial(repo_root / "trees" / "robust" / "pulley.yaml", "sim", seed=790101, observers=[knock])
    return trial.result, knock


def test_robust_pulley_finds_a_pulley_tilted_in_the_fingers_puts_it_back_and_picks_it_again(tilted_pulley):
    result, knock = tilted_pulley
    assert knock.tilt_deg is not None and knock.tilt_deg > 10.0, knock.tilt_deg
    # set back on the tray, the tilted pulley's rim meets it millimetres above where a square
    # one would: the first check fails, the pulley is put back, looked at, picked and is square
    _put_back_picked_again_and_assembled(result, "pulley")


class _Tilt:
    """The injected failure of a grasp, as a pose: at the first tick of ``node`` the held part is
    turned by ``deg`` about lab X (the fingers' closing axis) through the middle of its finger
    contacts, so the pads stay on it, and left at rest there; the physics goes on from that state.
    A knock does this on the pulley (above); on the 0.16 kg bearing and the 17 g nut a knock that
    turns the part in the fingers at all spins it (0.3 Nm for 0.1 s made the simulation
    unstable on the nut), so the tilt is set directly. Reaches into the simulator, as only a test
    may. Works on a free joint (the bearing) and on the nut's six scalar joints."""

    def __init__(self, part: str, node: str, deg: float):
        self.part, self.node, self.deg = part, node, deg
        self.tilt_deg = None

    def observe(self, ex):
        running = ex.running_node()
        if self.tilt_deg is not None or running is None or ex.path_of(running) != self.node:
            return
        scene = getattr(ex.hal, "inner", ex.hal).scene
        m, d = scene.model, scene.data
        bid = m.body(self.part).id
        fingers = {m.geom(name).id for name in FINGER_PAD_GEOMS + FINGER_FACE_GEOMS}
        pts = [c.pos.copy() for c in d.contact[:d.ncon]
               if bid in (m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]) and {c.geom1, c.geom2} & fingers]
        assert pts, f"{self.part} is not touching a finger at {self.node}"
        p = np.mean(pts, axis=0)
        turn, rot = np.zeros(4), np.zeros(9)
        mujoco.mju_axisAngle2Quat(turn, np.array([1.0, 0.0, 0.0]), math.radians(self.deg))
        mujoco.mju_quat2Mat(rot, turn)
        pos_t = p + rot.reshape(3, 3) @ (d.xpos[bid] - p)
        quat_t = np.zeros(4)
        mujoco.mju_mulQuat(quat_t, turn, d.xquat[bid])
        j0, nj = m.body_jntadr[bid], m.body_jntnum[bid]
        qadr = np.array([m.jnt_qposadr[j] for j in range(j0, j0 + nj)])
        if nj == 1 and m.jnt_type[j0] == mujoco.mjtJoint.mjJNT_FREE:  # the pose is the joint's
            d.qpos[qadr[0]:qadr[0] + 3] += pos_t - d.xpos[bid]
            d.qpos[qadr[0] + 3:qadr[0] + 7] = quat_t
        else:  # scalar joints: Newton on them with MuJoCo's body Jacobian
            assert all(m.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE for j in range(j0, j0 + nj))
            dofs = [m.jnt_dofadr[j] for j in range(j0, j0 + nj)]
            jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            for _ in range(20):
                mujoco.mj_kinematics(m, d)
                mujoco.mj_comPos(m, d)
                err = np.concatenate([pos_t - d.xpos[bid], _rotation_between(d.xquat[bid], quat_t)])
                if np.linalg.norm(err) < 1e-10:
                    break
                mujoco.mj_jacBody(m, d, jacp, jacr, bid)
                d.qpos[qadr] += np.linalg.lstsq(np.vstack([jacp, jacr])[:, dofs], err, rcond=None)[0]
            else:
                raise AssertionError(f"could not set the {self.part}'s tilted pose: error {np.linalg.norm(err):.2e}")
        for j in range(j0, j0 + nj):
            n = 6 if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE else 1
            d.qvel[m.jnt_dofadr[j]:m.jnt_dofadr[j] + n] = 0.0
        mujoco.mj_forward(m, d)
        self.tilt_deg = math.degrees(math.acos(min(1.0, abs(float(d.xmat[bid][8])))))


def _rotation_between(quat_from, quat_to):
    """The rotation vector (world frame) that turns ``quat_from`` into ``quat_to``."""
    inv, q, v = np.zeros(4), np.zeros(4), np.zeros(3)
    mujoco.mju_negQuat(inv, quat_from)
    mujoco.mju_mulQuat(q, quat_to, inv)
    mujoco.mju_quat2Vel(v, q if q[0] >= 0 else -q, 1.0)
    return v


def _run_tilted(repo_root, task, node, deg, seed):
    """The robust tree of ``task`` with its part turned ``deg`` in the fingers at ``node``."""
    tilt = _Tilt(task, node, deg)
    trial = run_trial(repo_root / "trees" / "robust" / f"{task}.yaml", "sim", seed=seed, observers=[tilt])
    return trial.result, tilt


@pytest.fixture(scope="module")
def tilted_bearing(repo_root):
    """The robust bearing turned 8 deg in the fingers right after the pick lifted it
    (development seed 790300). Without the grasp check (the tree of 6cea5f0), the same bearing
    turned 8 deg before the insertion ended jammed, the jam recovery failing (so did 15 deg;
    2 and 4 deg were saved by the recovery and by the tamps)."""
    return _run_tilted(repo_root, "bearing", "bearing_robust/grasp/check_grasp/bias", 8.0, seed=790300)


def test_robust_bearing_finds_a_bearing_tilted_in_the_fingers_puts_it_back_and_picks_it_again(tilted_bearing):
    result, tilt = tilted_bearing
    assert tilt.tilt_deg is not None and tilt.tilt_deg > 7.5, tilt.tilt_deg
    _put_back_picked_again_and_assembled(result, "bearing")


@pytest.fixture(scope="module")
def tilted_nut(repo_root):
    """The robust nut turned 10 deg in the fingers right after the pick (development seed
    790200). The tree has no grasp check for the nut: it releases the nut on the stud's lead-in
    and the Thread grips it again, which squares it. 4 and 10 deg were assembled this way; at
    20 deg the nut hung 11 deg cocked on the lead-in, the first Thread's grip knocked it off, and
    the dropped-nut search found, threaded and assembled it; at 35 deg it fell off at the release
    and the search threaded it but stopped 3.9 mm short (jammed; docs/verification.md,
    "Recovery")."""
    return _run_tilted(repo_root, "nut", "nut_robust/insert/above", 10.0, seed=790200)


def test_robust_nut_tilted_in_the_fingers_is_squared_by_the_threads_grip_and_assembled(tilted_nut):
    result, tilt = tilted_nut
    assert tilt.tilt_deg is not None and tilt.tilt_deg > 9.5, tilt.tilt_deg
    # nothing fell: the first Thread took the nut and threaded it, no re-seat and no re-pick
    assert _events(result, "thread_or_repick/first_attempt", "SUCCESS"), result.message
    assert not [e for e in result.events if ("thread_or_repick/repick" in e["node"] or "thread_or_repick/reseat" in e["node"])
                and e.get("status") == "RUNNING"]
    _assembled(result)
