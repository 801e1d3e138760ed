"""Scenario files: loading, --set overrides, and one clear error per wrong file."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from robmot.config import TrackerConfig, preset
from sim.base.errors import ConfigError
from sim.cli import main
from sim.run.scenario import SCENARIO_DIR, load_scenario, scenario_from_dict

ROOT = Path(__file__).parents[3]
NAMED = ("parked_drift", "prolonged_occlusion", "distant_objects", "ghost_storm", "dense_traffic")

MINIMAL = """\
name: tiny
description: two cars
seed: 1
duration: 2.0
dt: 0.1
source:
  name: scripted
  ego: {start: [0, 0], speed: 5}
  actors:
    - {kind: car, start: [20, 0], speed: 5}
    - {kind: truck, start: [30, 3.5], speed: 4}
sensor: {range_max: 60.0}
noise: {profile: casa, sigma_scale: 1.0}
tracker: {name: robmot, preset: casa}
"""


def write(tmp_path, text, name="s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def error_of(path, overrides=()) -> ConfigError:
    with pytest.raises(ConfigError) as e:
        load_scenario(path, overrides)
    return e.value


@pytest.mark.parametrize("name", NAMED)
def test_named_scenarios_load(name):
    s = load_scenario(name)
    assert s.name == name and s.where == str(SCENARIO_DIR / f"{name}.yaml")
    assert len(s.description) > 80                   # says what it stresses
    assert s.source_name == "scripted" and s.n_frames == round(s.duration / s.dt)
    assert isinstance(s.tracker_config, TrackerConfig)
    assert (SCENARIO_DIR / f"{name}.yaml").read_text().startswith(f"# {name}")   # comment header


def test_minimal_file_and_defaults(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL))
    assert (s.seed, s.n_frames, s.dt) == (1, 20, 0.1)
    assert s.sensor.range_max == 60.0 and s.noise.profile == "casa"
    assert s.tracker_config == preset("casa")
    assert s.occluders == ()
    half = load_scenario(write(tmp_path, MINIMAL), ["dt=0.05"])
    assert half.n_frames == 40 and half.tracker_config.dt == 0.05     # the filter's Δt follows
    assert load_scenario(write(tmp_path, MINIMAL), ["dt=0.05", "tracker.set.dt=0.1"]
                         ).tracker_config.dt == 0.1


def test_overrides(tmp_path):
    p = write(tmp_path, MINIMAL)
    s = load_scenario(p, ["noise.sigma_scale=2", "tracker.preset=pvrcnn",
                          "tracker.set.use_dt_noise=false", "seed=3", "duration=10",
                          "source.actors.1.speed=7.5", "tracker.set.sigma=2.5"])
    assert s.noise.sigma_scale == 2.0 and s.seed == 3 and s.n_frames == 100
    assert s.tracker_config == preset("pvrcnn").replace(use_dt_noise=False, sigma=2.5)
    assert s.source_settings["actors"][1]["speed"] == 7.5
    assert yaml.safe_load(p.read_text())["seed"] == 1              # the file is untouched
    again = s.with_overrides(["noise.sigma_scale=3"])
    assert again.noise.sigma_scale == 3.0 and again.seed == 3


def test_to_dict_is_fully_resolved_and_yaml_safe(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL), ["tracker.set.q_v=0.2"])
    d = s.to_dict()
    assert d["seed"] == 1 and d["n_frames"] == 20
    assert set(d["tracker"]["config"]) == set(TrackerConfig().to_dict())
    assert d["tracker"]["config"]["q_v"] == 0.2
    assert "ghost_birth_rate" in d["noise"] and "p_max" in d["sensor"]   # every parameter
    assert yaml.safe_load(yaml.safe_dump(d)) == d


@pytest.mark.parametrize(
    "edit, field",
    [
        (lambda t: t.replace("seed: 1", "seed: 1\nbogus: 3"), "bogus"),  # unknown key
        (lambda t: t.replace("duration: 2.0", "duration: long"), "duration"),  # bad type
        (lambda t: t.replace("name: tiny\n", ""), "name"),  # missing
        (
            lambda t: t.replace(
                "source:\n  name: scripted\n  ego: {start: [0, 0], speed: 5}\n  actors:\n"
                "    - {kind: car, start: [20, 0], speed: 5}\n"
                "    - {kind: truck, start: [30, 3.5], speed: 4}\n",
                "",
            ),
            "source",
        ),
        (lambda t: t.replace("name: scripted", "name: carla"), "source.name"),
        (lambda t: t.replace("speed: 4}", "sped: 4}"), "source.actors[1].sped"),
        (lambda t: t.replace("range_max: 60.0", "range_max: -1"), "sensor.range_max"),
        (lambda t: t.replace("sigma_scale: 1.0", "sigma_scal: 1.0"), "noise.sigma_scal"),
        (lambda t: t.replace("profile: casa", "profile: yolo"), "noise.profile"),
        (lambda t: t.replace("preset: casa", "preset: yolo"), "tracker.preset"),
        (lambda t: t.replace("name: robmot", "name: nosuch"), "tracker.name"),
        (
            lambda t: t.replace("preset: casa}", "preset: casa, set: {sigmaa: 2}}"),
            "tracker.set.sigmaa",
        ),
        (
            lambda t: t.replace("preset: casa}", "preset: casa, set: {sigma: -2.0}}"),
            "tracker.set.sigma",
        ),
        (
            lambda t: t.replace("preset: casa}", "preset: casa, set: {use_dt_noise: 3}}"),
            "tracker.set.use_dt_noise",
        ),
        (
            lambda t: t + "occluders:\n  - {kind: building, polygon: [[0, 0], [1, 1]]}\n",
            "occluders[0].polygon",
        ),
    ],
)
def test_wrong_file_gives_one_error_naming_file_and_field(tmp_path, edit, field):
    p = write(tmp_path, edit(MINIMAL))
    err = error_of(p)
    assert err.field == field
    assert str(err).startswith(f"{p}: field '{field}': expected ")


def test_bad_yaml_names_the_line(tmp_path):
    p = write(tmp_path, MINIMAL.replace("dt: 0.1", "dt: [0.1"))
    err = error_of(p)
    assert err.where == str(p) and err.field.startswith("<YAML line")
    assert "valid YAML" in str(err)
    assert "<top level>" == error_of(write(tmp_path, "- just\n- a list\n", "l.yaml")).field


def test_bad_set_is_named(tmp_path):
    p = write(tmp_path, MINIMAL)
    err = error_of(p, ["noequals"])
    assert err.where == "--set" and "key=value" in err.expected
    err = error_of(p, ["noise.sigma_scael=2"])
    assert err.field == "noise.sigma_scael" and "--set noise.sigma_scael=2" in err.where
    err = error_of(p, ["duration=abc"])
    assert err.field == "duration" and "--set duration=abc" in err.where
    err = error_of(p, ["source.actors.5.speed=1"])
    assert err.field == "source.actors.5" and "list index" in err.expected
    err = error_of(p, ["seed.x=1"])
    assert err.field == "seed"


def test_bare_name_and_missing_file(tmp_path):
    err = error_of("no_such_scenario")
    assert err.where == str(SCENARIO_DIR / "no_such_scenario.yaml")
    assert "parked_drift" in err.expected
    with pytest.raises(ConfigError):
        scenario_from_dict([1, 2])


def test_robmot_run_bad_file_exits_nonzero_and_writes_nothing(tmp_path, capsys):
    p = write(tmp_path, MINIMAL.replace("speed: 4}", "speed: fast}"))
    out = tmp_path / "run"
    assert main(["run", str(p), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(p) in err and "source.actors[1].speed" in err and len(err.strip().splitlines()) == 1
    assert not out.exists() and list(tmp_path.iterdir()) == [p]
    assert main(["run", str(write(tmp_path, MINIMAL, "ok.yaml")), "--out", str(out),
                 "--set", "tracker.set.sigma=zero"]) == 2
    assert "tracker.set.sigma" in capsys.readouterr().err and not out.exists()
    assert main(["run", "nosuch", "--out", str(out)]) == 2
    assert not out.exists()
