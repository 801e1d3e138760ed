"""SUMO truth source (libsumo in process): conversion, ids, lifetime, errors, occlusion."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from sim.base.errors import ConfigError, UserError
from sim.base.frames import KIND_CODE
from sim.sensor import visible_fraction
from sim.truth.base import get_source_factory
from sim.truth.sumo import front_to_centre, make_source

libsumo = pytest.importorskip("libsumo")

ROOT = Path(__file__).parents[3]
TOWN = ROOT / "scenarios" / "sumo_town_occlusion.yaml"
CROSS = ROOT / "scenarios" / "sumo_intersection.yaml"


def scenario_source(path: Path, n_frames: int | None = None, seed: int | None = None, **changes):
    sc = yaml.safe_load(path.read_text())
    settings = {k: v for k, v in sc["source"].items() if k != "name"}
    settings.update(changes)
    n = n_frames if n_frames is not None else round(sc["duration"] / sc["dt"])
    return make_source(settings, where=str(path), seed=sc["seed"] if seed is None else seed,
                       dt=sc["dt"], n_frames=n)


#------------------------------------------------------------ visibility (the sensor's BEV model)


def visible(frame, i, polys, with_vehicles=False) -> float:
    """Visible fraction of vehicle i from the ego's LiDAR: buildings only, or with every
    other vehicle occluding too."""
    sel = slice(None) if with_vehicles else [i]
    boxes = np.column_stack([frame.xyz[sel, :2], frame.lwh[sel, :2], frame.yaw[sel]])
    vis = visible_fraction(frame.ego_pose[:2, 3], boxes, polys)
    return float(vis[i if with_vehicles else 0])


def hidden(frame, i, polys) -> bool:
    return visible(frame, i, polys) == 0.0


def seen(frame, i, polys, rng=80.0) -> bool:
    near = np.linalg.norm(frame.xyz[i, :2] - frame.ego_pose[:2, 3]) < rng
    return near and visible(frame, i, polys) > 0.5


def longest_run(flags) -> tuple[int, int]:
    best, start = (0, 0), None
    for k, f in enumerate(list(flags) + [False]):
        if f and start is None:
            start = k
        if not f and start is not None:
            if k - start > best[1] - best[0]:
                best = (start, k)
            start = None
    return best


# ---------------------------------------------------------------- conversion

def test_front_to_centre_by_hand():
    front = np.array([[10.0, 0.0, 0.0], [0.0, 10.0, 1.0], [-5.0, 2.0, 0.0]])
    # SUMO: 90 = east, 0 = north, 270 = west (degrees clockwise from north); west is π, the
    # testbed wraps to (−π, π]
    xyz, yaw = front_to_centre(front, np.array([90.0, 0.0, 270.0]), np.array([4.0, 6.0, 12.0]),
                               np.array([1.5, 2.0, 3.8]))
    np.testing.assert_allclose(yaw, [0.0, math.pi / 2, math.pi], atol=1e-12)
    np.testing.assert_allclose(
        xyz, [[8.0, 0.0, 0.75], [0.0, 7.0, 2.0], [1.0, 2.0, 1.9]], atol=1e-9
    )


STRAIGHT_NODES = """<nodes>
  <node id="a" x="0" y="0"/> <node id="b" x="300" y="0"/>
</nodes>"""
STRAIGHT_EDGES = """<edges>
  <edge id="ab" from="a" to="b" numLanes="1" speed="10"/>
  <edge id="ba" from="b" to="a" numLanes="1" speed="10"/>
</edges>"""
STRAIGHT_ROUTES = """<routes>
  <vType id="car" vClass="passenger" length="4.0" width="1.8" height="1.5" sigma="0"/>
  <vType id="truck" vClass="truck" length="12.0" width="2.5" height="3.8" sigma="0"/>
  <vehicle id="ego" type="car" depart="0" departPos="5" departSpeed="max">
    <route edges="ab"/></vehicle>
  <vehicle id="east" type="truck" depart="0" departPos="60" departSpeed="max">
    <route edges="ab"/></vehicle>
  <vehicle id="west" type="car" depart="0" departPos="20" departSpeed="max">
    <route edges="ba"/></vehicle>
</routes>"""


def straight_source(tmp_path: Path, n_frames=40, edges=STRAIGHT_EDGES, routes=STRAIGHT_ROUTES):
    for name, text in (("s.nod.xml", STRAIGHT_NODES), ("s.edg.xml", edges), ("s.rou.xml", routes)):
        (tmp_path / name).write_text(text)
    where = str(tmp_path / "straight.yaml")
    settings = {"network": {"nodes": "s.nod.xml", "edges": "s.edg.xml"}, "routes": ["s.rou.xml"],
                "ego": "ego", "warmup": 1.0}
    return make_source(settings, where=where, seed=0, dt=0.1, n_frames=n_frames)


def test_front_bumper_conversion_on_straight_east_west_edge(tmp_path):
    """While the simulation runs, compare each truth box with what libsumo itself reports."""
    src = straight_source(tmp_path)
    checked = 0
    for f in src.frames():
        for sumo_id, sign in (("east", 1.0), ("west", -1.0)):
            i = np.flatnonzero(f.ids == src.ids[sumo_id])
            assert i.size == 1
            i = int(i[0])
            fx, fy = libsumo.vehicle.getPosition(sumo_id)
            length = libsumo.vehicle.getLength(sumo_id)
            # heading CCW from +x: east 0, west +-pi
            assert math.cos(f.yaw[i]) == pytest.approx(sign, abs=1e-12)
            # eastbound: the centre is half a length WEST of the bumper; westbound: EAST of it
            assert f.xyz[i, 0] == pytest.approx(fx - sign * length / 2, abs=1e-9)
            assert f.xyz[i, 1] == pytest.approx(fy, abs=1e-9)
            assert f.xyz[i, 2] == pytest.approx(f.lwh[i, 2] / 2, abs=1e-9)
            speed = libsumo.vehicle.getSpeed(sumo_id)
            np.testing.assert_allclose(f.velocity[i], [sign * speed, 0.0], atol=1e-9)
            checked += 1
        # the ego is not a truth vehicle; its pose is its box centre at LiDAR height
        assert src.ids["ego"] not in f.ids
        ex, ey = libsumo.vehicle.getPosition("ego")
        np.testing.assert_allclose(f.ego_pose[:3, 3], [ex - 2.0, ey, 1.73], atol=1e-9)
        np.testing.assert_allclose(f.ego_pose[:3, :3], np.eye(3), atol=1e-12)
    assert checked == 80
    i = src.ids["east"]
    assert (
        f.lwh[f.ids == i].tolist() == [[12.0, 2.5, 3.8]]
        and f.kind[f.ids == i][0] == KIND_CODE["truck"]
    )


# ---------------------------------------------------------------- the town scenario

def test_town_short_run_ids_kinds_parked_occluders():
    src = scenario_source(TOWN, n_frames=30)
    assert len(src.occluders) == 12 and all(o.shape[1] == 2 and len(o) >= 3 for o in src.occluders)
    frames, poly_ids = [], None
    for f in src.frames():
        if poly_ids is None:  # read the buildings back from the running simulation
            poly_ids = [
                p for p in libsumo.polygon.getIDList() if libsumo.polygon.getType(p) == "building"
            ]
        frames.append(f)
    assert len(poly_ids) == len(src.occluders)
    assert len(frames) == 30 and [f.frame for f in frames] == list(range(30))
    assert frames[1].t == pytest.approx(0.1)
    first = {}
    for f in frames:
        assert f.ids.dtype == np.int64 and len(np.unique(f.ids)) == len(f)
        assert f.xyz.shape == (len(f), 3) and f.velocity.shape == (len(f), 2)
        assert src.ids["ego"] not in f.ids
        for j, vid in enumerate(f.ids):  # a vehicle keeps its size for its whole life
            first.setdefault(int(vid), f.lwh[j].tolist())
            assert f.lwh[j].tolist() == first[int(vid)]
    f = frames[-1]
    parked = f.kind == KIND_CODE["parked"]
    assert parked.sum() == 10
    assert np.all(np.abs(f.velocity[parked]) < 1e-9)
    # parked beside the road (south kerb at y = -4.8), never on the eastbound lane (y = -1.6)
    assert np.all(np.abs(f.xyz[parked, 1] + 4.8) < 0.05)
    assert set(np.unique(f.kind[~parked])) <= {
        KIND_CODE[k] for k in ("car", "van", "truck", "bus")
    }
    # ids follow each vehicle: consecutive positions are at most one step of travel apart
    for a, b in zip(frames, frames[1:], strict=False):
        common, ia, ib = np.intersect1d(a.ids, b.ids, return_indices=True)
        step = np.linalg.norm(b.xyz[ib, :2] - a.xyz[ia, :2], axis=1)
        assert np.all(step <= 14.0 * 0.1 + 0.3)


def test_town_lead_car_hidden_by_building_for_50_frames():
    src = scenario_source(TOWN)
    fs = list(src.frames())
    assert len(fs) == 300
    lead = src.ids["lead"]
    idx = [int(np.flatnonzero(f.ids == lead)[0]) for f in fs]  # the lead is there all along
    hid = [hidden(f, i, src.occluders) for f, i in zip(fs, idx, strict=False)]
    a, b = longest_run(hid)
    assert b - a >= 50, (a, b)
    # seen (in range, in the clear) before the occlusion and again after it
    assert any(seen(f, i, src.occluders) for f, i in zip(fs[:a], idx[:a], strict=False))
    assert any(
        seen(f, i, src.occluders) for f, i in zip(fs[b : b + 30], idx[b : b + 30], strict=False)
    )
    # the occluder is a building: without buildings the lead is never hidden
    assert not any(hidden(f, i, []) for f, i in zip(fs, idx, strict=False))


def test_determinism_same_seed_same_truth_other_seed_other_traffic():
    def run(seed):
        return list(scenario_source(CROSS, n_frames=20, seed=seed).frames())

    a, b, c = run(3), run(3), run(4)
    for fa, fb in zip(a, b, strict=False):
        for name in ("ids", "xyz", "lwh", "yaw", "velocity", "kind", "ego_pose"):
            np.testing.assert_array_equal(getattr(fa, name), getattr(fb, name))
    assert any(
        len(fa) != len(fc) or not np.array_equal(fa.xyz, fc.xyz)
        for fa, fc in zip(a, c, strict=False)
    )


@pytest.mark.slow
def test_traci_fallback_gives_the_same_truth_as_libsumo(monkeypatch):
    """The socket fallback (traci + the sumo binary of the eclipse-sumo wheel) = libsumo."""
    a = list(scenario_source(CROSS, n_frames=30, seed=2).frames())
    monkeypatch.setenv("ROBMOT_SUMO_API", "traci")
    b = list(scenario_source(CROSS, n_frames=30, seed=2).frames())
    assert len(a) == len(b) == 30 and sum(len(f) for f in a) > 0
    for fa, fb in zip(a, b, strict=False):
        for name in ("ids", "xyz", "lwh", "yaw", "velocity", "kind", "ego_pose"):
            np.testing.assert_allclose(getattr(fa, name), getattr(fb, name), atol=1e-9)


# ---------------------------------------------------------------- lifetime and errors

def test_close_and_reopen_twice_in_one_process():
    # stop early (GeneratorExit), run to the end, and alternate scenarios: each must release
    # libsumo
    for path in (CROSS, TOWN, CROSS):
        g = scenario_source(path, n_frames=50).frames()
        next(g)
        g.close()
        assert len(list(scenario_source(path, n_frames=5).frames())) == 5


def test_second_open_simulation_is_a_clear_error():
    g = scenario_source(CROSS, n_frames=10).frames()
    next(g)
    try:
        with pytest.raises(UserError, match="another SUMO simulation"):
            next(scenario_source(TOWN, n_frames=10).frames())
    finally:
        g.close()
    assert len(list(scenario_source(TOWN, n_frames=3).frames())) == 3


def test_broken_network_names_the_scenario(tmp_path):
    bad_edges = STRAIGHT_EDGES.replace('to="b"', 'to="nowhere"', 1)
    src = straight_source(tmp_path, edges=bad_edges)
    with pytest.raises(UserError, match=r"straight\.yaml: SUMO netconvert failed.*nowhere"):
        next(src.frames())


def test_sumo_error_names_the_scenario(tmp_path):
    routes = STRAIGHT_ROUTES.replace('<route edges="ba"/>', '<route edges="no_such_edge"/>')
    src = straight_source(tmp_path, routes=routes)
    with pytest.raises(UserError, match=r"straight\.yaml: SUMO failed.*no_such_edge"):
        list(src.frames())
    assert len(list(straight_source(tmp_path, n_frames=2).frames())) == 2  # SUMO was released


def test_ego_leaving_early_is_a_clear_error(tmp_path):
    src = straight_source(tmp_path, n_frames=400)  # 300 m at 10 m/s: gone after ~30 s
    with pytest.raises(UserError, match="ego vehicle 'ego' left the SUMO simulation at frame"):
        list(src.frames())


@pytest.mark.parametrize("change, field", [
    ({"ego": ""}, "source.ego"),
    ({"warp": 1}, "source.warp"),
    ({"routes": ["missing.rou.xml"]}, r"source.routes\[0\]"),
    ({"network": {"nodes": "sumo/town/town.nod.xml"}}, "source.network"),
    ({"kinds": {"car": "tank"}}, "source.kinds.car"),
    ({"warmup": -1}, "source.warmup"),
])
def test_bad_settings_raise_config_error(change, field):
    with pytest.raises(ConfigError, match=field):
        scenario_source(TOWN, **change)


def test_registry_resolves_sumo():
    assert get_source_factory("sumo") is make_source


@pytest.mark.slow
def test_town_occlusion_holds_across_seeds():
    for seed in range(1, 6):
        src = scenario_source(TOWN, seed=seed)
        fs = list(src.frames())
        idx = [int(np.flatnonzero(f.ids == src.ids["lead"])[0]) for f in fs]
        a, b = longest_run(hidden(f, i, src.occluders) for f, i in zip(fs, idx, strict=False))
        assert b - a >= 50, (seed, a, b)


@pytest.mark.slow
def test_intersection_cross_traffic_emerges_from_behind_buildings():
    src = scenario_source(CROSS)
    fs = list(src.frames())
    assert len(fs) == 300
    kinds = np.concatenate([f.kind for f in fs])
    assert {KIND_CODE[k] for k in ("car", "van", "truck", "bus")} <= set(kinds.tolist())
    # some vehicle within 80 m is first hidden by a corner building and later seen
    emerged = 0
    for vid in np.unique(np.concatenate([f.ids for f in fs])):
        states = []
        for f in fs:
            j = np.flatnonzero(f.ids == vid)
            if j.size and np.linalg.norm(f.xyz[j[0], :2] - f.ego_pose[:2, 3]) < 80.0:
                states.append("h" if hidden(f, int(j[0]), src.occluders) else
                              "s" if seen(f, int(j[0]), src.occluders) else "p")
        s = "".join(states)
        if "h" * 10 in s and "s" in s[s.index("h" * 10):]:
            emerged += 1
    assert emerged >= 3


def test_network_is_built_once_and_cached_by_content(tmp_path, monkeypatch):
    from sim.truth.sumo import build_network

    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path / "cache"))
    src = straight_source(tmp_path)
    net = build_network(src.s, src.where)
    assert net.is_file() and (tmp_path / "cache") in net.parents
    mtime = net.stat().st_mtime_ns
    assert build_network(src.s, src.where) == net and net.stat().st_mtime_ns == mtime
    src2 = straight_source(tmp_path, edges=STRAIGHT_EDGES.replace('speed="10"', 'speed="12"'))
    assert build_network(src2.s, src2.where) != net  # other inputs, other network
    assert src2.version != src.version  # and cached truth of the old inputs is not reused


def test_missing_sumo_binary_names_the_scenario(tmp_path, monkeypatch):
    import sumo

    monkeypatch.setenv(
        "ROBMOT_CACHE", str(tmp_path / "cache")
    )  # no cached network to fall back on
    monkeypatch.setattr(sumo, "SUMO_HOME", str(tmp_path / "no_sumo"))
    with pytest.raises(UserError, match=r"straight\.yaml: SUMO binary 'netconvert' not found"):
        next(straight_source(tmp_path).frames())
