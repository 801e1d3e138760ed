"""sim.experiments.online_tuning (`robmot tune-online`): its results.json in percent with the
`units` field, and one written before rates were percent converted on read into the same
report."""
from __future__ import annotations

import gzip
import json
import shutil

import pytest

from sim.base.paths import REPO_ROOT
from sim.experiments import online_tuning as ot

OLD = REPO_ROOT / "tests" / "sim" / "data" / "units" / "online-tuning-v0"


def _work(tmp_path):
    """The old work folder: the searches' preset files and journals as written (the journals
    and the results.json of before gzipped here; its paths were out/...)."""
    work = tmp_path / "W"
    shutil.copytree(OLD / "W", work)
    for gz in work.glob("*.journal.gz"):
        gz.with_suffix("").write_bytes(gzip.decompress(gz.read_bytes()))
        gz.unlink()
    (work / "results.json").write_bytes(gzip.decompress((OLD / "results.json.gz").read_bytes()))
    return work


def test_an_old_results_json_writes_the_report_the_old_code_wrote(tmp_path):
    """online-tuning-v0: the work folder of `robmot tune-online --budget 2 --sim-budget 1
    --check-budget 5` run by the code before rates were percent, and the README.md it wrote:
    converted on read, write_report writes the same bytes; written again in percent it says
    so and reads back equal; another unit is refused."""
    from sim.base.errors import ConfigError

    work = _work(tmp_path)
    old = json.loads((work / "results.json").read_text())
    assert "units" not in old
    res = ot.read_results(work / "results.json")
    assert res["units"] == {"rates": "percent"}
    first, was = res["scores"][0]["summary"], old["scores"][0]["summary"]
    assert first["HOTA"] == pytest.approx(100 * was["HOTA"]) and 1 < first["HOTA"] <= 100
    assert first["FP"] == was["FP"] and first["IDSW"] == was["IDSW"]     # counts stay counts
    assert res["cpp_hota"]["casa"] == pytest.approx(100 * old["cpp_hota"]["casa"])
    command = old_command()
    path = ot.write_report(res, work, tmp_path / "R", command)
    assert path.read_bytes() == (OLD / "README.md").read_bytes()
    (work / "results.json").write_text(json.dumps(res, indent=1) + "\n")
    assert ot.read_results(work / "results.json") == res
    (work / "results.json").write_text(json.dumps({**res, "units": {"rates": "fraction"}}))
    with pytest.raises(ConfigError, match="units"):
        ot.read_results(work / "results.json")


def old_command() -> str:
    first = (OLD / "README.md").read_text("utf-8").split("Regenerate: `", 1)[1]
    return first.split("`", 1)[0]
