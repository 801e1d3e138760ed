"""`robmot tune`: fit a tracker's thresholds to a detector with a real optimiser.

One search, in four parts (one module each):

- ``space``     which TrackerConfig fields are thresholds, their ranges (drawn from the
                detector's own score distribution where the field is in score units), and the
                map between the optimiser's parameters and config values (α_conf ≤ α_nconf by
                construction);
- ``objective`` what one trial costs: track the tuning split and score it with
                ``robmot eval`` (real labels), or run a small study of simulated scenarios with
                a detector profile (no labels needed); one objective object per worker process;
- ``workers``   where trials run: in this process, a local process pool, or Ray actors;
- ``search``    Optuna's TPE, seeded, its study stored in an SQLite file beside the preset
                file so an interrupted search resumes; trials asked in batches of one per
                worker, so the same seed and worker count give the same trials.

``sim.experiments.online_tuning`` is the experiment of reports/online_tuning (four detectors,
online output, tuned on train-minus-val, reported on val; ``sim.tune.online`` and
``sim.tune.report`` re-export it). Optuna is imported only by ``search``.
"""
