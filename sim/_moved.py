"""Older module names of the testbed, kept importable: each is the moved module itself (the
same object, so `sim.errors.UserError is sim.base.errors.UserError`). One table instead of a
stub file per old name, so the old names draw no import arrows across the house; installed by
sim/__init__.py, consulted only after every real module (a file at an old name wins).
`python -m OLD.NAME` runs the moved module, as `python -m NEW.NAME` does."""
from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
from types import ModuleType

MOVED = {
    "sim.errors": "sim.base.errors",
    "sim.fields": "sim.base.fields",
    "sim.frames": "sim.base.frames",
    "sim.geometry": "sim.base.geometry",
    "sim.pool": "sim.base.pool",
    "sim.runner": "sim.run.runner",
    "sim.scenario": "sim.run.scenario",
    "sim.sources": "sim.run.sources",
    "sim.replay": "sim.run.replay",
    "sim.io.run_folder": "sim.run.folder",
    "sim.io.preset_file": "sim.trackers.preset_file",
    "sim.kitti.calibrate": "sim.fit.calibrate",
    "sim.eval.kitti": "sim.kitti.evaluate",
    "sim.eval.splits": "sim.kitti.splits",
    "sim.eval.paper": "sim.kitti.paper",
    "sim.eval.rows": "sim.kitti.rows",
    "sim.eval.peers": "sim.experiments.peers",
    "sim.eval.range_dt": "sim.experiments.range_dt",
    "sim.eval.sim_to_real": "sim.experiments.sim_to_real",
    "sim.tune.online": "sim.experiments.online_tuning",
    "sim.tune.report": "sim.experiments.online_tuning",
    "sim.report.sim_to_real": "sim.eval.report_sim_to_real",
}


class _OldName(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """A finder and loader of the old names: the module is the new one, left as it is."""

    def find_spec(self, name, path=None, target=None):
        if name not in MOVED:
            return None
        return importlib.util.spec_from_loader(name, self, origin=MOVED[name])

    def create_module(self, spec):
        module = importlib.import_module(MOVED[spec.name])
        spec.loader_state = module.__spec__          # the import machinery sets __spec__:
        return module                                # exec_module puts the module's own back

    def exec_module(self, module: ModuleType) -> None:
        own = module.__spec__.loader_state
        if isinstance(own, importlib.machinery.ModuleSpec):
            module.__spec__ = own

    def get_code(self, name: str):
        """The moved module's code: `python -m OLD.NAME` (runpy) runs the new module."""
        spec = importlib.util.find_spec(MOVED[name])
        loader = spec.loader if spec is not None else None
        if not isinstance(loader, importlib.abc.InspectLoader):
            raise ImportError(f"{MOVED[name]} (the module {name} names) has no code to run",
                              name=name)
        return loader.get_code(MOVED[name])


def install() -> None:
    if not any(isinstance(f, _OldName) for f in sys.meta_path):
        sys.meta_path.append(_OldName())
