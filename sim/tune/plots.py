"""Figures of a search (matplotlib, Agg, imported inside the functions).

``search_figure``: the objective against each searched field (one dot per trial; the start
configuration and the best one marked), then against the confirmation latency and against the
false-positive axis (real data: FP boxes of the evaluation, the counterpart of ghost frames,
which real data cannot attribute; simulated data: ghost frames reported).
``tradeoff_figure``: HOTA against latency and against FP, several searches in one figure.
"""
from __future__ import annotations

from pathlib import Path

DPI = 110
COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")


def _pyplot():
    import matplotlib  # optional: matplotlib (the testbed extra)

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt  # optional: matplotlib (the testbed extra)

    return plt


def _panel(ax, trials, x_of, xlabel, objective, colour="#1f77b4", log=False, label=None):
    pts = [(x_of(t), t.value) for t in trials if x_of(t) is not None]
    if not pts:
        ax.set_visible(False)
        return
    xs, ys = zip(*pts, strict=False)
    ax.scatter(xs, ys, s=9, alpha=0.45, color=colour, linewidths=0, label=label)
    best = max(trials, key=lambda t: (t.value, -t.number))
    start = next((t for t in trials if t.start), None)
    for t, marker, name in ((start, "s", "start"), (best, "*", "best")):
        if t is not None and x_of(t) is not None:
            ax.scatter([x_of(t)], [t.value], s=70 if marker == "*" else 36,
                       marker=marker,
                       color=colour, edgecolors="black", linewidths=0.7, zorder=3,
                       label=name if label is None else None)
    if log:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"{objective} [%]")
    ax.grid(alpha=0.3)


def search_figure(path, trials, space, objective: str, fp_label: str, title: str) -> Path:
    """One panel per field, then latency and FP; floors the y axis at the start's value − 15
    so that hopeless trials do not squash the interesting part."""
    plt = _pyplot()
    n = len(space.fields) + 2
    cols = min(4, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 3.0 * rows), squeeze=False)
    flat = list(axes.ravel())
    for ax, name in zip(flat, space.fields, strict=False):
        r = space.ranges[name]
        _panel(ax, trials, lambda t, n=name: t.values[n], name, objective, log=r.log)
        pad = 0 if r.log else 0.03 * (r.high - r.low)
        ax.set_xlim(r.low - pad, r.high + pad)      # the searched range, not the trials'
    _panel(flat[n - 2], trials, lambda t: t.record.get("latency"),
           "confirmation latency [frames]", objective)
    _panel(flat[n - 1], trials, lambda t: t.record.get("fp"), fp_label, objective)
    flat[0].legend(fontsize=7, loc="lower right")
    _ylim(flat[:n], trials)
    for ax in flat[n:]:
        ax.set_visible(False)
    return _save(fig, plt, path, title)


def tradeoff_figure(path, groups: dict, objective: str, fp_label: str, title: str,
                    refs: dict | None = None, ref_label: str = "") -> Path:
    """groups: label -> trials; HOTA against latency (left) and against FP (right), zoomed on
    the best trials (down to 8 points below the lowest group's best). refs: label ->
    (latency, fp, value in percent) of a reference run, drawn as a cross in the group's colour."""
    import numpy as np  # start-up: loads numpy

    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10.5, 3.9), squeeze=False)
    lo = min(max(t.value for t in ts) for ts in groups.values()) - 8.0   # percent
    for i, (label, trials) in enumerate(groups.items()):
        c = COLOURS[i % len(COLOURS)]
        _panel(axes[0][0], trials, lambda t: t.record.get("latency"),
               "confirmation latency [frames]", objective, c, label=label)
        _panel(axes[0][1], trials, lambda t: t.record.get("fp"), fp_label, objective, c,
               label=label)
        if refs and label in refs:
            lat, fp, v = refs[label]
            for ax, x in ((axes[0][0], lat), (axes[0][1], fp)):
                ax.scatter([x], [v], marker="X", s=70, color=c, edgecolors="black",
                           linewidths=0.7, zorder=4,
                           label=ref_label if (i == 0 and ax is axes[0][0]) else None)
    kept = [t for ts in groups.values() for t in ts if t.value >= lo]
    for ax, key in ((axes[0][0], "latency"), (axes[0][1], "fp")):
        xs = [t.record[key] for t in kept if t.record.get(key) is not None]
        if xs:
            ax.set_xlim(0, 1.05 * float(np.max(xs)))
        ax.set_ylim(lo, max(t.value for t in kept) + 0.8)
    axes[0][0].legend(fontsize=8, loc="lower right")
    return _save(fig, plt, path, title)


def _ylim(axes, trials) -> None:
    vals = [t.value for t in trials]
    starts = [t.value for t in trials if t.start]
    lo = max(min(vals), min(starts or vals) - 15)
    hi = max(vals)
    for ax in axes:
        ax.set_ylim(lo - 0.5, hi + 0.5 + 0.03 * (hi - lo))


FIGURE_WRITER = "robmot tune"      # in the PNG's text (sim.io.files.png_writer)


def _save(fig, plt, path, title: str) -> Path:
    # imported here, not at the top: start-up (loads numpy)
    from sim.io.files import WRITER_KEY, atomic_file

    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = Path(path)
    with atomic_file(path, "wb") as fh:
        fig.savefig(fh, dpi=DPI, format="png", metadata={WRITER_KEY: FIGURE_WRITER})
    plt.close(fig)
    return path
