"""The AssA-gap diagnostic's older home: sim/experiments/assa_gap.py (the life of a track it
reads is sim/fit/life.py); its names are re-exported here, and

    python -m sim.eval.assa_gap ...

runs it as `python -m sim.experiments.assa_gap ...` does."""
from __future__ import annotations

from sim.experiments.assa_gap import (
    ALPHAS,
    COUPLING_FIELDS,
    COUPLING_GRIDS,
    IOU_LEVELS,
    LAGS,
    MISS_RUN_BINS,
    OUTCOMES,
    PROXY_ALPHAS,
    REPORT_RANGE_BINS,
    ROWS,
    SCORE_RANGE_EDGES,
    assa_proxy,
    compare,
    fit_score_coupling,
    head_start_counterfactual,
    hota_scores,
    lag_corr,
    main,
    mean_tree,
    near_miss,
    normal_scores,
    pooled_iou,
    run,
    score_near_miss,
    slow_only,
    summarise,
    swapped_iou,
    table,
    with_coupling,
    with_head_start,
    write_report,
)
from sim.fit.life import (
    REBIRTH_CAUSES,
    Life,
    box_iou,
    head_starts,
    life,
    tracker_config,
    tracks_of,
)
from sim.fit.life import tracks_of as _tracks_of

__all__ = ["ALPHAS", "COUPLING_FIELDS", "COUPLING_GRIDS", "IOU_LEVELS", "LAGS", "MISS_RUN_BINS",
           "OUTCOMES", "PROXY_ALPHAS", "REPORT_RANGE_BINS", "ROWS", "SCORE_RANGE_EDGES",
           "assa_proxy", "compare", "fit_score_coupling", "head_start_counterfactual",
           "hota_scores", "lag_corr", "main", "mean_tree", "near_miss", "normal_scores",
           "pooled_iou", "run", "score_near_miss", "slow_only", "summarise", "swapped_iou",
           "table", "with_coupling", "with_head_start", "write_report", "REBIRTH_CAUSES", "Life",
           "box_iou", "head_starts", "life", "tracker_config", "tracks_of", "_tracks_of"]


if __name__ == "__main__":
    raise SystemExit(main())
