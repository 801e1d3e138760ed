"""The RobMOT paper's KITTI validation tables, as published, to put beside measured numbers.

Values are percentages (HOTA, MOTA) and counts (IDSW, MT) exactly as printed in the paper
(``robmot-paper.tex``); detectors by this project's preset names.
"""
from __future__ import annotations

# Table ref_analysis: with (Y) and without (N) the noise term D_t, KITTI validation
REF_ANALYSIS: dict[str, dict[str, dict[str, float]]] = {
    "HOTA": {"virconv": {"Y": 85.1, "N": 82.7}, "casa": {"Y": 82.2, "N": 79.0},
             "pointrcnn": {"Y": 76.7, "N": 73.2}, "pvrcnn": {"Y": 78.6, "N": 73.8},
             "second": {"Y": 77.2, "N": 73.8}},
    "MOTA": {"virconv": {"Y": 91.4, "N": 91.0}, "casa": {"Y": 90.3, "N": 89.4},
             "pointrcnn": {"Y": 86.0, "N": 84.8}, "pvrcnn": {"Y": 86.8, "N": 85.5},
             "second": {"Y": 85.3, "N": 83.9}},
    "IDSW": {"virconv": {"Y": 1, "N": 2}, "casa": {"Y": 0, "N": 5},
             "pointrcnn": {"Y": 3, "N": 10}, "pvrcnn": {"Y": 1, "N": 14},
             "second": {"Y": 5, "N": 10}},
    "MT": {"virconv": {"Y": 159, "N": 159}, "casa": {"Y": 162, "N": 160},
           "pointrcnn": {"Y": 152, "N": 146}, "pvrcnn": {"Y": 153, "N": 151},
           "second": {"Y": 155, "N": 151}},
}

# Table w_wo_track_val: with (Y) and without (N) the trajectory validity mechanism
W_WO_TRACK_VAL: dict[str, dict[str, dict[str, float]]] = {
    "HOTA": {"pointrcnn": {"N": 69.37, "Y": 78.0}, "pvrcnn": {"N": 74.58, "Y": 79.92},
             "second": {"N": 69.80, "Y": 78.73}, "casa": {"N": 81.72, "Y": 83.61},
             "virconv": {"N": 85.87, "Y": 86.31}},
    "MOTA": {"pointrcnn": {"N": 58.54, "Y": 86.55}, "pvrcnn": {"N": 71.02, "Y": 86.93},
             "second": {"N": 56.26, "Y": 85.73}, "casa": {"N": 86.13, "Y": 90.58},
             "virconv": {"N": 90.88, "Y": 91.53}},
    "IDSW": {"pointrcnn": {"N": 16, "Y": 3}, "pvrcnn": {"N": 35, "Y": 1},
             "second": {"N": 30, "Y": 7}, "casa": {"N": 10, "Y": 0},
             "virconv": {"N": 10, "Y": 1}},
}

# Appendix table thresholds: D_t = diag(sigma_x^2, sigma_y^2) [m^2] per detector
APPENDIX_DT: dict[str, tuple[float, float]] = {
    "virconv": (0.017221, 0.005901), "casa": (0.034966, 0.019720),
    "pointrcnn": (0.030874, 0.009379), "pvrcnn": (0.036383, 0.013067),
    "second": (0.039156, 0.014357),
}
