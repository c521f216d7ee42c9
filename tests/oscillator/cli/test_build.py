"""``frictionfmu build-fmu`` (oscillator/cli/build.py -> fmu_src.dist).

Reference: the files ``python build_fmu.py`` writes (the same code), the exit-code contract
(2 for a bad SSP binding, before anything is built; 2 naming the file for a full disk).
"""

from __future__ import annotations

import errno
import json
import re
import zipfile

import pytest

from oscillator.cli import main
from oscillator.cli import build as cli_build
from _support import ssp_hosts
from _support.native import native_fmus, reuse_session_kernels  # noqa: F401 (session fixture)


class _Recorder:
    """Stands in for ``contact.cli_common.Progress``: records every call."""

    made: list = []

    def __init__(self, label):
        self.label, self.calls, self.closed = label, [], False
        _Recorder.made.append(self)

    @classmethod
    def for_args(cls, args, label="", **kw):
        return cls(label)

    def __call__(self, done, total, label=None):
        self.calls.append((done, total, label))

    def close(self):
        self.closed = True


def test_build_fmu_writes_the_fmus_and_both_ssps_with_progress(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli_build, "Progress", _Recorder)
    out = tmp_path / "out"
    rc = main(["build-fmu", "--out", str(out), "--normal-load", "10", "--frequency", "1.2", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["success"] and d["native"] is False
    names = {"contact": "FrictionContact2D.fmu", "oscillator": "ModalOscillator2DOF.fmu",
             "contact3d": "FrictionContact3D.fmu", "oscillator3d": "ModalOscillator3D.fmu",
             "ssp": "YangMenq2DOF.ssp", "ssp3d": "YangMenq2DOF3D.ssp"}           # the README's list
    assert {k: v.rsplit("/", 1)[-1] for k, v in d["files"].items()} == names
    assert sorted(p.name for p in out.iterdir()) == sorted(names.values())      # and nothing else
    with zipfile.ZipFile(d["files"]["ssp"]) as zf:
        ssd = zf.read("SystemStructure.ssd").decode()
    assert 'name="normal_load"' in ssd and 'value="10"' in ssd and 'value="1.2"' in ssd
    with zipfile.ZipFile(d["files"]["ssp3d"]) as zf:
        ssd3 = zf.read("SystemStructure.ssd").decode()
    assert re.search(r'name="n0">\s*<ssv:Real value="1"/>', ssd3)                    # --preload 1
    for key in ("ssp", "ssp3d"):
        ssp_hosts.check_ssd(d["files"][key], 1.0 / (1.2 * 400))
    # progress: one call before each of the 6 files, the file's name in the label, then done
    (bar,) = _Recorder.made[-1:]
    assert bar.closed
    assert [c[:2] for c in bar.calls] == [(i, 6) for i in range(7)]
    for (_, _, label), name in zip(bar.calls, ["FrictionContact2D.fmu", "ModalOscillator2DOF.fmu",
                                               "FrictionContact3D.fmu", "ModalOscillator3D.fmu",
                                               "YangMenq2DOF.ssp", "YangMenq2DOF3D.ssp"]):
        assert label == f"build-fmu: {name}"
    assert bar.calls[-1][2] == "build-fmu: done"


def test_bad_bindings_exit_2_and_write_nothing(tmp_path, capsys):
    for bad, name in ((["--frequency", "0"], "frequency"), (["--frequency", "nan"], "frequency"),
                      (["--frequency", "1e-320"], "frequency"), (["--frequency", "1e300"], "frequency"),
                      (["--normal-load", "-1"], "normal_load"), (["--normal-load", "inf"], "normal_load"),
                      (["--preload", "-1"], "preload")):
        rc = main(["build-fmu", "--out", str(tmp_path / "o"), *bad, "--json"])
        d = json.loads(capsys.readouterr().out)
        assert rc == 2 and f"`{name}`" in d["error"], d
    assert not (tmp_path / "o").exists()


def test_frequency_range_is_the_ssp_experiments():
    """1e-320 Hz gave an infinite stop time: the step and stop time must lie in [1e-300, 1e300] s."""
    from contact import FrictionInputError
    from fmu_src import ssp

    assert ssp.experiment(1.3) == (1.0 / (1.3 * 400), 120 / 1.3)
    lo, hi = 120e-300, 1e300 / 400
    for f in (lo, hi):
        h, stop = ssp.experiment(f)
        assert 1e-300 <= h <= 1e300 and 1e-300 <= stop <= 1e300
    for f in (lo * 0.99, hi * 1.01, 1e-320, 5e-324):
        with pytest.raises(FrictionInputError, match=r"`frequency` must be in \[1\.2e-298, 2\.5e\+297\]"):
            ssp.experiment(f)


def test_full_disk_removes_the_temporary_and_names_the_file(tmp_path, capsys, monkeypatch):
    """A write that fails with ENOSPC: exit 2, the message names the file, no temporary is left."""
    real = zipfile.ZipFile.writestr

    def full(self, info, data, *a, **k):
        arc = info.filename if isinstance(info, zipfile.ZipInfo) else str(info)
        if arc == "SystemStructure.ssd":                 # the first SSP file being written
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, info, data, *a, **k)

    monkeypatch.setattr(zipfile.ZipFile, "writestr", full)
    out = tmp_path / "out"
    rc = main(["build-fmu", "--out", str(out), "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 2 and "No space left on device" in d["error"]
    assert str(out / "YangMenq2DOF.ssp") in d["error"]
    assert not [p.name for p in out.iterdir() if ".tmp" in p.name or p.name.endswith(".part")]
    assert not (out / "YangMenq2DOF.ssp").exists()


def test_native_build_reports_each_stage_and_annotates_its_ssp(tmp_path, monkeypatch, native_fmus):  # noqa: F811
    """``build-fmu --native`` was silent for 52 s: ``build_all`` reports every stage (the kernels,
    each native FMU, the native SSP) through its callback, and the native SSP carries
    OMSimulator's annotation.  One platform only (the stages are the same for five), linked from
    the session build's kernel objects (the stages are what is tested here, not the kernel
    compile: ``reuse_session_kernels``)."""
    from fmu_src import dist

    target = dist.host_platform()
    if target is None:
        pytest.skip("no native build for this platform")
    kernels = reuse_session_kernels(monkeypatch, native_fmus)
    calls = []
    paths = dist.build_all(tmp_path, native=True, targets=(target,),
                           progress=lambda *a: calls.append(a))
    total = calls[-1][1]
    assert [c[:2] for c in calls] == [(i, total) for i in range(total + 1)] and calls[-1][2] == "done"
    labels = [c[2] for c in calls[:-1]]
    assert labels[6:] == ["kernels (1 platform)", "native/FrictionContact2D.fmu",
                          "native/ModalOscillator2DOF.fmu", "native/FrictionContact3D.fmu",
                          "native/ModalOscillator3D.fmu", "native/YangMenq2DOF.ssp",
                          "native/YangMenq2DOF3D.ssp"]
    assert paths["native_ssp"] == tmp_path / "native" / "YangMenq2DOF.ssp"
    assert paths["native_ssp3d"] == tmp_path / "native" / "YangMenq2DOF3D.ssp"
    ssp_hosts.check_ssd(paths["native_ssp"], 1.0 / (1.3 * 400))
    assert [k[1] for k in kernels] == [(target,)]                 # the kernel stage ran, for one platform
