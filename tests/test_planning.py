"""Candidates, planner and oracle: soundness, completeness, symmetry, the CLI."""

import hashlib
import json
import math
import subprocess
from dataclasses import asdict, replace
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from trajectory_check import check_trajectory_file

from cograsp_ms import cli
from cograsp_ms.candidates import grasp_candidates
from cograsp_ms.oracle import FeasibilityOracle
from cograsp_ms.paths import ASSET_DIR
from cograsp_ms.planning.bezier import BezierPath
from cograsp_ms.planning.cspace import FormationSpace
from cograsp_ms.planning.formation import compose, flexed
from cograsp_ms.planning.plan import placed_bases
from cograsp_ms.planning.planner import FAST, PlannerConfig, TransportPlanner
from cograsp_ms.planning.timing import CarryLimits, FormationGeometricPath
from cograsp_ms.planning.trajectory import timed
from cograsp_ms.scenario import Scenario

ROOT = Path(__file__).resolve().parent.parent


def box(x0, y0, x1, y1):
    return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]


def write_scene(tmp_path, walls, name="scene.json", bounds=((0, 0), (10, 6)), table=(2.5, 3.0), table_size=(0.8, 0.6)):
    (bx0, by0), (bx1, by1) = bounds
    mid = (bx0 + bx1) / 2
    scene = {
        "bounds": [list(bounds[0]), list(bounds[1])],
        "walls": walls,
        "rooms": [
            {"id": "west", "polygon": box(bx0, by0, mid, by1), "centre": [(bx0 + mid) / 2, (by0 + by1) / 2], "side": "a"},
            {"id": "east", "polygon": box(mid, by0, bx1, by1), "centre": [(mid + bx1) / 2, (by0 + by1) / 2], "side": "b"},
        ],
        "tables": [{"centre": list(table), "size": list(table_size), "height": 0.28}],
        "parking": [[bx0 + 0.6, by0 + 0.6, 0.0], [bx0 + 0.6, by1 - 0.6, 0.0]],
        "orientations": 8,
    }
    path = tmp_path / name
    path.write_text(json.dumps(scene))
    return path


def bar_object(tmp_path, length=1.0, width=0.1, name="bar.json"):
    handles = [[-length / 2, 0], [length / 2, 0], [0, -width / 2], [0, width / 2]]
    obj = {
        "polygon": box(-length / 2, -width / 2, length / 2, width / 2),
        "thickness": 0.02,
        "mass": 0.6,
        "handles": [{"position": p, "radius": 0.015, "height": 0.1} for p in handles],
    }
    path = tmp_path / name
    path.write_text(json.dumps(obj))
    return path


def test_candidate_counts_on_shipped_scenarios():
    for scene, obj, lo, hi in (("train_a", "long_bar", 20, 150), ("train_b", "rect_panel", 20, 150), ("eval", "asym_panel", 80, 450)):
        counts = [len(grasp_candidates(Scenario.load(scene, obj, t, 0))) for t in range(6)]
        assert all(c > 0 for c in counts), (scene, counts)
        assert lo / 2 <= np.median(counts) <= hi * 1.5, (scene, counts)


def test_candidates_are_deterministic_and_well_formed():
    scenario = Scenario.load("train_a", "long_bar", 0, 3)
    a, b = grasp_candidates(scenario), grasp_candidates(scenario)
    assert a == b
    for c in a:
        assert np.hypot(c.x_r - c.x_g, c.y_r - c.y_g) == pytest.approx(0.55)
        facing = np.arctan2(c.y_g - c.y_r, c.x_g - c.x_r)
        assert np.cos(facing - c.yaw) == pytest.approx(1.0)
        assert scenario.base_is_free(c.base_pose)


def test_open_scene_separated_pair_feasible_and_overlapping_pair_not(tmp_path):
    # a small table so that bases can stand on every side of a 0.6 m bar
    scene = write_scene(tmp_path, [], table_size=(0.3, 0.3))
    scenario = Scenario.load(str(scene), str(bar_object(tmp_path, length=0.6)), 0, 0)
    oracle = FeasibilityOracle(scenario)
    cands = oracle.candidates
    # the two end handles, bases straight out along the bar
    ends = [min((k for k, c in enumerate(cands) if c.handle == h), key=lambda k: abs(np.sin(cands[k].yaw))) for h in (0, 1)]
    plan, reason = oracle.plan(*ends)
    assert plan is not None, reason
    assert plan.verify(scenario).ok
    # two candidates of different handles whose footprints overlap
    from cograsp_ms import robot_model

    overlapping = [
        (i, j)
        for i in range(len(cands))
        for j in range(len(cands))
        if cands[i].handle != cands[j].handle
        and robot_model.footprint_polygon(cands[i].base_pose).intersects(robot_model.footprint_polygon(cands[j].base_pose))
    ]
    assert overlapping
    assert oracle.plan(*overlapping[0]) == (None, "bases_overlap")


def assert_provenance(path: Path, scene: Path, obj: Path) -> None:
    """The file names the code (package version, git commit), the spec files (by content)
    and the planner configuration that made it."""
    provenance = json.loads(path.read_text())["provenance"]
    assert (provenance["package"], provenance["version"]) == ("cograsp-ms", metadata.version("cograsp-ms"))
    is_ancestor = ["git", "merge-base", "--is-ancestor", str(provenance["git_commit"]), "HEAD"]  # HEAD may move on during a run
    assert subprocess.run(is_ancestor, cwd=ROOT, capture_output=True).returncode == 0, provenance["git_commit"]
    assert provenance["scenario"]["scene_sha256"] == hashlib.sha256(scene.read_bytes()).hexdigest()
    assert provenance["scenario"]["object_sha256"] == hashlib.sha256(obj.read_bytes()).hexdigest()
    assert provenance["planner_config"] == json.loads(json.dumps(asdict(FAST)))


def test_object_wider_than_the_passage_has_no_feasible_pair(tmp_path, capsys):
    # a wall across the map with a 0.65 m passage; a 0.9 m square never fits through
    walls = [box(4.9, 0, 5.1, 2.675), box(4.9, 3.325, 5.1, 6)]
    square = {
        "polygon": box(-0.45, -0.45, 0.45, 0.45),
        "thickness": 0.02,
        "mass": 0.8,
        "handles": [{"position": p, "radius": 0.015, "height": 0.1} for p in ([-0.45, 0], [0.45, 0], [0, -0.45], [0, 0.45])],
    }
    obj_path = tmp_path / "square.json"
    obj_path.write_text(json.dumps(square))
    scene_path = write_scene(tmp_path, walls)
    label = ["label", "--scene", str(scene_path), "--object", str(obj_path)]
    assert cli.main(label) == 0
    assert "no feasible pair" in capsys.readouterr().out
    labels = tmp_path / "labels.json"
    assert cli.main([*label, "--json", "--labels-out", str(labels)]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["feasible"] == 0
    assert_provenance(labels, scene_path, obj_path)


def test_plan_writes_a_trajectory_file_with_provenance(tmp_path):
    trajectory = tmp_path / "trajectory.json"
    assert cli.main(["plan", "--scene", "lab", "--object", "lab_bar", "--pair", "0", "7", "--trajectory-out", str(trajectory)]) == 0
    assert_provenance(trajectory, ASSET_DIR / "scenes" / "lab.json", ASSET_DIR / "objects" / "lab_bar.json")
    assert json.loads(trajectory.read_text())["provenance"]["pair"] == [0, 7]


def test_labels_symmetric_deterministic_independent_of_cache_budgets_and_zero_on_same_handle(monkeypatch):
    """The second labelling keeps only the newest mask in each cache (a planner's unpacked
    masks, the process's packed masks and derived fields), so masks are rebuilt when asked
    again, and must agree with the first."""
    from cograsp_ms.planning import cspace, planner
    from cograsp_ms.planning.bounded import BoundedCache

    scenario = Scenario.load("lab", "lab_bar", 0, 0)
    first = FeasibilityOracle(scenario).label_all()
    monkeypatch.setattr(planner, "PLANNER_MASK_BYTES", 0)
    monkeypatch.setattr(planner, "PLANNER_POOLED_BYTES", 0)
    monkeypatch.setattr(cspace, "_shared_masks", BoundedCache(0))
    monkeypatch.setattr(cspace, "_shared_derived", BoundedCache(0))
    second = FeasibilityOracle(scenario).label_all()
    S = first.S
    assert np.array_equal(S, second.S) and np.array_equal(first.codes, second.codes)
    assert np.array_equal(S, S.T)
    assert not S.diagonal().any()
    handles = np.array([c.handle for c in first.candidates])
    assert not S[handles[:, None] == handles[None, :]].any()
    assert S.sum() > 0


def test_masks_shared_across_scenarios_are_those_a_fresh_space_builds():
    """Base masks are memoised per scene and object (and fallback window) across scenarios:
    a candidate offset seen again at another yaw (up to floating-point noise) gets the
    memoised mask, the one a space of its own builds, on the lattice and on a fallback window;
    each lies within the object's mask, as the search assumes."""
    first, second = Scenario.load("eval", "t_panel", 2, 6), Scenario.load("eval", "t_panel", 2, 8)
    a, b = TransportPlanner(first, grasp_candidates(first)), TransportPlanner(second, grasp_candidates(second))
    assert a.space is b.space and a.fine_start.space is b.fine_start.space
    common = [(i, j) for i, x in enumerate(a.offsets) for j, y in enumerate(b.offsets) if np.abs(x - y).max() < 1e-9]
    assert common
    i, j = common[len(common) // 2]
    memoised = a.fine_start.mask(i)
    coarse = FormationSpace(second, b.lattice, b.space.object_margin, b.space.base_margin)
    window = FormationSpace(second, b.fine_start.lattice, b.space.object_margin, b.space.base_margin, coarse, b.fine_start.window)
    assert np.array_equal(b.fine_start.mask(j), memoised) and np.array_equal(memoised, window.base_mask(b.offsets[j]))
    assert np.array_equal(b.mask(j), coarse.base_mask(b.offsets[j]))
    # the search tests only the bases' masks: each must lie within the object's own
    for planner, k in ((b, j), (b.fine_start, j)):
        assert not (planner.mask(k) & ~planner.space.object_free.astype(bool)).any()


def test_placed_bases_is_compose_of_flexed_offsets():
    """The dense check's one-pass placement of both bases equals composing each object frame
    with the base's offset swung about its handle and moved along the line to it (bit for
    bit: labels must not change); a radial move keeps the base facing its handle at the
    arm's length plus the move."""
    rng = np.random.default_rng(3)
    swings, radial = rng.uniform(-0.6, 0.6, (500, 2)), rng.uniform(-0.15, 0.15, (500, 2))
    radial[:100] = 0.0
    q = np.column_stack([rng.uniform(-5, 5, (500, 2)), rng.uniform(-7, 7, 500), swings, radial])
    offsets, anchors = rng.uniform(-1, 1, (2, 3)), rng.uniform(-0.5, 0.5, (2, 2))
    expected = np.stack([compose(q[:, :3], flexed(offsets[k], anchors[k], q[:, 3 + k], q[:, 5 + k])) for k in range(2)], axis=1)
    placed = placed_bases(q, offsets, anchors)
    assert np.array_equal(placed, expected)
    handles = np.stack([compose(q[:, :3], np.append(anchors[k], 0.0))[:, :2] for k in range(2)], axis=1)
    arms = np.linalg.norm(offsets[:, :2] - anchors, axis=1)
    assert np.allclose(np.linalg.norm(placed[..., :2] - handles, axis=2), arms + radial)
    to_handle = handles - placed[..., :2]
    facing = np.arctan2(to_handle[..., 1], to_handle[..., 0]) - placed[..., 2]  # the handle's bearing in the base frame
    assert np.allclose(np.angle(np.exp(1j * (facing - facing[:1]))), 0.0, atol=1e-9)
    unflexed = np.stack([compose(q[:100, :3], flexed(offsets[k], anchors[k], q[:100, 3 + k])) for k in range(2)], axis=1)
    assert np.array_equal(placed[:100], unflexed)


def test_refinement_plans_pairs_a_rigid_formation_cannot_carry(tmp_path):
    """In the lab some pairs fit through the passage only if a base swings about its handle:
    the rigid planner rejects them, the refinement plans them, and its plans pass both
    dense checks and the independent file check. Refinement only ever adds pairs."""
    scenario = Scenario.load("lab", "lab_bar", 0, 0)
    flexible = FeasibilityOracle(scenario)
    rigid = FeasibilityOracle(scenario, PlannerConfig(swing_deg=(0.0,)), candidates=flexible.candidates)
    S_flexible, S_rigid = flexible.label_all(), rigid.label_all()
    assert S_flexible.reasons.get("ok_swing", 0) > 0 and "ok_swing" not in S_rigid.reasons
    assert np.all(S_flexible.S >= S_rigid.S)
    swinging = np.argwhere(S_flexible.S > S_rigid.S)
    assert len(swinging) == 2 * S_flexible.reasons["ok_swing"]
    for i, j in swinging[:2]:
        plan, reason = flexible.plan(int(i), int(j))
        assert reason == "ok_swing" and plan.swings
        assert np.abs(plan.path.control[..., 3:]).max() <= np.deg2rad(30) + 1e-9
        assert plan.verify(scenario).ok
        out = tmp_path / f"swing_{i}_{j}.json"
        trajectory = timed(plan)
        trajectory.write(out)
        assert check_trajectory_file(out, ASSET_DIR / "scenes" / "lab.json", ASSET_DIR / "objects" / "lab_bar.json") == []
        # TOPP-RA saw the swinging bases' true derivatives: the sampled motion keeps the limits
        geometric, s, h = FormationGeometricPath(plan), np.linspace(0.01, plan.path.segments - 0.01, 400), 1e-5
        assert np.allclose(geometric(s, 1), (geometric(s + h) - geometric(s - h)) / (2 * h), atol=1e-4)
        assert np.allclose(geometric(s, 2), (geometric(s + h, 1) - geometric(s - h, 1)) / (2 * h), atol=1e-3)
        rate = np.abs(np.diff(trajectory.robots, axis=0)) / np.diff(trajectory.t)[:, None, None]
        limits = CarryLimits()
        assert rate[..., :2].max() <= 1.05 * limits.velocity and rate[..., 2].max() <= 1.05 * limits.yaw_rate


def test_candidates_wedged_at_the_start_are_planned_on_the_finer_lattice(tmp_path):
    """On an evaluation scene a table stands close to the wall: some bases can leave it only
    through gaps the 9 cm lattice does not resolve. The fallback lattice (twice as fine)
    plans them; without it their pairs would be labelled infeasible."""
    scenario = Scenario.load("eval", "t_panel", 2, 6)
    oracle = FeasibilityOracle(scenario)
    planner = oracle.planner
    m = len(oracle.candidates)
    wedged = [k for k in range(m) if planner.single_feasible(k) and planner.on_fine_lattice(k)]
    assert wedged
    k = wedged[-1]
    for j in range(m):
        if planner.screen(k, j) is None:
            plan, _ = oracle.plan(j, k)
            if plan is not None:
                break
    else:
        raise AssertionError("no feasible pair with a wedged candidate")
    assert plan.verify(scenario).ok
    out = tmp_path / "wedged.json"
    timed(plan).write(out)
    assert check_trajectory_file(out, ASSET_DIR / "scenes" / "eval.json", ASSET_DIR / "objects" / "t_panel.json") == []
    coarse_only = FeasibilityOracle(scenario, PlannerConfig(fallback_refine=1), candidates=oracle.candidates)
    assert coarse_only.plan(j, k) == (None, "single_robot_blocked")


def test_pairs_that_swing_through_a_corridor_are_planned_on_the_finer_lattice(tmp_path):
    """A 0.9 m corridor with a turn: the bar's formation gets through only swinging, with about
    a centimetre to spare, which this lattice does not resolve; the pair is planned on the
    lattice twice as fine, and without that fallback it is labelled infeasible."""
    scenario = Scenario.load("l_corridor", "lab_bar", 1, 0)
    oracle = FeasibilityOracle(scenario)
    planner, m = oracle.planner, len(oracle.candidates)
    swinging = [k for k in range(m) if planner.flexes_alone(k)]
    assert swinging
    pairs = [(i, j) for i in swinging for j in range(m) if planner.screen(i, j) is None]
    plan = next(p for p in (oracle.plan(i, j)[0] for i, j in pairs) if p is not None)
    assert plan.swings and plan.verify(scenario).ok
    out = tmp_path / "corridor.json"
    timed(plan).write(out)
    assert check_trajectory_file(out, ASSET_DIR / "scenes" / "l_corridor.json", ASSET_DIR / "objects" / "lab_bar.json") == []
    coarse_only = FeasibilityOracle(scenario, PlannerConfig(fallback_refine=1), candidates=oracle.candidates)
    assert coarse_only.plan(*plan.pair)[0] is None


def test_in_a_tight_passage_a_swing_is_checked_all_the_way_and_a_pair_that_failed_mid_swing_gets_through():
    """tight_door, the L-panel pair (24, 60) swings through the door. Tested on the lattice
    at its two ends only, every path the search found swung a base into the wall mid-way
    and failed the dense check, repairs included (base_wall); with the footprints between
    the modes tested too (`sweep_samples`), the path found passes. The training scenes'
    passages are not tight: they never test sweeps, so their labels stay as they were."""
    scenario = Scenario.load("tight_door", "l_panel", 0, 0)
    oracle = FeasibilityOracle(scenario)
    assert oracle.planner._checks_sweeps and not FeasibilityOracle(Scenario.load("train_a", "long_bar", 0, 0)).planner._checks_sweeps
    plan, reason = oracle.plan(24, 60)
    assert reason == "ok_swing" and plan.swings and plan.verify(scenario).ok
    ends_only = FeasibilityOracle(scenario, replace(FAST, sweep_samples=0), candidates=oracle.candidates)
    assert ends_only.plan(24, 60) == (None, "base_wall")


def test_candidates_that_fail_alone_in_a_narrow_door_are_tried_on_the_finer_lattice(tmp_path):
    """The L-panel through a 0.73 m door in a 0.3 m wall: the object alone has less than one
    lattice step to spare, so a candidate that cannot carry it alone on this lattice is
    tried on the lattice twice as fine, where this pair swings through (the reference
    planner finds it too); without the fallback it is pruned as single_robot_blocked."""
    scenario = Scenario.load("tight_door", "l_panel", 1, 18)
    oracle = FeasibilityOracle(scenario)
    assert oracle.planner._narrow and not FeasibilityOracle(Scenario.load("train_a", "long_bar", 0, 0)).planner._narrow
    plan, reason = oracle.plan(10, 39)
    assert reason == "ok_swing" and oracle.planner.on_fine_lattice(39) and plan.verify(scenario).ok
    out = tmp_path / "door.json"
    timed(plan).write(out)
    assert check_trajectory_file(out, ASSET_DIR / "scenes" / "tight_door.json", ASSET_DIR / "objects" / "l_panel.json") == []
    coarse_only = FeasibilityOracle(scenario, PlannerConfig(fallback_refine=1), candidates=oracle.candidates)
    assert coarse_only.plan(10, 39) == (None, "single_robot_blocked")


@pytest.mark.parametrize("scene,obj,table,yaw", [("lab", "lab_bar", 0, 0), ("train_a", "long_bar", 2, 5), ("train_b", "rect_panel", 1, 17)])
def test_trajectory_files_pass_an_independent_check(tmp_path, scene, obj, table, yaw):
    scenario = Scenario.load(scene, obj, table, yaw)
    oracle = FeasibilityOracle(scenario)
    rng = np.random.default_rng(0)
    m, checked = len(oracle.candidates), 0
    for _ in range(300):
        i, j = (int(v) for v in rng.choice(m, size=2, replace=False))
        plan, _ = oracle.plan(i, j)
        if plan is None:
            continue
        checked += 1
        out = tmp_path / f"traj_{i}_{j}.json"
        trajectory = timed(plan)
        trajectory.write(out)
        data = json.loads(out.read_text())
        assert np.diff(data["t"]).max() <= 1 / 50 + 1e-6
        assert check_trajectory_file(out, ASSET_DIR / "scenes" / f"{scene}.json", ASSET_DIR / "objects" / f"{obj}.json") == []
        if checked == 3:
            break
    assert checked == 3


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    seed=st.integers(0, 10_000),
    length=st.floats(0.5, 1.2),
    n_walls=st.integers(1, 4),
)
def test_no_reported_trajectory_ever_collides(tmp_path_factory, seed, length, n_walls):
    """Random walls in an open box: every pair reported feasible passes the independent check."""
    tmp = tmp_path_factory.mktemp("prop")
    rng = np.random.default_rng(seed)
    walls = []
    for _ in range(n_walls):
        x, y = rng.uniform(5.5, 9.0), rng.uniform(0.5, 5.5)
        w, h = rng.uniform(0.1, 1.5), rng.uniform(0.1, 1.5)
        walls.append(box(x, y, min(x + w, 9.9), min(y + h, 5.9)))
    scene_path = write_scene(tmp, walls)
    obj_path = bar_object(tmp, length=length)
    scenario = Scenario.load(str(scene_path), str(obj_path), 0, int(rng.integers(8)))
    oracle = FeasibilityOracle(scenario)
    m = len(oracle.candidates)
    for _ in range(6):
        i, j = (int(v) for v in rng.choice(m, size=2, replace=False))
        plan, _ = oracle.plan(i, j)
        if plan is None:
            continue
        out = tmp / f"t_{i}_{j}.json"
        timed(plan).write(out)
        assert check_trajectory_file(out, scene_path, obj_path) == []


def test_dense_check_keeps_the_configured_clearances():
    """Every sample of a reported trajectory keeps the object `object_clearance` from the
    walls and each base `base_clearance` from walls and tables (exact shapely distances)."""
    import shapely

    from cograsp_ms import robot_model
    from cograsp_ms.planning.formation import transform_points

    config = PlannerConfig(object_clearance=0.02, base_clearance=0.015)
    scenario = Scenario.load("lab", "lab_bar", 0, 0)
    oracle = FeasibilityOracle(scenario, config)
    rng = np.random.default_rng(1)
    m, checked = len(oracle.candidates), 0
    ring = np.array(scenario.carried_outline.exterior.coords[:-1])
    for _ in range(200):
        i, j = (int(v) for v in rng.choice(m, size=2, replace=False))
        plan, _ = oracle.plan(i, j)
        if plan is None:
            continue
        obj, bases = plan.poses(plan.sample())
        objects = shapely.polygons(transform_points(obj, ring))
        assert shapely.distance(scenario.walls, objects).min() >= config.object_clearance - 1e-9
        for k in range(2):
            feet = shapely.polygons(transform_points(bases[:, k], robot_model.FOOTPRINT_CORNERS))
            assert shapely.distance(shapely.union(scenario.walls, scenario.tables), feet).min() >= config.base_clearance - 1e-9
        checked += 1
        if checked == 3:
            break
    assert checked == 3


def test_compiled_bezier_points_are_the_bernstein_form_bit_for_bit():
    """Labels depend on the dense check's samples to the last bit (a dataset's content hash
    must not move when the evaluation is compiled), so compare exactly, not approximately.
    The reference is scalar Python arithmetic (libm's pow), not numpy: numpy's AVX-512
    `power` loop is not correctly rounded, so a numpy reference would depend on the CPU."""
    rng = np.random.default_rng(0)
    for segments in (1, 2, 7, 30):
        control = rng.normal(size=(segments, 4, 5)) * 3
        s = np.concatenate([rng.uniform(-0.5, segments + 0.5, 500), np.arange(segments + 1)])
        textbook = np.empty((len(s), 5))
        for n, x in enumerate(s.tolist()):
            x = min(max(x, 0.0), float(segments))
            k = min(int(x), segments - 1)
            u = x - k
            a = 1.0 - u
            b = (math.pow(a, 3.0), 3.0 * (a * a) * u, 3.0 * a * (u * u), math.pow(u, 3.0))
            c = control[k].tolist()
            textbook[n] = [b[0] * c[0][d] + b[1] * c[1][d] + b[2] * c[2][d] + b[3] * c[3][d] for d in range(5)]
        assert np.array_equal(BezierPath(control)(s), textbook)
        assert BezierPath(control)(s.reshape(-1, 1)).shape == (len(s), 1, 5)


def test_a_scenarios_planners_are_freed_as_soon_as_the_last_reference_goes():
    """No reference cycle between a planner and its fallback planners: their masks and search
    arrays (gigabytes on a fallback lattice) must not wait for the garbage collector."""
    import gc
    import weakref

    scenario = Scenario.load("lab", "lab_bar", 0, 0)
    gc.disable()
    try:
        oracle = FeasibilityOracle(scenario)
        planner = oracle.planner
        planners = [planner, planner.fine, planner.fine_start, planner.fine.fine_start]
        assert planner.single_feasible(0) in (True, False)  # masks, heuristics and a search made
        refs = [weakref.ref(p) for p in planners]
        del oracle, planner, planners
        assert [r() for r in refs] == [None] * len(refs)
    finally:
        gc.enable()
