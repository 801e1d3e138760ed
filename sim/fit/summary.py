"""A fitted profile in a few lines: what `robmot fit-profile` prints after a fit."""
from __future__ import annotations

import numpy as np

from sim.sensor.tables import LEVELS, quantile


def summary(prof, seconds: float, out) -> str:
    d, ts, loc, fb = prof.detection, prof.true_scores, prof.localisation, prof.false_boxes
    near, far = (quantile(ts.quantiles[i][-1], [0.1, 0.5, 0.9]) for i in (1, 5))
    return "\n".join([
        f"fitted '{prof.name}' on {prof.source['frames']} frames "
        f"({len(prof.source['sequences'])} sequences, split {prof.source['split']}) in "
        f"{seconds:.1f} s -> {out}",
        f"  true positives {ts.pairs}; scores q10/50/90 of visible cars at 10-20 m "
        f"{near[0]:.2f} / {near[1]:.2f} / {near[2]:.2f}, at 50-60 m {far[0]:.2f} / {far[1]:.2f} "
        f"/ {far[2]:.2f}; persistence {_pers(ts.persistence)}",
        f"  detection: crop |x| < {d.crop_x_m:.1f} m (scale {d.crop_scale_m:.2f} m), "
        f"|y| < {d.crop_y_m:.0f} m; van {d.kinds['van']:.2f}, truck {d.kinds['truck']:.2f}, "
        f"tram {d.kinds['bus']:.2f}; persistence {_pers(d.persistence)}",
        f"  D_t {loc.dt_var_x:.4f} / {loc.dt_var_y:.4f} m² (x / y; a + b r²: "
        f"{loc.var_x_m2:.4f} + {loc.var_x_r2:.2e} r², {loc.var_y_m2:.4f} + {loc.var_y_r2:.2e} r²)",
        f"  error scale {loc.error_scale:.3f}" + (
            " (by range of the label box: " + ", ".join(
                f"{lo:g}+ m {s:.2f}" for lo, s in zip(
                    loc.error_scale_range_edges_m, loc.error_scale_by_range, strict=False))
            + ")"
            if loc.error_scale_by_range else ""),
        f"  false boxes a frame: clutter {fb.clutter_per_frame:.2f}, ghost runs born "
        f"{fb.ghost_births_per_frame:.2f} (longest class: mean length "
        f"{_mean_length(fb.ghost_classes[-1]):.0f} frames), in DontCare "
        f"{fb.dontcare_per_frame:.2f}; duplicates {prof.duplicates.prob:.3f} per detection"]
        + ([_head(prof.head_start)] if prof.head_start is not None else []))


def _head(hs) -> str:
    n, k = sum(hs.n), sum(hs.n_heads)
    bins = ", ".join(f"{lo:g}+ m {s:.2f}"
                     for lo, s in zip(hs.range_edges_m, hs.share, strict=False))
    med = ", ".join(f"{float(np.interp(0.5, LEVELS, t)):g}" for t in hs.lengths)
    return (f"  head start: {k} of {n} Car label tracks ({k / max(n, 1):.2f}; by range of the "
            f"label's first box {bins}), median length by bin {med} frames, cap "
            f"{hs.max_frames}; covered by DontCare {hs.dontcare_share:.2f}")


def _pers(p) -> str:
    return f"corr {p.acf(1):.2f} / {p.acf(10):.2f} at 1 / 10 frames"


def _mean_length(c) -> float:
    lengths = np.arange(2, 2 + len(c.lengths), dtype=float)
    lengths[-1] = c.tail_mean
    return float(np.dot(c.lengths, lengths))
