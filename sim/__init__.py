"""The RobMOT testbed: truth sources, sensor and noise models, scenarios, runner, metrics."""
from sim import _moved

_moved.install()          # older module names (sim.errors, sim.runner, ...) stay importable
