"""The detector's head start before a KITTI label track begins: fitted by `robmot fit-profile`
into the profile's optional head_start section (sim/fit/head_start.py, sim/sensor/fitted.py)
and drawn by the kitti truth source of a replay (sim/truth/kitti.py), which extends a Car label
track backwards without writing those frames into the run's truth file. A profile without the
section replays exactly as before."""
from __future__ import annotations

import gzip
import hashlib

import numpy as np
import pytest
import yaml

from sim.base.frames import KIND_CODE
from sim.base.paths import REPO_ROOT
from sim.cli import main
from sim.fit.head_start import fit_head_start, head_start_of
from sim.io import vendored
from sim.sensor.fitted import draw_head_starts, read_profile
from sim.truth.kitti import make_source

SEQ = "0014"                # 106 frames; most of its Car label tracks start after frame 0
VEHICLES = ("Car", "Van", "Truck", "Tram")
PROFILES = REPO_ROOT / "data" / "profiles"


@pytest.fixture(autouse=True)
def _own_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def _label_rows(seq=SEQ):
    with gzip.open(vendored.LABELS / f"{seq}.txt.gz", "rt") as fh:
        return [ln.split() for ln in fh if ln.split()[2:3] and ln.split()[2] in VEHICLES]


def _detections(folder, heads: dict, seq=SEQ):
    """The labels as a detector's file (score 10), plus `heads[track id]` boxes at the label's
    first box in the frames just before that Car label track begins (unlabelled boxes)."""
    folder.mkdir(parents=True, exist_ok=True)
    rows = _label_rows(seq)
    lines = [" ".join([p[0], p[2], "0", "0", *p[5:17], "10"]) for p in rows]
    for tid, h in heads.items():
        first = min((p for p in rows if int(p[1]) == tid), key=lambda p: int(p[0]))
        for k in range(1, h + 1):
            lines.append(" ".join([str(int(first[0]) - k), "Car", "0", "0", *first[5:17], "10"]))
    lines.sort(key=lambda ln: int(ln.split()[0]))
    (folder / f"{seq}.txt").write_text("\n".join(lines) + "\n")
    return folder


def _car_starts(seq=SEQ) -> dict:
    starts: dict = {}
    for p in _label_rows(seq):
        if p[2] == "Car":
            starts[int(p[1])] = min(starts.get(int(p[1]), 10 ** 9), int(p[0]))
    return starts


def test_the_fit_finds_the_hand_made_head_starts(tmp_path):
    starts = _car_starts()
    late = sorted(t for t, f0 in starts.items() if f0 >= 8)
    assert len(late) >= 3
    heads = {late[0]: 3, late[1]: 6}
    r0, head = head_start_of(_detections(tmp_path / "det", heads), [SEQ], vendored.LABELS,
                             vendored.CALIB, "casa")
    n_later = sum(f0 > 0 for f0 in starts.values())
    assert head.size == n_later                    # label tracks from frame 0 are left out
    assert sorted(head[head > 0].tolist()) == [3, 6]
    hs = fit_head_start(r0, head, "casa")
    assert sum(hs.n) == n_later and sum(hs.n_heads) == 2
    k = np.clip(np.searchsorted(hs.range_edges_m, r0, side="right") - 1, 0, None)
    for b in range(len(hs.range_edges_m)):
        m = k == b
        want = (head[m] > 0).sum() / m.sum() if m.any() else 0.0
        assert hs.share[b] == pytest.approx(want)
    # fewer than min_heads head starts in every bin: each takes the pooled table of {3, 6}
    for table in hs.lengths:
        assert table[0] == 3 and table[-1] == 6 and np.interp(0.5, hs_levels(), table) == 4.5
    assert hs.max_frames == 6
    # without any extra boxes there is no head start
    _, none = head_start_of(_detections(tmp_path / "plain", {}), [SEQ], vendored.LABELS,
                            vendored.CALIB, "casa")
    assert (none == 0).all()


def hs_levels():
    from sim.sensor.tables import LEVELS

    return LEVELS


def test_committed_profiles_have_a_fitted_head_start():
    for name in ("casa", "pointrcnn", "pvrcnn", "second"):
        hs = read_profile(PROFILES / f"{name}.yaml").head_start
        assert hs is not None and 0.2 < sum(hs.n_heads) / sum(hs.n) < 0.8
        assert f"preset {name}," in hs.method


def _profile(tmp_path, name: str, edit=None):
    d = yaml.safe_load((PROFILES / "casa.yaml").read_text())
    if edit:
        edit(d)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


def _without(d):
    d.pop("head_start")


def _always(h, dontcare: float = 0.0):
    def edit(d):
        hs = d["head_start"]
        hs["share"] = [1.0] * len(hs["share"])
        hs["lengths"] = [[float(h)] * len(row) for row in hs["lengths"]]
        hs["dontcare_share"] = dontcare
    return edit


def _replay_digest(profile, tmp_path, seq="0012", seed=0) -> str:
    from sim.experiments.sim_to_real import replay_folder

    out = replay_folder(str(profile), [seq], seed, tmp_path / f"r-{profile.stem}-{seed}")
    h = hashlib.sha256()
    for f in sorted(out.rglob("*.txt")):
        if f.parent.name != "labels":           # the detections and their meta only
            h.update(f.relative_to(out).as_posix().encode() + f.read_bytes())
    return h.hexdigest()


# the replay of val sequence 0012, seed 0, through data/profiles/casa.yaml without its
# head_start section: first computed with the code of the commit before the head start existed
# (a profile without head_start must still give exactly these files), recomputed whenever the
# committed profile is refitted (last: head-start runs left out of the false boxes, error scale
# per range bin, the latents' shared per-object scale)
BEFORE_0012_SEED0 = "86e0ea25b0e567cfa89125bc4da5192bc85b20e5e349cbd824f98154cdfec43a"


def test_without_head_start_the_replay_is_as_before(tmp_path):
    plain = _profile(tmp_path, "plain", _without)
    digest = _replay_digest(plain, tmp_path)
    assert digest == BEFORE_0012_SEED0

    def never(d):
        d["head_start"]["share"] = [0.0] * len(d["head_start"]["share"])
    assert _replay_digest(_profile(tmp_path, "never", never), tmp_path) == digest
    # and its truth is the labels, with no head_start in the resolved settings
    from sim.run.runner import load_scenario_truth
    from sim.run.scenario import load_scenario

    sc = load_scenario("kitti_replay", ["source.sequence=0012", f"noise.profile={plain}"])
    truth = load_scenario_truth(sc, use_cache=False)
    labels = list(make_source({"sequence": "0012"}, where="<t>", seed=0, dt=0.1,
                              n_frames=None).frames())
    assert "head_start" not in truth.resolved_settings
    for a, b in zip(truth.frames, labels, strict=False):
        assert np.array_equal(a.ids, b.ids) and np.array_equal(a.xyz, b.xyz)


def test_a_head_start_extends_truth_backwards_but_not_the_truth_file(tmp_path):
    from sim.run.runner import load_scenario_truth
    from sim.run.scenario import load_scenario

    prof = _profile(tmp_path, "always5", _always(5))
    sc = load_scenario("kitti_replay", [f"source.sequence={SEQ}", f"noise.profile={prof}"])
    truth = load_scenario_truth(sc, use_cache=False)
    starts = _car_starts()
    labels = {f.frame: f for f in make_source({"sequence": SEQ}, where="<t>", seed=0, dt=0.1,
                                              n_frames=None).frames()}
    for tid, f0 in starts.items():
        frames = [f.frame for f in truth.frames if tid in f.ids]
        assert frames[0] == max(f0 - 5, 0)              # 5 frames earlier, never before 0
        if f0 >= 5:
            lab = labels[f0]
            i = int(np.flatnonzero(lab.ids == tid)[0])
            early = truth.frames[f0 - 5]
            j = int(np.flatnonzero(early.ids == tid)[0])
            # constant velocity backwards from the first box, its size and heading
            np.testing.assert_allclose(early.xyz[j, :2], lab.xyz[i, :2] - 0.5 * lab.velocity[i],
                                       atol=1e-9)
            assert np.array_equal(early.lwh[j], lab.lwh[i]) and early.yaw[j] == lab.yaw[i]
            assert early.kind[j] == KIND_CODE["car"]
    hs = truth.resolved_settings["head_start"]
    assert hs["car_label_tracks"] == len(starts)
    assert hs["with_head_start"] == sum(f0 > 0 for f0 in starts.values())
    # the run folder: the truth file is still the label file; the sensor saw the early boxes
    out = tmp_path / "run"
    assert main(["run", "kitti_replay", "--out", str(out), "--set", f"source.sequence={SEQ}",
                 "--set", f"noise.profile={prof}", "--quiet"]) == 0
    with gzip.open(vendored.LABELS / f"{SEQ}.txt.gz", "rb") as fh:
        assert (out / "truth" / f"{SEQ}.txt").read_bytes() == fh.read()
    meta = np.loadtxt(out / "detections_meta" / f"{SEQ}.txt", ndmin=2)
    early = 0
    for tid, f0 in starts.items():
        early += int(np.sum((meta[:, 0] < f0) & (meta[:, 1] == tid)))
    assert early > 0


def test_head_starts_are_seeded_and_drawn_by_range():
    hs = read_profile(PROFILES / "casa.yaml").head_start

    def heads(seed):
        src = make_source({"sequence": SEQ, "head_start": _plain(hs)}, where="<t>", seed=seed,
                          dt=0.1, n_frames=None)
        list(src.frames())
        return src.resolved_settings()["head_start"]
    assert heads(3) == heads(3)
    u = np.array([[0.0, 0.5], [0.999, 0.5], [0.0, 1.0]])
    got = draw_head_starts(hs, np.array([30.0, 30.0, 30.0]), u)
    assert got[0] == round(np.interp(0.5, hs_levels(), hs.lengths[1])) and got[1] == 0
    assert got[2] == min(round(hs.lengths[1][-1]), hs.max_frames)


def _plain(hs):
    from dataclasses import asdict

    from sim.io.files import plain

    return plain(asdict(hs))


@pytest.mark.parametrize("edit, field", [
    (lambda h: h.update(share=[0.5, 1.5, 0.2, 0.1]), "head_start.share"),
    (lambda h: h.update(share=[0.5, 0.2]), "head_start.share"),
    (lambda h: h["lengths"][1].reverse(), "head_start.lengths[1]"),
    (lambda h: h["lengths"].pop(), "head_start.lengths"),
    (lambda h: h.update(max_frames=0), "head_start.max_frames"),
    (lambda h: h.update(n=[1.5, 2, 3, 4]), "head_start.n"),
    (lambda h: h.update(range_edges_m=[5.0, 20.0, 40.0, 60.0]), "head_start.range_edges_m"),
    (lambda h: h.pop("method"), "head_start.method"),
    (lambda h: h.update(speed=3), "head_start.speed"),
])
def test_bad_head_start_is_one_error_naming_the_field(edit, field, tmp_path,
                                                      assert_profile_refused):
    assert_profile_refused(_profile(tmp_path, "bad", lambda d: edit(d["head_start"])), field)


def test_a_head_start_the_labels_cover_is_written_as_dontcare(tmp_path):
    """dontcare_share: the replay's truth file adds a DontCare row over each box of a covered
    head start (its 2D box, in the image), before the label begins; the detections are drawn
    exactly as without it (its own stream), and the run is scored against that truth file."""
    from sim.experiments.sim_to_real import replay_folder
    from sim.io.camera import kitti_image_boxes as image_boxes
    from sim.io.kitti import read_sequence

    covered = _profile(tmp_path, "covered", _always(5, dontcare=1.0))
    open_ = _profile(tmp_path, "open", _always(5, dontcare=0.0))
    a = replay_folder(str(covered), [SEQ], 0, tmp_path / "a")
    b = replay_folder(str(open_), [SEQ], 0, tmp_path / "b")
    assert (a / f"{SEQ}.txt").read_bytes() == (b / f"{SEQ}.txt").read_bytes()
    with gzip.open(vendored.LABELS / f"{SEQ}.txt.gz", "rb") as fh:
        labels = fh.read()
    assert (b / "labels" / f"{SEQ}.txt").read_bytes() == labels      # nothing covered
    lab, got = read_sequence(vendored.LABELS / f"{SEQ}.txt.gz"), \
        read_sequence(a / "labels" / f"{SEQ}.txt")
    n_dc = int((lab.type == "DontCare").sum())
    extra = np.flatnonzero(got.type == "DontCare")
    starts = _car_starts()
    want = sum(min(5, f0) for f0 in starts.values())       # 5 frames each, never before 0
    assert 0 < extra.size - n_dc <= want
    assert len(got) - len(lab) == extra.size - n_dc        # only DontCare rows were added
    assert np.all(np.diff(got.frame) >= 0)                  # merged by frame
    # each added row is the projected box of a head-start car in a frame before its label
    from sim.run.runner import load_scenario_truth
    from sim.run.scenario import load_scenario
    from sim.truth.kitti import KittiSource

    sc = load_scenario("kitti_replay", [f"source.sequence={SEQ}", f"noise.profile={covered}"])
    truth = {f.frame: f for f in load_scenario_truth(sc, use_cache=False).frames}
    src = KittiSource(SEQ, vendored.LABELS, vendored.CALIB, None)
    old = {(int(f), tuple(np.round(bx, 2))) for f, bx in zip(lab.frame, lab.bbox2d,
                                                              strict=True)}
    added = [(int(f), bx) for f, bx, t in zip(got.frame, got.bbox2d, got.type, strict=True)
             if t == "DontCare" and (int(f), tuple(np.round(bx, 2))) not in old]
    assert len(added) == extra.size - n_dc
    for f, bx in added:
        tf = truth[f]
        early = [i for i, tid in enumerate(tf.ids) if tid in starts and f < starts[tid]]
        boxes = image_boxes(tf.xyz[early], tf.lwh[early], tf.yaw[early], src.camera.calib,
                            src.camera.image_size)
        assert np.min(np.abs(boxes - bx).max(axis=1)) < 0.01
    # robmot run scores the replay against its truth file: the covered early boxes are ignored
    out = tmp_path / "run"
    assert main(["run", "kitti_replay", "--out", str(out), "--set", f"source.sequence={SEQ}",
                 "--set", f"noise.profile={covered}", "--quiet"]) == 0
    assert (out / "truth" / f"{SEQ}.txt").read_bytes() == \
        (a / "labels" / f"{SEQ}.txt").read_bytes()


def test_the_fitted_dontcare_share_of_the_head_starts():
    from sim.fit.head_start import head_start_dontcare
    from sim.fit.observations import DONTCARE, FALSE, Observations

    obs = Observations()
    # one label track (sequence 1, id 7) beginning in frame 5 at x = 20 m
    for k, v in dict(l_seq=[1], l_id=[7], l_frame=[5], l_xy=[[20.0, 0.0]]).items():
        setattr(obs, k, np.asarray(v))
    # its nearest boxes 1, 2, 3 frames before: DontCare, false, DontCare; a far one ignored
    obs.d_seq = np.array([1, 1, 1, 1])
    obs.d_frame = np.array([4, 3, 2, 4])
    obs.d_xyz = np.array([[20.3, 0, 0], [20.9, 0, 0], [21.5, 0, 0], [40.0, 0, 0]])
    obs.d_class = np.array([DONTCARE, FALSE, DONTCARE, FALSE])
    share, n = head_start_dontcare(obs, np.array([4]), [(1, 7, 5)])
    assert n == 1 and share == pytest.approx(2 / 3)
    # no head start, or no box near it: not counted
    assert head_start_dontcare(obs, np.array([0]), [(1, 7, 5)]) == (0.0, 0)
    for name in ("casa", "pointrcnn", "pvrcnn", "second"):
        assert 0.3 < read_profile(PROFILES / f"{name}.yaml").head_start.dontcare_share < 0.7


def test_the_testbed_metrics_of_a_replay_score_the_labels_only(tmp_path):
    """A head start's boxes are truth the sensor sees but no labels: the run's own (BEV)
    metrics treat them as DontCare, as the truth file and robmot eval do."""
    from sim.io.kitti import read_sequence
    from sim.run.runner import run_scenario
    from sim.run.scenario import load_scenario

    prof = _profile(tmp_path, "always5", _always(5))
    r = run_scenario(load_scenario("kitti_replay", [f"source.sequence={SEQ}",
                                                    f"noise.profile={prof}"]))
    lab = read_sequence(vendored.LABELS / f"{SEQ}.txt.gz")
    labelled = {(int(f), int(i)) for f, i, t in zip(lab.frame, lab.track_id, lab.type,
                                                     strict=True) if t != "DontCare"}
    early = evaluable_early = evaluable_labels = 0
    for tf, sf in zip(r.truth, r.sensor, strict=True):
        is_label = np.array([(tf.frame, int(i)) in labelled for i in tf.ids], bool)
        early += int((~is_label).sum())
        evaluable_early += int((sf.evaluable & ~is_label).sum())
        evaluable_labels += int((sf.evaluable & is_label).sum())
    assert early > 0 and evaluable_early == 0 and evaluable_labels > 300
    # the metrics' truth count is the evaluable label boxes
    assert r.metrics["summary"]["FN"] + r.metrics["summary"]["TP"] == evaluable_labels
