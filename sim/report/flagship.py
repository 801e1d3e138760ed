"""The paper's ablation tables, side by side with ours, and plain verdicts on each difference.

Shapes follow the paper: Table "ref_analysis" (HOTA, MOTA, IDSW, MT with D_t Y/N; columns the
five detectors) and Table "w_wo_track_val" (HOTA, MOTA, IDSW with the trajectory validity
mechanism N/Y, per detector). Ours: per seed, HOTA/MOTA are averaged over the study's scenarios
and IDSW/MT summed over them (counts over a set of sequences, as the paper's are over the
KITTI validation set); then mean ± 95 % t-interval over seeds, and the Y − N difference paired
by seed. Paper values are in % (HOTA, MOTA) and counts (IDSW, MT) on KITTI validation.
"""
from __future__ import annotations

from sim.report.stats import Interval, mean_ci, paired_difference, per_seed
from sim.report.tables import fmt, fmt_delta, label, markdown

PROFILE_ORDER = ("virconv", "casa", "pointrcnn", "pvrcnn", "second")
PROFILE_NAMES = {"virconv": "VirConv", "casa": "CasA", "pointrcnn": "PointRCNN",
                 "pvrcnn": "PV-RCNN", "second": "Second"}

# Table "ref_analysis": metric -> {"Y"/"N": per profile in PROFILE_ORDER}
PAPER_DT = {
    "HOTA": {"Y": (85.1, 82.2, 76.7, 78.6, 77.2), "N": (82.7, 79.0, 73.2, 73.8, 73.8)},
    "MOTA": {"Y": (91.4, 90.3, 86.0, 86.8, 85.3), "N": (91.0, 89.4, 84.8, 85.5, 83.9)},
    "IDSW": {"Y": (1, 0, 3, 1, 5), "N": (2, 5, 10, 14, 10)},
    "MT": {"Y": (159, 162, 152, 153, 155), "N": (159, 160, 146, 151, 151)},
}
# Table "w_wo_track_val"
PAPER_VALIDITY = {
    "HOTA": {"N": (85.87, 81.72, 69.37, 74.58, 69.80), "Y": (86.31, 83.61, 78.0, 79.92, 78.73)},
    "MOTA": {"N": (90.88, 86.13, 58.54, 71.02, 56.26), "Y": (91.53, 90.58, 86.55, 86.93, 85.73)},
    "IDSW": {"N": (10, 10, 16, 35, 30), "Y": (1, 0, 3, 1, 7)},
}
HIGHER_IS_BETTER = {"HOTA": True, "MOTA": True, "IDSW": False, "MT": True, "IDF1": True,
                    "drift_mean_m": False, "ghost_tracks_confirmed": False,
                    "ghost_frames_reported": False, "FP": False, "FN": False, "reid_rate": True,
                    "confirm_latency_frames": False}
COUNTS = {"IDSW", "MT", "ML", "FP", "FN", "ghost_tracks_confirmed", "ghost_frames_reported",
          "legit_never_confirmed"}


def how(metric: str) -> str:
    """Counts add up over a study's scenarios; rates and distances average."""
    return "sum" if metric in COUNTS else "mean"


def verdict(paper_delta: float | None, ours: Interval, metric: str) -> str:
    """A plain word on our Y − N difference against the paper's."""
    if ours.mean is None:
        return "no data"
    if ours.half is None:
        return "one seed: no interval"
    better = HIGHER_IS_BETTER.get(metric, True)
    if not ours.excludes_zero():
        if paper_delta is not None and paper_delta == 0:
            return "agrees (no change)"
        return "no measurable effect" + ("" if paper_delta is None else " (paper: an effect)")
    ours_good = (ours.mean > 0) == better
    if paper_delta is None:
        return "improves" if ours_good else "worsens"
    if paper_delta == 0:
        return "disagrees (paper: no change)"
    paper_good = (paper_delta > 0) == better
    if ours_good == paper_good:
        return "agrees (same direction)"
    return "disagrees (opposite direction)"


def ablation(res, flag: str, trackers: tuple[str, str], metrics: list[str], paper: dict,
             title: str, yes_first: bool) -> tuple[list[str], dict] | None:
    """The ablation table by detector profile. flag: 'dt_on' or 'validity_on'; trackers:
    (on, off) names. Returns (markdown lines, data for plots) or None when the study does not
    have the shape (profiles × on/off)."""
    rows = [r for r in res.rows if r["tracker"] in trackers and r["series"] == r["tracker"]
            and r.get(flag) is not None]
    if "noise.profile" not in res.params:
        return None
    profiles = [p for p in PROFILE_ORDER if p in {r.get("noise.profile") for r in rows}]
    if not profiles or {r[flag] for r in rows} != {True, False}:
        return None
    lines = [
        "Our value ± 95 % interval over seeds (n = seeds), and the paper's (KITTI "
        "validation) in brackets. HOTA/MOTA and the rates: mean over the study's "
        "scenarios; counts (IDSW, MT, ghosts): summed over them (per seed).",
        "",
        "Absolute values are not comparable with the paper's: theirs come from real "
        "detectors on the KITTI validation split (hundreds of objects: MT ≈ 160), ours "
        "from simulated detector profiles on a few scripted "
        "scenes (a handful of vehicles each). What can agree or disagree is the direction "
        "and rough size of the Y − N difference.",
        "",
    ]
    header = ["Metric", title] + [PROFILE_NAMES[p] for p in profiles]
    body, verdicts, plot = [], [], {}
    order = ("Y", "N") if yes_first else ("N", "Y")
    for m in metrics:
        if m not in res.metrics:
            continue
        cells = per_seed(rows, ("noise.profile", flag), m, how(m))
        on = {p: cells.get((p, True), {}) for p in profiles}
        off = {p: cells.get((p, False), {}) for p in profiles}
        plot[m] = {"Y": [mean_ci(on[p].values()) for p in profiles],
                   "N": [mean_ci(off[p].values()) for p in profiles]}
        for yn in order:
            src = on if yn == "Y" else off
            row = [label(m) if yn == order[0] else "", yn]
            for p in profiles:
                pv = _paper(paper, m, yn, p)
                cell = fmt(mean_ci(src[p].values()), m)
                row.append(cell + (f" ({_num(pv)})" if pv is not None else ""))
            body.append(row)
        drow = [f"Δ {label(m)}", "Y − N"]
        for p in profiles:
            d = paired_difference(on[p], off[p])
            pd = _paper_delta(paper, m, p)
            drow.append(fmt_delta(d, m) + (f" ({pd:+g})" if pd is not None else ""))
            verdicts.append((m, p, d, pd, verdict(pd, d, m)))
        body.append(drow)
    n = sorted({iv.n for m in plot for yn in plot[m] for iv in plot[m][yn] if iv.n})
    lines += [markdown(header, body), "",
              f"n = {', '.join(map(str, n))} seeds per cell; Δ is paired by seed "
              "(same truth and sensor noise on both sides).", ""]
    lines += verdict_lines(verdicts, paper)
    return lines, {"profiles": profiles, "values": plot}


def _paper(paper: dict, m: str, yn: str, profile: str):
    if m not in paper:
        return None
    return paper[m][yn][PROFILE_ORDER.index(profile)]


def _paper_delta(paper: dict, m: str, profile: str):
    if m not in paper:
        return None
    i = PROFILE_ORDER.index(profile)
    return round(paper[m]["Y"][i] - paper[m]["N"][i], 4)


def _num(v) -> str:
    return f"{v:g}"


def verdict_lines(verdicts, paper: dict) -> list[str]:
    """'Where the simulation agrees with the paper' bullet list, one line per metric."""
    out = ["**Agreement with the paper** (a difference counts when its 95 % interval excludes "
           "zero; differences of % metrics are in percentage points):", ""]
    for m in dict.fromkeys(v[0] for v in verdicts):
        parts = []
        for _, p, d, pd, word in (v for v in verdicts if v[0] == m):
            ours = fmt_delta(d, m)
            theirs = f" vs paper {pd:+g}" if pd is not None else ""
            parts.append(f"{PROFILE_NAMES.get(p, p)} {ours}{theirs}: {word}")
        agree = sum(1 for v in verdicts if v[0] == m and v[4].startswith("agrees"))
        total = sum(1 for v in verdicts if v[0] == m)
        head = (f"- **{m}**: agrees on {agree}/{total} detectors. " if m in paper
                else f"- **{label(m)}** (not in the paper's table): ")
        out.append(head + "; ".join(parts) + ".")
    out.append("")
    return out
