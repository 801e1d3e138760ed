"""Fitting detectors to real data: matching, D_t, the life of a track, the profile's fitters.

match        boxes matched to the truth frame by frame (`robmot calibrate`, `robmot fit-profile`)
dt           D_t: the paper's variances, and by range a + b r² (`robmot calibrate`)
observations label boxes and detections matched and classed (true, other, duplicate, ...)
life         what the RobMOT tracker made of each label box (the head start, the diagnostics)
tables       quantile tables and normal scores; persistence: AR(1) mixtures along tracks
detection, scores, localisation, volatility, false_boxes, duplicates, head_start
             one fitter per section of a profile (sim/sensor/fitted.py describes the fields)
profile      fit_profile: the whole fit (`robmot fit-profile`), derive_virconv
"""
