"""`robmot sim-to-real --detector NAME=DIR` (a detector the code has never seen), the effect
certificate (real effect against the replays' paired mean) and the flagship reports' row of it
(issue 25, items 1, 2 and 5)."""
from __future__ import annotations

import gzip
import json

import numpy as np
import pytest

from sim.base.paths import REPO_ROOT
from sim.cli import main

DETS = REPO_ROOT / "data" / "kitti" / "detections"
PROFILES = REPO_ROOT / "data" / "profiles"
SHORT = "0012,0014"          # 184 val frames


@pytest.fixture(autouse=True)
def _own_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def perturbed(src: str, out, drop: float = 0.15, jitter: float = 0.3, seed: int = 7,
              sequences=None):
    """A detector nobody has seen: a vendored one's files with a share of boxes dropped and
    the scores jittered (so it is not a copy), written as plain NNNN.txt."""
    rng = np.random.default_rng(seed)
    out.mkdir(parents=True, exist_ok=True)
    for f in sorted((DETS / src).glob("*.txt.gz")):
        seq = f.name[:4]
        if sequences is not None and seq not in sequences:
            continue
        rows = []
        for line in gzip.open(f, "rt"):
            t = line.split()
            if not t or rng.random() < drop:
                continue
            t[-1] = f"{float(t[-1]) + rng.normal(0.0, jitter):.4f}"
            rows.append(" ".join(t))
        (out / f"{seq}.txt").write_text("\n".join(rows) + "\n")
    return out


def _err(capsys, argv) -> str:
    assert main(["sim-to-real", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def test_bad_detector_arguments_are_one_line_naming_the_flag_and_the_file(tmp_path, capsys):
    dets = perturbed("pvrcnn", tmp_path / "mine", sequences={"0012"})
    work, out = ["--work", str(tmp_path / "w")], ["--out", str(tmp_path / "r")]
    assert "expected NAME=DIR" in _err(capsys, ["--detector", str(dets), *work, *out])
    assert "vendored detector's name" in _err(capsys, ["--detector", f"casa={dets}", *work, *out])
    err = _err(capsys, ["--detector", f"mine={tmp_path / 'nowhere'}", *work, *out])
    assert "nowhere: --detector mine: detections folder not found" in err
    # the folder holds 0012 only: the missing val sequences are named
    err = _err(capsys, ["--detector", f"mine={dets}", *work, *out])
    assert "no detections file for val sequences 0001, 0006," in err and "0014" in err
    err = _err(capsys, ["--detector", f"mine={dets}", "--sequences", "0012,0002", *work, *out])
    assert "--sequences: 0002 not in the val split" in err
    err = _err(capsys, ["--detector", f"mine={dets}", "--preset", "other=casa", *work, *out])
    assert "--preset other=...: no detector 'other'" in err
    err = _err(capsys, ["--detector", f"mine={dets}", "--preset", "mine=nope", *work, *out])
    assert "--preset mine=nope: neither a preset" in err
    err = _err(capsys, ["--detector", f"mine={dets}", "--profile", str(tmp_path / "p.yaml"),
                        *work, *out])
    assert "p.yaml: --profile mine: profile file not found" in err
    err = _err(capsys, ["--detector", f"mine={dets}", "--labels", str(tmp_path / "nol"),
                        "--sequences", "0012", *work, *out])
    assert "nol: --labels: labels folder not found" in err
    assert not (tmp_path / "w").exists() and not (tmp_path / "r").exists()


def test_a_profile_fitted_on_a_val_sequence_is_refused_for_a_new_detector(tmp_path, capsys):
    import yaml

    d = yaml.safe_load((PROFILES / "pvrcnn.yaml").read_text())
    d["source"]["sequences"] = d["source"]["sequences"] + ["0014"]
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(d))
    dets = perturbed("pvrcnn", tmp_path / "mine", sequences={"0012"})
    err = _err(capsys, ["--detector", f"mine={dets}", "--profile", f"mine={tmp_path / 'p.yaml'}",
                        "--sequences", "0012", "--work", str(tmp_path / "w"),
                        "--out", str(tmp_path / "r")])
    assert "fitted on 0014" in err and "never validate on what a profile was fitted on" in err


def _arm(scores: dict):
    """An arm whose scores are in percent, as track_and_score gives them (sim.metrics.units)."""
    from sim.experiments.sim_to_real import EFFECT_TRACKERS, METRICS, Arm

    return Arm({t: {m: 50.0 for m in METRICS} | {"HOTA": scores.get(t, 60.0)}
                for t in EFFECT_TRACKERS}, {})


def test_the_effect_verdict_is_the_gap_and_the_sign():
    from sim.experiments.sim_to_real import effect_rows, effects_table

    # D_t (robmot) real +1.0; replays +0.5 / +0.7 / +0.9 per seed: mean +0.7, met
    # validity (robmot) real +0.7; replays −0.2 / −0.1 / −0.3: within 1.0 but the sign differs
    # code choices real +5.0; replays +6.5 / +6.0 / +7.0: +1.5 off
    real = _arm({"robmot": 60.0, "robmot-no-dt": 59.0, "robmot-no-validity": 59.3,
                 "robmot-code": 65.0})
    sims = [_arm({"robmot": 60.0, "robmot-no-dt": 60.0 - d, "robmot-no-validity": 60.0 - v,
                  "robmot-code": 60.0 + c})
            for d, v, c in ((0.5, -0.2, 6.5), (0.7, -0.1, 6.0), (0.9, -0.3, 7.0))]
    rows = {r["effect"]: r for r in effect_rows({"real": real, "sim": sims})}
    dt, val, code = rows["dt_robmot"], rows["validity_robmot"], rows["code_choices"]
    assert dt["real"] == pytest.approx(1.0) and dt["mean"] == pytest.approx(0.7) and dt["met"]
    assert dt["per_seed"] == pytest.approx([0.5, 0.7, 0.9])
    assert val["real"] == pytest.approx(0.7) and val["mean"] == pytest.approx(-0.2)
    assert not val["met"] and val["why"] == ["the sign differs"]
    assert code["gap"] == pytest.approx(1.5) and not code["met"]
    assert code["why"] == ["replays +1.50 off"]
    # a small real effect (|real| < 0.5) may have either sign
    small = _arm({"robmot": 60.0, "robmot-no-dt": 59.8})
    rows = {r["effect"]: r for r in effect_rows({"real": small, "sim": [
        _arm({"robmot-no-dt": 60.1}), _arm({"robmot-no-dt": 60.3})]})}
    assert rows["dt_robmot"]["mean"] < 0 < rows["dt_robmot"]["real"] and rows["dt_robmot"]["met"]
    table = effects_table({"detectors": {"casa": {"real": real, "sim": sims}}})
    assert table[2].startswith("| CasA | +1.00 \\| +0.70 ± 0.50 ✓ | +0.70 \\| -0.20 ± 0.25 ✗")


def test_a_flagship_report_sets_the_certificates_row_beside_its_own_number(tmp_path):
    from sim.report import real_effects
    from sim.report.data import Results

    rows = []
    for p, gain in (("casa", 3.0), ("second", 1.0), ("virconv", 2.0)):
        for seed in range(3):
            for t, h in (("robmot", 60.0 + gain + 0.1 * seed), ("robmot-no-dt", 60.0)):  # percent
                rows.append({"tracker": t, "seed": seed, "scenario": "s", "HOTA": h,
                             "noise.profile": p})
    res = Results(rows, ["noise.profile"], ["HOTA"], [], "flagship_dt", tmp_path)
    cert = {"command": "robmot sim-to-real", "seeds": 5, "target": 1.0, "sign": 0.5,
            "detectors": {
                "casa": {"dt_robmot": {"real": 0.96, "mean": 0.83, "ci": 0.4, "met": True}},
                "second": {"dt_robmot": {"real": 0.79, "mean": 2.0, "ci": 0.5, "met": False}}}}

    class Rep:
        def __init__(self):
            self.res, self.blocks = res, []

        def add(self, *lines):
            self.blocks.extend(lines)

        def skip(self, what, why):
            self.blocks.append(f"*{what}: skipped — {why}.*")

    rep = Rep()
    real_effects.section(rep, cert)
    text = "\n".join(rep.blocks)
    assert "## What real scenes say: the sim-to-real effect certificate" in text
    assert "| CasA | +3.1 ± 0.2 | +0.83 ± 0.40 | +0.96 | met |" in text
    assert "| SECOND | +1.1 ± 0.2 | +2.00 ± 0.50 | +0.79 | missed (replays +1.21 off) |" in text
    assert "| VirConv | +2.1 ± 0.2 | – | – | no real files here |" in text
    assert "synthetic scenarios give +1.1 to +3.1 HOTA where real KITTI val gives +0.79 to " \
        "+0.96" in text and "on 1 of 2 detectors" in text
    # a study of other effects gets no such section; without the certificate file, a note
    rep2 = Rep()
    rep2.res = Results([dict(r, tracker="castrack") for r in rows], ["noise.profile"], ["HOTA"],
                       [], "x", tmp_path)
    real_effects.section(rep2, cert)
    assert rep2.blocks == []
    assert real_effects.load_certificate(tmp_path / "none.json") is None


def test_a_new_detector_gets_the_whole_certificate_end_to_end(tmp_path):
    """Perturbed PV-RCNN files under a made-up name, its tracker preset and a fitted profile
    given, two val sequences, two seeds: fit-free but otherwise the whole pipeline."""
    dets = perturbed("pvrcnn", tmp_path / "mydet", sequences={"0012", "0014"})
    js = tmp_path / "all.json"
    argv = ["sim-to-real", "--detector", f"mydet={dets}", "--preset", "mydet=pvrcnn",
            "--profile", f"mydet={PROFILES / 'pvrcnn.yaml'}", "--sequences", SHORT,
            "--seeds", "2", "--no-in-sample", "--workers", "1", "--work", str(tmp_path / "w"),
            "--out", str(tmp_path / "r"), "--json", str(js)]
    assert main(argv) == 0
    text = (tmp_path / "r" / "README.md").read_text()
    data = json.loads(js.read_text())
    d = data["detectors"]["mydet"]
    assert d["sequences"] == ["0012", "0014"] and d["preset"] == "pvrcnn"
    assert [r["effect"] for r in d["effects"]] == ["dt_robmot", "validity_robmot", "dt_code",
                                                   "validity_code", "code_choices",
                                                   "vs_castrack", "vs_ab3dmot"]
    assert all(len(r["per_seed"]) == 2 for r in d["effects"])
    # the report is generated from the same numbers
    lvl = d["level"][0]
    assert lvl["variant"] == "robmot"
    assert f"| mydet | `robmot` | {lvl['real']['HOTA']:.2f} | {lvl['sim_mean']['HOTA']:.2f} ±" \
        in text
    row = next(line for line in text.splitlines()
               if line.startswith("| mydet | ") and "\\|" in line)
    assert row.count("\\|") == 7
    eff = d["effects"][4]
    assert f"{eff['real']:+.2f} \\| {eff['mean']:+.2f} ± {eff['ci']:.2f}" in row
    # the real arm is the perturbed files tracked and scored, not the vendored PV-RCNN's
    from sim.kitti.evaluate import evaluate_folder

    real = evaluate_folder(tmp_path / "w" / "mydet" / "real" / "castrack", split=SHORT,
                           by_range=False)
    assert 100 * real.combined.summary["HOTA"] == pytest.approx(
        d["level"][0]["real"]["HOTA"] - d["effects"][5]["real"])
    summary = json.loads((tmp_path / "r" / "effects.json").read_text())
    assert summary["detectors"]["mydet"]["vs_ab3dmot"]["n"] == 2
    assert "--detector mydet=mydet" in data["command"]
    # --from-work writes the same report and numbers again from the run's results.json
    again = [a if a != str(tmp_path / "r") else str(tmp_path / "r2") for a in argv]
    again = [a if a != str(js) else str(tmp_path / "again.json") for a in again]
    assert main(again + ["--from-work"]) == 0
    # (the same but for the --out its command line names)
    assert (tmp_path / "r2" / "README.md").read_text() == text.replace("--out r ", "--out r2 ")
    again_data = json.loads((tmp_path / "again.json").read_text())
    assert again_data.pop("command") == data.pop("command").replace("--out r ", "--out r2 ")
    assert again_data == data


@pytest.mark.slow
def test_without_a_profile_the_command_fits_one_on_train_minus_val(tmp_path):
    """As `robmot fit-profile` fits it: the same profile, byte for byte."""
    from sim.fit.profile import fit_profile
    from sim.sensor.fitted import read_profile

    dets = perturbed("pvrcnn", tmp_path / "mydet")
    argv = ["sim-to-real", "--detector", f"mydet={dets}", "--preset", "mydet=pvrcnn",
            "--sequences", "0012", "--seeds", "2", "--no-in-sample", "--no-effects",
            "--workers", "1", "--work", str(tmp_path / "w"), "--out", str(tmp_path / "r")]
    assert main(argv) == 0
    mine = read_profile(tmp_path / "w" / "mydet" / "profile.yaml")
    ref, _ = fit_profile(REPO_ROOT / "data" / "kitti" / "label_02", dets, None,
                         "train-minus-val", "mydet", head_start_preset="pvrcnn")
    assert mine.source["sequences"] == ref.source["sequences"]
    assert "0012" not in mine.source["sequences"]
    assert mine.localisation.dt_var_x == pytest.approx(ref.localisation.dt_var_x)
    import yaml

    from sim.sensor.fitted import write_profile

    write_profile(tmp_path / "ref.yaml", ref)
    a, b = (yaml.safe_load((p).read_text()) for p in (tmp_path / "w" / "mydet" /
                                                         "profile.yaml", tmp_path / "ref.yaml"))
    for d in (a, b):
        d["source"].pop("command", None)
    assert a == b       # the fit of `robmot fit-profile`, number for number
    text = (tmp_path / "r" / "README.md").read_text()
    assert "## mydet" in text and "w/mydet/profile.yaml" not in text
