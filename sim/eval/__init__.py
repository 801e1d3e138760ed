"""Old home of the KITTI evaluation and the reproduction reports, kept so their names stay
importable: the evaluation, rows, splits and the paper's tables are in ``sim.kitti``, the reports
in ``sim.experiments``, the profile fitting in ``sim.fit``. An old module that is one new module
(``sim.eval.kitti``, ``rows``, ``peers``, ``range_dt``, ``sim_to_real``, ...) is an entry of
sim/_moved.py; the files left here gather names from several new modules (``reproduce``,
``fit_profile``, ``assa_gap``) or keep an older signature (``report_sim_to_real``)."""
