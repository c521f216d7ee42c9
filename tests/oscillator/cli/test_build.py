"""``frictionfmu build-fmu`` (oscillator/cli/build.py -> fmu_src.dist).

Reference: the files ``python build_fmu.py`` writes (the same code), the exit-code contract
(2 for a bad SSP binding, before anything is built).
"""

from __future__ import annotations

import json
import zipfile

from oscillator.cli import main


def test_build_fmu_writes_the_fmus_and_the_ssp(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["build-fmu", "--out", str(out), "--normal-load", "10", "--frequency", "1.2", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["success"] and d["native"] is False
    for key in ("contact", "oscillator", "ssp"):
        assert (out / d["files"][key].rsplit("/", 1)[-1]).is_file()
    with zipfile.ZipFile(d["files"]["ssp"]) as zf:
        ssd = zf.read("SystemStructure.ssd").decode()
    assert 'name="normal_load"' in ssd and 'value="10"' in ssd and 'value="1.2"' in ssd


def test_bad_bindings_exit_2_and_write_nothing(tmp_path, capsys):
    for bad in (["--frequency", "0"], ["--frequency", "nan"], ["--normal-load", "-1"], ["--normal-load", "inf"]):
        rc = main(["build-fmu", "--out", str(tmp_path / "o"), *bad, "--json"])
        d = json.loads(capsys.readouterr().out)
        name = bad[0][2:].replace("-", "_")
        assert rc == 2 and f"`{name}`" in d["error"], d
    assert not (tmp_path / "o").exists()
