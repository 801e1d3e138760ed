"""Fixtures shared by tests/sim."""
from __future__ import annotations

import pytest


@pytest.fixture
def assert_profile_refused(tmp_path, capsys):
    """check(bad, field): the profile file `bad` is refused with one error naming the file and
    `field`, and `robmot run` on it exits 2 with one line."""
    from sim.base.errors import ConfigError
    from sim.cli import main
    from sim.sensor.fitted import read_profile

    def check(bad, field: str) -> None:
        with pytest.raises(ConfigError) as e:
            read_profile(bad)
        assert e.value.field == field and str(bad) in str(e.value)
        assert main(["run", "kitti_replay", "--out", str(tmp_path / "r"), "--set",
                     f"noise.profile={bad}"]) == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1

    return check
