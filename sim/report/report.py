"""write_report(DIR): the Markdown + PNG report of a finished study (see sim/report/__init__).

Each section needs certain columns (and variation in them); without them it writes one line
saying what it would need, so a report never silently drops a figure.
"""
from __future__ import annotations

import shutil
from pathlib import Path

from sim.base.paths import REPO_ROOT
from sim.io.outdir import REPORT, STUDY_REPORT, check_files, check_target, staged, staged_files
from sim.report import flagship, occlusion, paired, real_effects
from sim.report.data import SERIES, Results, load_results, switch_columns, switch_defaults
from sim.report.plots import FIXED, assign_colours, bars_per_setting, grouped_bars, line_panels
from sim.report.stats import Interval, group_intervals, mean_ci, paired_difference, per_seed
from sim.report.tables import fmt, fmt_delta, label, markdown, scale

REPORT_FILE = "report.md"
PUBLISH_FILE = "README.md"
FIG_PREFIX = "fig_"
# drift is always shown with its coverage, the share of hidden frames it averages over
SUMMARY_METRICS = ("HOTA", "MOTA", "IDF1", "IDSW", "MT", "ML", "FP", "FN", "drift_mean_m",
                   "drift_coverage", "reid_rate", "ghost_tracks_confirmed",
                   "ghost_frames_reported", "confirm_latency_frames")
SWITCH_METRICS = ("HOTA", "MOTA", "IDF1", "IDSW", "FP", "FN", "ghost_frames_reported",
                  "confirm_latency_frames", "drift_mean_m", "drift_coverage")
SWITCH_NOTES = {
    "output=retrospective": "Retrospective output reports the frames of a track before it was "
                            "confirmed, which an online tracker cannot know at that time: its "
                            "gain is not available online.",
    "validity_score=code": "The code's max(s, 1) lets every low-score detection count as 1, so "
                           "tracks (ghosts included) confirm sooner.",
    "report_box=detection": "Reporting the detection box copies its jitter into the output.",
}
OCCLUSION_FRAMES = "occlusion_frames"   # derived column: measured hidden frames of the setting


class Report:
    """Collects Markdown blocks and figure files while the sections run."""

    def __init__(self, res: Results, out: Path):
        self.res, self.out = res, out
        self.blocks: list[str] = []
        self.figures: list[Path] = []
        order = [t for t in FIXED if any(r["tracker"] == t for r in res.rows)]
        labels = sorted({r[SERIES] for r in res.rows},
                        key=lambda lab: (order.index(lab.split(" · ")[0]) if lab.split(" · ")[0]
                                         in order else len(order), lab))
        self.series = labels
        self.colours = assign_colours(labels)

    def add(self, *lines: str) -> None:
        self.blocks.extend(lines)

    def figure(self, name: str, draw, alt: str) -> None:
        path = self.out / f"{FIG_PREFIX}{name}.png"
        draw(path)
        self.figures.append(path)
        self.add(f"![{alt}]({path.name})", "")

    def skip(self, what: str, why: str) -> None:
        self.add(f"*{what}: skipped — {why}.*", "")


def write_report(study_dir, publish=None, *, occlusion_key: str | None = None) -> Path:
    """Write DIR/report.md and DIR/fig_*.png from DIR/results.parquet; with `publish`, also
    that folder's README.md (with the one command that regenerates it) and the PNGs; a
    non-empty `publish` folder must be a published report (its .robmot-report marker and
    only the files it lists). The report is drawn in a hidden subfolder of DIR and swapped in
    with signals held (sim.io.outdir.staged_files): Ctrl-C leaves the old report whole or the
    new one whole, and a report.md or fig_*.png robmot did not write is refused before any
    work. Returns the path of report.md."""
    d = Path(study_dir)
    if publish is not None:     # refused before any work: a folder that is not ours
        check_target(publish, REPORT, "--publish")
    check_files(d, STUDY_REPORT, "DIR")
    res = load_results(d)
    with staged_files(d, STUDY_REPORT, "DIR") as tmp:
        rep = Report(res, tmp)
        sections(rep, occlusion_key)
        body = "\n".join(rep.blocks).rstrip() + "\n"
        (tmp / REPORT_FILE).write_text(header(res, f"robmot report {_shown(d)}") + body,
                                       encoding="utf-8")
    path = d / REPORT_FILE
    if publish is not None:
        pub = Path(publish)
        # only a folder marked as a published report is replaced, as a whole (sim.io.outdir)
        with staged(pub, REPORT, "--publish") as tmp:
            for fig in rep.figures:
                shutil.copyfile(d / fig.name, tmp / fig.name)
            (tmp / PUBLISH_FILE).write_text(header(res, publish_command(res, pub)) + body,
                                            encoding="utf-8")
    return path


def _shown(p: Path) -> str:
    """A path as it may appear in a committed file: relative to the repository when inside
    it, else as the user gave it if relative, else only its name."""
    try:
        return str(p.resolve().relative_to(REPO_ROOT))
    except ValueError:
        return str(p) if not p.is_absolute() else p.name


def publish_command(res: Results, pub: Path) -> str:
    stem = res.study
    study_file = REPO_ROOT / "scenarios" / "studies" / f"{stem}.yaml"
    src = f"scenarios/studies/{stem}.yaml" if study_file.is_file() else "STUDY_FILE"
    return (f"robmot study {src} --out runs/{stem} && "
            f"robmot report runs/{stem} --publish {_shown(pub)}")


# --------------------------------------------------------------------------------------------
# header
# --------------------------------------------------------------------------------------------
def header(res: Results, command: str) -> str:
    rows = res.rows
    spec = res.study_spec
    swept = [p for p in res.params if res.varies(p)]
    fixed = [p for p in res.params if not res.varies(p) and res.has(p)]
    wall = sum(r.get("wall_s") or 0.0 for r in rows)
    seeds = res.values("seed")
    lines = [f"# Study `{res.study}`", ""]
    if spec.get("description"):
        lines += [str(spec["description"]).strip(), ""]
    lines += ["Regenerate:", "", "```sh", command, "```", ""]
    lines += [f"- runs: {len(rows)}; run time {wall:.0f} s summed over runs "
              f"(mean {wall / len(rows):.2f} s per run)",
              f"- scenarios: {', '.join(res.values('scenario'))}",
              f"- trackers: {', '.join(res.values('tracker'))}",
              f"- seeds: {len(seeds)} ({_seed_list(seeds)})"]
    for p in swept:
        lines.append(f"- swept `{p}`: {', '.join(map(_v, res.values(p)))}")
    for p in fixed:
        lines.append(f"- fixed `{p}` = {', '.join(map(_v, res.values(p)))}")
    lines += ["", "Values are mean ± 95 % Student-t interval over seeds (n = number of seeds; "
              "for a rate of a yes/no outcome over few seeds the t-interval is approximate "
              "and may reach past 0 or 100 %). "
              "A seed fixes the truth and the sensor noise, so trackers and settings are "
              "compared on the same detections (differences are paired by seed). Within a "
              "seed, whatever is not on a figure's axis or in a table's row (the scenarios of "
              "the mix, other swept parameters) is averaged first. HOTA, MOTA, IDF1 and "
              "re-id rate are in %.", ""]
    return "\n".join(lines) + "\n"


def _seed_list(seeds) -> str:
    if seeds and seeds == list(range(seeds[0], seeds[-1] + 1)) and len(seeds) > 2:
        return f"{seeds[0]}–{seeds[-1]}"
    return ", ".join(map(str, seeds))


def _v(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


# --------------------------------------------------------------------------------------------
# sections
# --------------------------------------------------------------------------------------------
def sections(rep: Report, occlusion_key: str | None) -> None:
    dt_ablation(rep)
    validity_ablation(rep)
    switches(rep)
    real_effects.section(rep)   # the sim-to-real certificate's row for the study's effects
    occlusion_section(rep, occlusion_key)
    summary(rep)
    paired_trackers(rep)
    per_scenario(rep)
    sigma(rep)
    ghost_rate(rep)
    range_bins(rep)


def curves(rows: list[dict], x_key: str, metric: str, how: str = "mean") -> dict:
    """{series: [(x, Interval)]} sorted by x."""
    out: dict[str, list] = {}
    for (series, x), iv in sorted(group_intervals(rows, (SERIES, x_key), metric, how).items(),
                                  key=lambda kv: (kv[0][0], kv[0][1])):
        out.setdefault(series, []).append((x, iv))
    return out


def _ordered(rep: Report, d: dict) -> dict:
    return {s: d[s] for s in rep.series if s in d}


def _numeric(res: Results, key: str) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in res.values(key))


def _averaged_over(res: Results, exclude: set[str]) -> str:
    others = [p for p in res.params if res.varies(p) and p not in exclude]
    parts = []
    if res.varies("scenario") and "scenario" not in exclude:
        parts.append(f"{len(res.values('scenario'))} scenarios")
    parts += [f"`{p}`" for p in others]
    return f" Averaged within each seed over {', '.join(parts)}." if parts else ""


def dt_ablation(rep: Report) -> None:
    res = rep.res
    out = flagship.ablation(res, "dt_on", ("robmot", "robmot-no-dt"),
                            ["HOTA", "MOTA", "IDSW", "MT", "drift_mean_m", "drift_coverage",
                             "reid_rate"],
                            flagship.PAPER_DT, "D_t", yes_first=True)
    if out is None:
        return
    lines, data = out
    lines = lines + _ablation_coverage_notes(res, "dt_on", ("robmot", "robmot-no-dt"))
    rep.add("## D_t ablation by detector profile (paper Table \"ref_analysis\")", "",
            "RobMOT with D_t in S = H P Hᵀ + R + D_t (`robmot`, Y) and without it "
            "(`robmot-no-dt`, N), each detector profile with its own preset "
            "(`noise.profile` coupled with `tracker.preset`). The paper's table scores the "
            "state prediction before each update; ours scores what the tracker reports "
            "(online, filtered boxes).", "")
    rep.add(*lines)
    _ablation_figure(rep, "dt_ablation", data, flagship.PAPER_DT, "D_t",
                     "D_t ablation: ours (bars, 95 % CI) vs paper (diamonds)")


def validity_ablation(rep: Report) -> None:
    res = rep.res
    out = flagship.ablation(res, "validity_on", ("robmot", "robmot-no-validity"),
                            ["HOTA", "MOTA", "IDSW", "ghost_tracks_confirmed",
                             "ghost_frames_reported", "confirm_latency_frames"],
                            flagship.PAPER_VALIDITY, "Validity", yes_first=False)
    if out is None:
        return
    lines, data = out
    rep.add("## Trajectory validity ablation by detector profile (paper Table "
            "\"w_wo_track_val\")", "",
            "RobMOT with the validity mechanism (`robmot`, Y) and without it "
            "(`robmot-no-validity`, N: a score threshold at the preset's α_nconf and a fixed "
            "max-age, the CasTrack/AB3DMOT-style baseline).", "")
    rep.add(*lines)
    _ablation_figure(rep, "validity_ablation", data, flagship.PAPER_VALIDITY, "validity",
                     "Validity ablation: ours (bars, 95 % CI) vs paper (diamonds)")


def _ablation_coverage_notes(res: Results, flag: str, trackers: tuple[str, str]) -> list[str]:
    """One line per detector profile whose Y and N drift cover very different shares of the
    hidden frames."""
    if "drift_mean_m" not in res.metrics or paired.COVERAGE not in res.metrics:
        return []
    rows = [r for r in res.rows if r["tracker"] in trackers and r[SERIES] == r["tracker"]
            and r.get(flag) is not None]
    cells = {m: per_seed(rows, ("noise.profile", flag), m)
             for m in ("drift_mean_m", paired.COVERAGE)}
    out = []
    for p in flagship.PROFILE_ORDER:
        note = _drift_note(cells, "drift_mean_m", (p, False), (p, True), trackers[1],
                           trackers[0])
        if note:
            out.append(note.replace("† ", f"† {flagship.PROFILE_NAMES[p]}: ", 1))
    return out + ([""] if out else [])


def _ablation_figure(rep, name, data, paper, what, title) -> None:
    profiles = data["profiles"]
    cats = [flagship.PROFILE_NAMES[p] for p in profiles]
    panels = []
    for m in ("HOTA", "MOTA"):
        if m not in data["values"]:
            continue
        vals = data["values"][m]
        pap = {f"{what} {yn}": [paper[m][yn][flagship.PROFILE_ORDER.index(p)] for p in profiles]
               for yn in ("Y", "N")} if m in paper else {}
        panels.append({"ylabel": label(m), "scale": scale(m),
                       "series": {f"{what} Y": vals["Y"], f"{what} N": vals["N"]},
                       "paper": pap})
    if not panels:
        return
    colours = {f"{what} Y": FIXED["robmot"],
               f"{what} N": FIXED["robmot-no-dt" if what == "D_t" else "robmot-no-validity"]}
    rep.figure(name, lambda p: grouped_bars(p, cats, panels, title, colours,
                                            xlabel="detector profile"),
               f"{what} ablation per detector profile")


def switches(rep: Report) -> None:
    """The authors' code choices, one at a time against the default (Flagship 3)."""
    res = rep.res
    cols = [c for c in switch_columns(res) if res.varies(c)]
    if not cols:
        return
    defaults = switch_defaults()
    rows = [r for r in res.rows if r["tracker"] == "robmot"]
    base = "robmot"
    # the default first, then one change at a time, then combinations
    labels = sorted((s for s in rep.series if s.split(" · ")[0] == "robmot"),
                    key=lambda s: (s.count(",") + (s != "robmot"), s))
    if base not in labels:
        rep.skip("Tracker switches", "no run of `robmot` with every switch at its default "
                                     "to compare against")
        return
    metrics = [m for m in SWITCH_METRICS if m in res.metrics]
    rep.add("## Tracker switches against the default", "",
            "Each row changes the listed switches of `robmot` (the paper's formulation: "
            + ", ".join(f"{c[len('tracker.set.'):]}={defaults.get(c[len('tracker.set.'):])}"
                        for c in cols)
            + "); Δ is the row minus the default, paired by seed. Per seed, rates are averaged "
            "and counts summed over the scenarios.", "")
    cells = {m: per_seed(rows, (SERIES,), m, flagship.how(m)) for m in metrics}
    header_ = ["Setting"] + [label(m) for m in metrics]
    body, notes = [], []
    for s in labels:
        row = [s.replace("robmot · ", "") if s != base else "default (paper)"]
        for m in metrics:
            v = cells[m].get((s,), {})
            cell = fmt(mean_ci(v.values()), m)
            if s != base:
                cell += f" (Δ {fmt_delta(paired_difference(v, cells[m].get((base,), {})), m)})"
                note = _drift_note(cells, m, s, base, s.replace("robmot · ", ""),
                                   "the default")
                if note:
                    cell += " †"
                    notes.append(note)
            row.append(cell)
        body.append(row)
    n = sorted({len(v) for m in metrics for v in cells[m].values()})
    rep.add(markdown(header_, body), "", f"n = {', '.join(map(str, n))} seeds.", "")
    if notes:
        rep.add(*dict.fromkeys(notes), "")
    words = []
    for s in labels:
        if s == base:
            continue
        eff = []
        for m in ("HOTA", "MOTA", "IDSW", "ghost_frames_reported"):
            if m not in metrics:
                continue
            d = paired_difference(cells[m].get((s,), {}), cells[m].get((base,), {}))
            w = flagship.verdict(None, d, m)
            if d.mean is not None:
                eff.append(f"{label(m)} {fmt_delta(d, m)} ({w})")
        note = "".join(f" {SWITCH_NOTES[k]}" for k in SWITCH_NOTES if k in s)
        words.append(f"- `{s.replace('robmot · ', '')}`: " + "; ".join(eff) + "." + note)
    rep.add("**What each choice is worth** (a difference counts when its 95 % interval "
            "excludes zero):", "", *words, "")
    panels = [{"ylabel": label(m), "scale": scale(m),
               "values": [mean_ci(cells[m].get((s,), {}).values()) for s in labels]}
              for m in ("HOTA", "MOTA") if m in metrics]
    short = ["default (paper)" if s == base else
             ("all of: " if s.count(",") >= 2 else "") + s.replace("robmot · ", "")
             .replace(", ", ",\n") for s in labels]
    rep.figure("switches", lambda p: bars_per_setting(
        p, short, panels, "Tracker switches, mean over the scenarios (95 % CI over seeds)",
        [rep.colours[s] for s in labels]), "tracker switches")


def _drift_note(cells: dict, m: str, key, base_key, name: str, base_name: str) -> str | None:
    """'† name vs base_name: drift at very different coverage: …' for a drift metric whose
    two sides cover very different shares of the hidden frames (sim/report/paired.py)."""
    if m not in paired.DRIFT or not cells.get(m, {}).get(key) or not cells[m].get(base_key):
        return None
    cov = cells.get(paired.COVERAGE, {})
    note = paired.coverage_note(base_name, mean_ci(cov.get(base_key, {}).values()).mean,
                                name, mean_ci(cov.get(key, {}).values()).mean)
    return None if note is None else f"† `{name}` vs {base_name}, {label(m)}: {note}."


# --------------------------------------------------------------------------------------------
def occlusion_section(rep: Report, key: str | None) -> None:
    res = rep.res
    key = key or occlusion.occlusion_key(res.params, res.varies)
    title = "## Prolonged occlusion: re-identification and drift vs occlusion length"
    if key is None or key not in res.params or not res.varies(key):
        rep.add(title, "")
        rep.skip("Drift and re-identification vs occlusion length",
                 "no swept parameter sets an occlusion length (a parameter whose key contains "
                 "`occlu`/`hidden` or ends in `.wait`, e.g. `source.actors.1.stops.0.wait` of "
                 "scenarios/occlusion_length.yaml)")
        return
    measured, notes = occlusion.measure(res, key)
    x_key, xlabel = key, f"occlusion knob `{key}`"
    rep.add(title, "")
    if measured:
        for r in res.rows:
            r[OCCLUSION_FRAMES] = measured.get((r["scenario"], r.get(key)), (None,))[0]
        x_key, xlabel = OCCLUSION_FRAMES, "occlusion length [frames] (measured)"
        body = [[s, _v(v), str(f), str(vid)] for (s, v), (f, vid) in sorted(
            measured.items(), key=lambda kv: (kv[0][0], kv[0][1]))]
        rep.add(f"The knob `{key}` sets how long a car is hidden. Measured from the sensor's "
                "evaluable mask (truth + sensor rebuilt for each setting, no tracker): the "
                "longest run of frames in which a vehicle is not evaluable between frames in "
                "which it is (dt = 0.1 s per frame).", "",
                markdown(["scenario", key, "hidden frames", "vehicle id"], body), "")
    for n in notes:
        rep.add(f"*{n}; plotted against the knob instead.*", "")
    rows = [r for r in res.rows if r.get(x_key) is not None]
    panels = []
    for m, yl in (("drift_mean_m", "mean drift while hidden [m]"),
                  ("drift_at_reappearance_m", "drift at reappearance [m]")):
        if m in res.metrics and res.has(m):
            panels.append({"ylabel": yl, "scale": 1.0,
                           "series": _ordered(rep, curves(rows, x_key, m))})
    dt_pair = {r["dt_on"] for r in rows if r["dt_on"] is not None} == {True, False}
    if panels:
        rep.add("### Drift vs occlusion length" + (" with and without D_t" if dt_pair else ""),
                "", "Drift: BEV distance between the coasting track's predicted position and "
                "the hidden car, per hidden frame with a live track (sim/metrics/testbed.py)."
                + ("" if dt_pair else " No run without D_t in this study (`robmot-no-dt` or "
                   "`tracker.set.use_dt_noise: false`): the comparison with/without D_t is "
                   "not available.") + _averaged_over(res, {key}), "")
        rep.figure("drift_vs_occlusion", lambda p: line_panels(
            p, panels, xlabel, "Drift of the coasting track (mean ± 95 % CI over seeds)",
            rep.colours), "drift vs occlusion length")
    else:
        rep.skip("Drift vs occlusion length", "the table has no drift_mean_m values")
    if "reid_rate" in res.metrics and res.has("reid_rate"):
        rep.add("### Re-identification vs occlusion length", "",
                "Re-id rate: share of occlusion episodes (≥ 10 frames without a detection, "
                "ending with a reappearance, of a vehicle reported before) after which the car "
                "is reported again under its old id.", "")
        panel = {"ylabel": label("reid_rate"), "scale": scale("reid_rate"),
                 "series": _ordered(rep, curves(rows, x_key, "reid_rate"))}
        rep.figure("reid_vs_occlusion", lambda p: line_panels(
            p, [panel], xlabel, "Re-identification after occlusion (mean ± 95 % CI)",
            rep.colours), "re-identification vs occlusion length")
        _occlusion_table(rep, rows, x_key)
    else:
        rep.skip("Re-identification vs occlusion length", "the table has no reid_rate values")


def _occlusion_table(rep: Report, rows: list[dict], x_key: str) -> None:
    res = rep.res
    metrics = [m for m in ("reid_rate", "drift_mean_m", "drift_coverage",
                           "drift_at_reappearance_m") if m in res.metrics]
    xs = res.values(x_key, rows)
    cells = {m: per_seed(rows, (SERIES, x_key), m) for m in metrics}
    body = []
    for x in xs:
        for s in rep.series:
            if not any((s, x) in cells[m] for m in metrics):
                continue
            body.append([_v(x), s] + [fmt(mean_ci(cells[m].get((s, x), {}).values()), m)
                                      for m in metrics])
    rep.add(markdown([x_key.replace("_", " "), "series"] + [label(m) for m in metrics], body),
            "")
    for other, m, what in (("robmot-no-validity", "reid_rate", "re-id rate [points]"),
                           ("oracle", "reid_rate", "re-id rate [points]"),
                           ("robmot-no-dt", "drift_mean_m", "mean drift [m]")):
        if "robmot" not in rep.series or other not in rep.series or m not in metrics:
            continue
        words, notes = [], []
        for x in xs:
            d = paired_difference(cells[m].get(("robmot", x), {}), cells[m].get((other, x), {}))
            if d.mean is not None:
                note = _drift_note(cells, m, (other, x), ("robmot", x), other, "`robmot`")
                words.append(f"{_v(x)}: {fmt_delta(d, m)} ({flagship.verdict(None, d, m)})"
                             + (" †" if note else ""))
                if note:
                    notes.append(note.replace("† ", f"† {_v(x)}: ", 1))
        rep.add(f"**`robmot` minus `{other}`, {what}, per occlusion length [frames]:** "
                + "; ".join(words) + ".", "", *notes, *([""] if notes else []))
    if "robmot" in rep.series:
        rep.add("The paper (Section 4, qualitative evaluation) shows RobMOT keeping a car "
                "through a ~50-frame occlusion by a building with a precise estimate and "
                "re-identifying it on reappearance, while CasTrack (a max-age baseline) starts "
                "a new track; it attributes the stable estimate to D_t. It gives no rate over "
                "occlusion lengths, so the comparison is qualitative: does `robmot` re-identify "
                "after ~50 frames where the baseline does not, and does D_t keep the drift "
                "small?", "")


# --------------------------------------------------------------------------------------------
def summary(rep: Report) -> None:
    res = rep.res
    metrics = [m for m in SUMMARY_METRICS if m in res.metrics and res.has(m)]
    if not metrics:
        rep.skip("Per-tracker summary", "the table has none of the summary metrics")
        return
    rep.add("## Per-tracker summary", "",
            "Mean per run over everything in the study (counts are per run)." , "")
    header_ = ["series", "runs"] + [label(m) for m in metrics]
    body = []
    for s in rep.series:
        rows = res.where(**{SERIES: s})
        body.append([s, str(len(rows))] + [
            fmt(group_intervals(rows, (SERIES,), m).get((s,)), m) for m in metrics])
    rep.add(markdown(header_, body), "")
    notes = unavailable_notes(res)
    if notes:
        rep.add("Not available (n/a), and why — the tracker did not give the Tracks fields "
                "these metrics are computed from (docs/trackers.md):",
                "", *notes, "")


def unavailable_notes(res) -> list[str]:
    """One line per tracker with metrics it gave no fields for: the metrics, grouped by
    reason (metrics.json's `unavailable`, carried by the results table)."""
    out = []
    for tracker, why in sorted(res.unavailable.items()):
        by_reason: dict[str, list[str]] = {}
        for m, reason in why.items():
            if "@" not in m:
                by_reason.setdefault(reason, []).append(m)
        parts = [f"{', '.join(label(m) for m in ms)}: {reason}" for reason, ms in
                 by_reason.items()]
        if parts:
            out.append(f"- `{tracker}`: " + "; ".join(parts))
    return out


def paired_trackers(rep: Report) -> None:
    """Every tracker against the reference (the first of the study's `trackers:`), paired by
    (scenario, parameters, seed); see sim/report/paired.py."""
    res = rep.res
    title = "Paired differences between trackers"
    trackers = res.values("tracker")
    rep.add(f"## {title}", "")
    if len(trackers) < 2:
        rep.skip(title, f"the study has one tracker (`{trackers[0]}`)"
                 + ("; its switches are compared in \"Tracker switches against the default\""
                    if switch_columns(res) and any(res.varies(c) for c in switch_columns(res))
                    else ""))
        return
    metrics = [m for m in paired.METRICS if m in res.metrics and res.has(m)]
    if not metrics:
        rep.skip(title, "the table has none of " + ", ".join(paired.METRICS))
        return
    ref = paired.reference_tracker(res)
    rest = paired.others(res, ref)
    listed = isinstance(res.study_spec.get("trackers"), list)
    rep.add(f"Reference: `{ref}`" + (" (the first tracker of the study's `trackers:`)" if listed
                                     else " (the tracker of the table's first run)")
            + "; each row is that tracker minus the reference, run by run: paired by "
            "(scenario, parameters, seed), so both saw the same truth and detections. Per seed "
            "the paired differences are averaged (counts per run), then mean ± 95 % Student-t "
            "interval over the seeds; % metrics in points. n/a: the metric is not available "
            "for one of the two (nothing compared). A difference counts when its interval "
            "excludes zero.", "")
    header_ = [f"tracker − {ref}", "paired runs", "seeds"] + [label(m) for m in metrics]
    body, notes, seed_rows = [], [], []
    has_cov = paired.COVERAGE in res.metrics
    if not has_cov and any(m in paired.DRIFT for m in metrics):
        notes.append("The table has no drift_coverage column: whether two drifts average over "
                     "comparable shares of the hidden frames cannot be checked.")
    for t in rest:
        comps = {m: paired.compare(res, ref, t, m) for m in metrics}
        n_runs = max(c.n_runs for c in comps.values())
        n_seeds = max(c.diff.n for c in comps.values())
        row = [t, str(n_runs), str(n_seeds)]
        for m in metrics:
            c = comps[m]
            cell = fmt_delta(c.diff, m)
            note = (c.coverage_note() if c.diff.mean is not None and has_cov else None)
            if note is not None:
                cell += " †"
                notes.append(f"† `{t}` − `{ref}`, {label(m)}: {note}.")
            row.append(cell)
        body.append(row)
        head = comps[metrics[0]]
        seed_rows.append((t, head.per_seed))
        for who, other in ((t, ref), (ref, t)):
            k = paired.duplicated(res, who, other)
            if k:
                notes.append(f"`{who}` has several runs per (scenario, parameters, seed) of "
                             f"`{other}` at {k} keys (parameters only it has): averaged there.")
    rep.add(markdown(header_, body), "")
    if notes:
        rep.add(*dict.fromkeys(notes), "")
    if res.varies("scenario"):
        rows_, notes_ = [], []
        for scen in res.values("scenario"):
            for t in rest:
                comps = {m: paired.compare(res, ref, t, m, scen) for m in metrics}
                if not any(c.n_runs for c in comps.values()):
                    continue
                row = [scen, t, str(max(c.diff.n for c in comps.values()))]
                for m in metrics:
                    c = comps[m]
                    note = c.coverage_note() if c.diff.mean is not None and has_cov else None
                    row.append(fmt_delta(c.diff, m) + (" †" if note else ""))
                    if note:
                        notes_.append(f"† {scen}, `{t}` − `{ref}`, {label(m)}: {note}.")
                rows_.append(row)
        rep.add("Per scenario:", "", markdown(["scenario", f"tracker − {ref}", "seeds"]
                                              + [label(m) for m in metrics], rows_), "")
        if notes_:
            rep.add(*dict.fromkeys(notes_), "")
    seeds = sorted({s for _, d in seed_rows for s in d})
    m0 = metrics[0]
    if seeds:
        rep.add(f"Per seed, {label(m0)} (mean paired difference of the seed's runs):", "",
                markdown([f"tracker − {ref}"] + [f"seed {s}" for s in seeds],
                         [[t] + [fmt_delta(Interval(d[s], None, 1), m0) if s in d else "n/a"
                                 for s in seeds] for t, d in seed_rows]), "")


def per_scenario(rep: Report) -> None:
    res = rep.res
    metrics = [m for m in ("HOTA", "MOTA", "IDSW") if m in res.metrics and res.has(m)]
    if not res.varies("scenario") or not metrics:
        return
    rep.add("### Per scenario", "")
    header_ = ["scenario", "series"] + [label(m) for m in metrics]
    body = []
    for scen in res.values("scenario"):
        rows = res.where(scenario=scen)
        ivs = {m: group_intervals(rows, (SERIES,), m) for m in metrics}
        for s in rep.series:
            if any((s,) in ivs[m] for m in metrics):
                body.append([scen, s] + [fmt(ivs[m].get((s,)), m) for m in metrics])
    rep.add(markdown(header_, body), "")


def _sweep(rep: Report, key: str, title: str, metrics: list[tuple[str, str]], xlabel: str,
           need: str, fig: str, figtitle: str, extra: str = "") -> None:
    res = rep.res
    rep.add(f"## {title}", "")
    if key not in res.params or not res.varies(key) or not _numeric(res, key):
        rep.skip(title, f"needs `{key}` swept over at least two numeric values ({need})")
        return
    present = [(m, yl) for m, yl in metrics if m in res.metrics and res.has(m)]
    if not present:
        rep.skip(title, f"the table has none of {', '.join(m for m, _ in metrics)}")
        return
    panels = [{"ylabel": yl, "scale": scale(m), "series": _ordered(rep, curves(
        res.rows, key, m, "mean"))} for m, yl in present]
    rep.add(extra + _averaged_over(res, {key}), "")
    rep.figure(fig, lambda p: line_panels(p, panels, xlabel, figtitle, rep.colours),
               title)
    body = []
    for x in res.values(key):
        rows = res.where(**{key: x})
        ivs = {m: group_intervals(rows, (SERIES,), m) for m, _ in present}
        for s in rep.series:
            if any((s,) in ivs[m] for m, _ in present):
                body.append([_v(x), s] + [fmt(ivs[m].get((s,)), m, show_n=True)
                                          for m, _ in present])
    rep.add(markdown([f"`{key}`", "series"] + [label(m) for m, _ in present], body), "")


def sigma(rep: Report) -> None:
    _sweep(
        rep,
        "noise.sigma_scale",
        "HOTA and MOTA vs noise σ",
        [("HOTA", "HOTA [%]"), ("MOTA", "MOTA [%]")],
        "box jitter σ scale [× detector's D_t σ]",
        "e.g. grid: {noise.sigma_scale: [0.5, 1, 2]}",
        "sigma",
        "Tracking accuracy vs localisation noise (mean ± 95 % CI)",
        "σ scale multiplies the detector profile's localisation noise σx, σy "
        "(variance by its square); the tracker's D_t stays at the preset's value.",
    )


def ghost_rate(rep: Report) -> None:
    res = rep.res
    pair = {r["validity_on"] for r in res.rows if r["validity_on"] is not None} == {True, False}
    _sweep(rep, "noise.ghost_birth_rate", "MOTA and ghosts confirmed vs ghost rate",
           [("MOTA", "MOTA [%]"), ("ghost_tracks_confirmed", "ghost tracks confirmed per run")],
           "ghost birth rate [new ghost sequences / frame]",
           "e.g. grid: {noise.ghost_birth_rate: [0, 0.5, 1, 2]}", "ghost_rate",
           "Ghost tracks vs ghost rate (mean ± 95 % CI)",
           "" if pair else "No run without the validity mechanism in this study "
           "(`robmot-no-validity`): the comparison with/without validity is not available.")


def range_bins(rep: Report) -> None:
    res = rep.res
    bins = [b for b in res.bins if f"MOTA@{b}" in res.metrics and res.has(f"MOTA@{b}")]
    rep.add("## MOTA per range bin (as the paper's Waymo table)", "")
    if not bins:
        rep.skip("MOTA per range bin", "the table has no MOTA@<bin> columns with values")
        return
    mm = [b for b in bins if f"IDSW@{b}" in res.metrics]
    rep.add("Range: the truth vehicle's (or an unmatched track's) distance from the ego "
            "[m]; IDSW in brackets (the Waymo table's mismatches)." + _averaged_over(res, set()),
            "")
    header_ = ["series"] + [f"MOTA {b} m [%]" for b in bins]
    body, series_ivs = [], {}
    for s in rep.series:
        rows = res.where(**{SERIES: s})
        ivs = [group_intervals(rows, (SERIES,), f"MOTA@{b}").get((s,), Interval(None, None, 0))
               for b in bins]
        series_ivs[s] = ivs
        cells = []
        for b, iv in zip(bins, ivs, strict=False):
            c = fmt(iv, "MOTA")
            if b in mm:
                c += f" [{fmt(group_intervals(rows, (SERIES,), f'IDSW@{b}').get((s,)), 'IDSW')}]"
            cells.append(c)
        body.append([s] + cells)
    rep.add(markdown(header_, body), "")
    panel = {"ylabel": label("MOTA"), "scale": scale("MOTA"), "series": series_ivs}
    rep.figure("mota_by_range", lambda p: grouped_bars(
        p, [f"{b} m" for b in bins], [panel], "MOTA per range bin (mean ± 95 % CI)",
        rep.colours, xlabel="range from the ego"), "MOTA per range bin")
