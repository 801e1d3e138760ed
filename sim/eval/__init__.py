"""Scoring tracker output on real KITTI labels: the official KITTI tracking evaluation through
TrackEval's Kitti2DBox (``sim.eval.kitti``), the testbed's own measures on labelled real data,
and row-by-row comparison with reference tracker outputs."""
