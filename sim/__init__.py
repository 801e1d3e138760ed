"""The RobMOT testbed: truth sources, sensor and noise models, scenarios, runner, metrics."""
