"""The profile fit's older home: its names are re-exported from sim/fit, where each fitter has
a file of its own (sim/fit/profile.py describes the whole fit; `robmot fit-profile` runs it).
"""
from __future__ import annotations

from sim.fit.detection import RANGE_EDGES, VISIBLE_EDGES, bvn_cdf, fit_detection
from sim.fit.duplicates import fit_duplicates
from sim.fit.false_boxes import (
    BEARING_BINS,
    GHOST_LENGTH_BANDS,
    GHOST_LENGTH_BINS,
    GHOST_SCORE_BANDS,
    PLACE_EDGES,
    fit_false_boxes,
    head_start_runs,
    link_runs,
)
from sim.fit.head_start import (
    HEAD_START_DC_FRAMES,
    HEAD_START_EDGES,
    HEAD_START_MIN,
    fit_head_start,
    head_start_dontcare,
    head_start_of,
)
from sim.fit.localisation import (
    CHANNEL_GROUPS,
    ERROR_LEVEL_EDGES,
    ERROR_SCALE_BOUNDS,
    ERROR_SCALE_MIN,
    ERROR_SCALE_RANGE_EDGES,
    ERROR_VISIBLE_EDGES,
    MIN_ERROR_CLASS,
    fit_localisation,
)
from sim.fit.observations import (
    DONTCARE,
    DUPLICATE,
    FALSE,
    OTHER,
    TRUE,
    VEHICLE_TYPES,
    Observations,
    collect,
)
from sim.fit.observations import sequence_file as _file_of
from sim.fit.persistence import LAGS, fit_persistence
from sim.fit.persistence import consecutive as _consecutive
from sim.fit.profile import derive_virconv, fit_profile
from sim.fit.scores import MIN_CELL, SCORE_RANGE_EDGES, SCORE_VISIBLE_EDGES, fit_scores
from sim.fit.tables import LEV as _LEV
from sim.fit.tables import normal_scores_in as _normal_scores
from sim.fit.tables import quantile_table as _quantile_table
from sim.fit.volatility import VOL_DRAWS, VOL_LAGS, fit_volatility

__all__ = [
    "BEARING_BINS", "CHANNEL_GROUPS", "DONTCARE", "DUPLICATE", "ERROR_LEVEL_EDGES",
    "ERROR_SCALE_BOUNDS", "ERROR_SCALE_MIN", "ERROR_SCALE_RANGE_EDGES", "ERROR_VISIBLE_EDGES",
    "FALSE", "GHOST_LENGTH_BANDS", "GHOST_LENGTH_BINS", "GHOST_SCORE_BANDS",
    "HEAD_START_DC_FRAMES", "HEAD_START_EDGES", "HEAD_START_MIN", "LAGS", "MIN_CELL",
    "MIN_ERROR_CLASS", "OTHER", "Observations", "PLACE_EDGES", "RANGE_EDGES",
    "SCORE_RANGE_EDGES", "SCORE_VISIBLE_EDGES", "TRUE", "VEHICLE_TYPES", "VISIBLE_EDGES",
    "VOL_DRAWS", "VOL_LAGS", "_LEV", "_consecutive", "_file_of", "_normal_scores",
    "_quantile_table", "bvn_cdf", "collect", "derive_virconv", "fit_detection",
    "fit_duplicates", "fit_false_boxes", "fit_head_start", "fit_localisation",
    "fit_persistence", "fit_profile", "fit_scores", "fit_volatility", "head_start_dontcare",
    "head_start_of", "head_start_runs", "link_runs"]
