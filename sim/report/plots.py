"""The report's PNG figures (matplotlib, Agg backend, imported inside each function so that
importing sim.report never loads matplotlib).

Every series (tracker, or tracker with a switch) keeps one colour across all figures of a
report: the testbed's named trackers have fixed colours, other series take the next colour of
a fixed palette in the order `assign_colours` first sees them.
"""
from __future__ import annotations

from pathlib import Path

from sim.report.stats import Interval

FIXED = {"robmot": "#1f77b4", "robmot-no-dt": "#ff7f0e", "robmot-no-validity": "#2ca02c",
         "robmot-code": "#d62728", "oracle": "#111111"}
PALETTE = ("#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#7f7f7f", "#aec7e8",
           "#ffbb78", "#98df8a", "#ff9896")
PAPER_COLOUR = "#555555"
DPI = 110


def assign_colours(labels) -> dict[str, str]:
    """label -> colour: fixed for the named trackers, the palette in order for the rest."""
    out, i = {}, 0
    for label in labels:
        if label in out:
            continue
        if label in FIXED:
            out[label] = FIXED[label]
        else:
            out[label] = PALETTE[i % len(PALETTE)]
            i += 1
    return out


def _pyplot():
    import matplotlib  # optional: matplotlib (the testbed extra)

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt  # optional: matplotlib (the testbed extra)

    return plt


def _yerr(ivs: list[Interval]):
    return [iv.half if iv.half is not None else 0.0 for iv in ivs]


def line_panels(path: Path, panels: list[dict], xlabel: str, title: str,
                colours: dict[str, str], xlog: bool = False) -> Path:
    """One subplot per panel: panel = {"ylabel": str, "scale": float,
    "series": {label: [(x, Interval), ...]}}; lines with 95 % error bars."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 3.9), squeeze=False)
    offsets = _offsets([p["series"] for p in panels])
    for ax, panel in zip(axes[0], panels, strict=False):
        scale = panel.get("scale", 1.0)
        for label, pts in panel["series"].items():
            pts = [(x, iv) for x, iv in pts if iv.mean is not None]
            if not pts:
                continue
            xs = [x + offsets.get(label, 0.0) * _span(panels) for x, _ in pts]
            ys = [iv.mean * scale for _, iv in pts]
            err = [e * scale for e in _yerr([iv for _, iv in pts])]
            ax.errorbar(xs, ys, yerr=err, marker="o", ms=4, capsize=3, lw=1.6,
                        color=colours.get(label), label=label)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(panel["ylabel"])
        if xlog:
            ax.set_xscale("log")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    return _save(fig, path, title)


def _save(fig, path: Path, title: str) -> Path:
    """Title, lay out, write the PNG and free the figure."""
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    _pyplot().close(fig)
    return path


def _span(panels) -> float:
    xs = [x for p in panels for pts in p["series"].values() for x, _ in pts]
    return (max(xs) - min(xs)) if xs else 0.0


def _offsets(series_maps) -> dict[str, float]:
    """Small horizontal offsets (fraction of the x span) so error bars of series do not hide
    each other."""
    labels = list(dict.fromkeys(lab for m in series_maps for lab in m))
    k = len(labels)
    return {lab: (i - (k - 1) / 2) * 0.008 for i, lab in enumerate(labels)}


def grouped_bars(path: Path, categories: list[str], panels: list[dict], title: str,
                 colours: dict[str, str], xlabel: str = "") -> Path:
    """Grouped bars with 95 % error bars: panel = {"ylabel", "scale", "series": {label:
    [Interval per category]}, "paper": {label: [value or None per category]} (optional,
    drawn as hollow diamonds)}."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(panels), figsize=(max(5.2, 1.1 * len(categories) + 2.5)
                                                      * len(panels), 3.9), squeeze=False)
    for ax, panel in zip(axes[0], panels, strict=False):
        scale = panel.get("scale", 1.0)
        labels = list(panel["series"])
        width = 0.8 / max(1, len(labels))
        for i, label in enumerate(labels):
            ivs = panel["series"][label]
            xs = [c + (i - (len(labels) - 1) / 2) * width for c in range(len(categories))]
            ys = [(iv.mean * scale) if iv.mean is not None else 0.0 for iv in ivs]
            err = [e * scale for e in _yerr(ivs)]
            ax.bar(xs, ys, width * 0.92, yerr=err, capsize=3, color=colours.get(label),
                   label=label, alpha=0.9)
            paper = (panel.get("paper") or {}).get(label)
            if paper:
                px = [x for x, p in zip(xs, paper, strict=False) if p is not None]
                py = [p for p in paper if p is not None]
                ax.scatter(px, py, marker="D", s=28, facecolors="none",
                           edgecolors=PAPER_COLOUR, linewidths=1.3, zorder=5,
                           label=f"paper ({label})")
        ax.set_xticks(range(len(categories)))
        ax.set_xticklabels(categories, fontsize=9)
        ax.set_ylabel(panel["ylabel"])
        if xlabel:
            ax.set_xlabel(xlabel)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    return _save(fig, path, title)


def bars_per_setting(path: Path, settings: list[str], panels: list[dict], title: str,
                     colours: list[str]) -> Path:
    """One bar per setting (x tick labels, no legend), 95 % error bars: panel = {"ylabel",
    "scale", "values": [Interval per setting]}."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(panels), figsize=(max(5.0, 0.9 * len(settings) + 2.0)
                                                      * len(panels), 4.6), squeeze=False)
    for ax, panel in zip(axes[0], panels, strict=False):
        scale = panel.get("scale", 1.0)
        ivs = panel["values"]
        ys = [(iv.mean * scale) if iv.mean is not None else 0.0 for iv in ivs]
        ax.bar(range(len(settings)), ys, 0.7, yerr=[e * scale for e in _yerr(ivs)], capsize=3,
               color=colours, alpha=0.9)
        ax.set_xticks(range(len(settings)))
        ax.set_xticklabels(settings, rotation=30, ha="right", fontsize=8)
        ax.set_ylabel(panel["ylabel"])
        ax.set_xlabel("tracker setting")
        ax.grid(True, axis="y", alpha=0.3)
    return _save(fig, path, title)
