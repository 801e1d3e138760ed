"""Old home of the KITTI evaluation and the reproduction reports, kept so their names stay
importable: the evaluation, rows, splits and the paper's tables are in ``sim.kitti``, the reports
in ``sim.experiments``, the profile fitting in ``sim.fit``."""
