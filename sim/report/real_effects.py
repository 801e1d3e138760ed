"""What real scenes say for a study's effect: the sim-to-real effect certificate's row beside
the synthetic scenarios' number (issue 25, item 5).

A flagship study measures an effect — D_t on/off, validity on/off, the authors' code choices —
on scripted scenarios chosen to stress it. `robmot sim-to-real` measures the same effect on
KITTI val twice: on the real detections against the real labels, and on replays of val through
each detector's fitted profile, paired by seed (reports/sim_to_real/effects.json, written with
that report). Set side by side, they tell the scenarios' share of an effect from the
tracker's: where the replays agree with the real data and the synthetic number is larger, the
difference comes from the scenarios, not from the simulated detector.
"""
from __future__ import annotations

import json
from pathlib import Path

from sim.metrics.units import current
from sim.report.stats import Interval, paired_difference, per_seed

CERTIFICATE = Path("reports") / "sim_to_real" / "effects.json"   # relative to the repository
# effect key of the certificate -> (what it is, on tracker, off tracker) in a study's terms
TRACKER_EFFECTS = {"dt_robmot": ("D_t", "robmot", "robmot-no-dt"),
                   "validity_robmot": ("the validity mechanism", "robmot", "robmot-no-validity")}
CODE_CHOICES = {"output": "retrospective", "validity_score": "code", "association": "greedy",
                "report_box": "detection"}
PROFILE_KEY = "noise.profile"
NAMES = {"casa": "CasA", "pointrcnn": "PointRCNN", "pvrcnn": "PV-RCNN", "second": "SECOND",
         "virconv": "VirConv"}


def load_certificate(path=None) -> dict | None:
    """The certificate's effects, in HOTA points (None when the file is not there, e.g. an
    installed wheel); a `units` field other than percent is a ConfigError."""
    if path is None:
        from sim.base.paths import REPO_ROOT  # start-up: loads sim.base.paths

        path = REPO_ROOT / CERTIFICATE
    p = Path(path)
    if not p.is_file():
        return None
    data = json.loads(p.read_text(encoding="utf-8"))
    # effects in HOTA points; one written before the `units` field held points too (the
    # certificate always had them in points), so only another unit is refused
    current(data, str(p))
    return data


def study_effects(res) -> list[tuple[str, str, dict]]:
    """The certificate effects a study measures: [(key, what, {profile or None: Interval of the
    synthetic HOTA difference on − off, paired by seed, averaged over the scenarios})]."""
    out = []
    trackers = set(res.values("tracker"))
    # a swept profile: per profile; one profile (fixed or the scenarios' own): None
    profiles = res.values(PROFILE_KEY) if res.varies(PROFILE_KEY) else [None]
    for key, (what, on, off) in TRACKER_EFFECTS.items():
        if {on, off} <= trackers:
            by = {}
            for p in profiles:
                rows = [r for r in res.rows if p is None or r.get(PROFILE_KEY) == p]
                cells = _hota(rows, ("tracker",))
                by[p] = paired_difference(cells.get((on,), {}), cells.get((off,), {}))
            out.append((key, what, by))
    combo = _code_choice_rows(res)
    if combo is not None:
        all_four, default = combo
        a = _hota(all_four, ()).get((), {})
        b = _hota(default, ()).get((), {})
        out.append(("code_choices", "the authors' code choices (all four against the paper's "
                    "formulation)", {None: paired_difference(a, b)}))
    return out


def _hota(rows, keys) -> dict:
    """{group: {seed: HOTA in points}} (the study's table holds percent: sim.metrics.units)."""
    return {g: dict(d) for g, d in per_seed(rows, keys, "HOTA").items()}


def _code_choice_rows(res):
    """(rows with all four code choices, rows with none) of `robmot`, or None."""
    cols = {f"tracker.set.{k}": v for k, v in CODE_CHOICES.items()}
    if not all(c in res.params for c in cols):
        return None
    from sim.report.data import switch_defaults  # start-up: loads sim.report.data

    d = switch_defaults()
    rows = [r for r in res.rows if r["tracker"] == "robmot"]
    others = [p for p in res.params if p.startswith("tracker.set.") and p not in cols]
    plain = [r for r in rows if all(r.get(p) == d.get(p[len("tracker.set."):]) for p in others)]
    four = [r for r in plain if all(r.get(c) == v for c, v in cols.items())]
    none = [r for r in plain if all(r.get(c) == d.get(c[len("tracker.set."):]) for c in cols)]
    return (four, none) if four and none else None


def _iv(x: Interval) -> str:
    if x.mean is None:
        return "n/a"
    return f"{x.mean:+.1f}" + ("" if x.half is None else f" ± {x.half:.1f}")


def section(rep, certificate=None) -> None:
    """The study's effects set against the certificate's rows (skipped, with a note, when
    the study measures none of them)."""
    effects = study_effects(rep.res)
    if not effects:
        return
    cert = certificate if certificate is not None else load_certificate()
    title = "What real scenes say: the sim-to-real effect certificate"
    rep.add(f"## {title}", "")
    if cert is None:
        rep.skip(title, f"{CERTIFICATE} not found (written by `robmot sim-to-real`)")
        return
    rep.add(
        "This study's number comes from scripted scenarios chosen to stress the effect. The "
        "same effect on KITTI val (HOTA(on) − HOTA(off), Car, TrackEval Kitti2DBox) is "
        "measured by `robmot sim-to-real` twice: on the **real** detections against the real "
        "labels, and on **replays** of val through the detector's fitted profile (paired by "
        f"seed, mean ± 95 % interval over {cert['seeds']} seeds): "
        "[reports/sim_to_real](../sim_to_real/README.md#the-effect-certificate-what-the-replays"
        "-say-an-effect-is-worth). Where the replays agree with the real data (the certificate "
        f"is met: within {cert['target']:g} point, the same sign wherever the real effect "
        f"reaches {cert['sign']:g}), the simulated detector reproduces the effect on real "
        "scenes, so what this study adds beyond the real number is the scenarios' share, not "
        "the tracker's. The study's numbers are the testbed's BEV HOTA on its own scenes, the "
        "certificate's KITTI's 2D HOTA on val: compare sizes and signs, not levels. "
        f"Certificate: `{cert['command']}`.", "")
    dets = list(cert["detectors"])
    for key, what, by in effects:
        body = []
        for det in dets:
            row = cert["detectors"][det].get(key)
            cells = [NAMES.get(det, det)]
            if None not in by:
                cells.append(_iv(by[det]) if det in by else "not in this study")
            if row is None:
                body.append(cells + ["–", "–", "–"])
                continue
            body.append(cells + [f"{row['mean']:+.2f} ± {row['ci']:.2f}", f"{row['real']:+.2f}",
                                 "met" if row["met"] else
                                 f"missed (replays {row['mean'] - row['real']:+.2f} off)"])
        for p in (p for p in by if p is not None and p not in dets):
            body.append([NAMES.get(p, p), _iv(by[p]), "–", "–", "no real files here"])
        head = ["detector"] + (["this study (synthetic), Δ HOTA"] if None not in by else []) + \
            ["replays of KITTI val, Δ HOTA", "real KITTI val, Δ HOTA", "replays vs real"]
        rows = [cert["detectors"][d][key] for d in dets if key in cert["detectors"][d]]
        synth = [iv.mean for iv in by.values() if iv.mean is not None]
        lead = f"**{what[0].upper() + what[1:]}**" + (
            " (per detector profile, each with its own preset):" if None not in by else
            f": this study, over its runs (the scenarios' own detector profile), Δ HOTA "
            f"{_iv(by[None])}; on KITTI val:")
        lines = [lead, "", markdown_table(head, body), ""]
        if rows and synth:
            real = [r["real"] for r in rows]
            rep_m = [r["mean"] for r in rows]
            lines += [f"So the synthetic scenarios give {_span(synth, 1)} HOTA where real KITTI "
                      f"val gives {_span(real, 2)} and its replays {_span(rep_m, 2)}; the "
                      f"replays meet the real effect on {sum(r['met'] for r in rows)} of "
                      f"{len(rows)} detectors.", ""]
        rep.add(*lines)


def _span(xs, nd: int) -> str:
    lo, hi = min(xs), max(xs)
    return f"{lo:+.{nd}f}" if round(lo, nd) == round(hi, nd) else f"{lo:+.{nd}f} to {hi:+.{nd}f}"


def markdown_table(head, body) -> str:
    from sim.report.tables import markdown  # start-up: loads numpy, scipy, numba, yaml

    return markdown(head, body)


__all__ = ["CERTIFICATE", "load_certificate", "section", "study_effects"]
