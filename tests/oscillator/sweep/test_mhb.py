"""oscillator.sweep.mhb: the ``mhb`` job kind (one multi-harmonic-balance FRF of a model a job).

Independent reference: :func:`oscillator.multi_harmonic_balance` called directly in this process on
the same model, with the contacts of the load set built here from the model's own
(``ModalContact.with_normal_load`` / ``with_preload``, not the sweep's code); the job must return
its grid amplitudes and peaks bit for bit (the same deterministic computation), serially and on
a LocalCluster worker.  Small models (Table 1's two modes, one or two contacts), a few
frequencies, H = 3, S = 64.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _support.sweep import VOLATILE
from contact import FrictionInputError
from oscillator import ModalSystem, multi_harmonic_balance
from oscillator.model import ModalContact
from oscillator.model.examples import example_path
from oscillator.sweep import COLUMNS, MHBJob, load_journal, make_mhb_grid, run_job, run_sweep, validate_row
from oscillator.sweep.mhb import MAX_MHB_FREQS, MHB_COLUMNS, pack_model

FREQS = (1.0, 1.05, 1.1, 1.15, 1.2)
HS = dict(harmonics=3, samples=64)

#: Table 1's modes with two isotropic 2D contacts (the second one at other directions).
TWO = {"freq_hz": [0.9, 1.1], "damping_ratio": [0.02, 0.02], "mass": [1.0, 1.0], "force_amplitude": [1.0, 1.0],
       "contacts": [{"name": "a", "mode_shape": [[1.0, 1.0], [1.0, -1.0]], "k": 20.0, "mu": 0.5, "normal_load": 2.0},
                    {"name": "b", "mode_shape": [[0.5, 0.2], [0.3, -0.6]], "k": 15.0, "mu": 0.4,
                     "normal_load": 1.0}]}


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    d = tmp_path_factory.mktemp("models")
    two = d / "two.json"
    two.write_text(json.dumps(TWO))
    for name in ("table1_3d.json", "table1_3d_modes.csv"):
        (d / name).write_bytes(example_path(name).read_bytes())
    return {"two": two, "3d": d / "table1_3d.json"}


def _reference(system, contacts, freqs=FREQS):
    r = multi_harmonic_balance(system, contacts, np.array(freqs), **HS)
    pts = [p for p in r.points if p.on_grid]
    return r, [p.freq_hz for p in pts], [p.amp_x for p in pts], [p.amp_y for p in pts]


def _assert_row_is(row, ref):
    r, f, ax, ay = ref
    assert row["status"] == "ok", row["error"]
    assert row["frf_freq_hz"] == f and row["frf_amp_x"] == ax and row["frf_amp_y"] == ay
    assert row["peaks_freq_hz"] == [p.freq_hz for p in r.peaks]
    assert row["peaks_amp_x"] == [p.amp_x for p in r.peaks] and row["n_peaks"] == len(r.peaks)
    top = max([p.amp_x for p in r.peaks] + ax)
    assert row["peak_amp_x"] == top and row["peak_freq_hz"] in [p.freq_hz for p in r.peaks] + f
    assert row["success"] == r.success and row["message"] == r.message
    assert row["residual"] == max(p.residual for p in r.points if p.on_grid)


@pytest.fixture(scope="module")
def jobs(models):
    t1 = MHBJob(None, FREQS, normal_load=2.0, **HS)
    return [t1,
            MHBJob(models["two"], FREQS, load_scale=0.5, **HS),
            MHBJob(models["3d"], FREQS, normal_load=2.0, **HS)]


@pytest.fixture(scope="module")
def serial(jobs, tmp_path_factory):
    jr = tmp_path_factory.mktemp("mhb") / "serial.jsonl"
    return run_sweep(jobs, scheduler="serial", journal=jr), jr


def test_rows_equal_direct_multi_harmonic_balance(serial, models):
    res, _ = serial
    assert res.success and [r["kind"] for r in res.rows] == ["mhb"] * 3 and set(res.rows[0]) == set(COLUMNS)
    t1 = ModalSystem.yang_menq()
    _assert_row_is(res.rows[0], _reference(t1, 2.0))
    two = ModalSystem.from_file(models["two"])
    _assert_row_is(res.rows[1], _reference(two, [two.contacts[0].with_normal_load(1.0),
                                                 two.contacts[1].with_normal_load(0.5)]))
    s3 = ModalSystem.from_file(models["3d"])
    _assert_row_is(res.rows[2], _reference(s3, [s3.contacts[0].with_preload(2.0)]))
    assert [r["n_contacts"] for r in res.rows] == [1, 2, 1]
    assert res.rows[1]["model"] == "two.json" and res.rows[0]["model"] == "table1"


def test_load_scale_scales_harmonics_and_preloads(models):
    """A 3D contact's preload times the factor; a 2D load with harmonics, every harmonic."""
    s3 = ModalSystem.from_file(models["3d"])
    assert MHBJob(s3, FREQS, load_scale=2.5, **HS).contacts()[0].n0 == 2.5 * s3.contacts[0].n0
    c = ModalContact([[1.0, 1.0], [1.0, -1.0]], 20.0, 0.5, [2.0, 0.5 + 0.25j])
    s = ModalSystem(mass=[1.0, 1.0], freq_hz=[0.9, 1.1], damping_ratio=[0.02, 0.02],
                    mode_shape=[[1.0, 1.0], [1.0, -1.0]], force_amplitude=[1.0, 1.0],
                    contacts=(c, ModalContact([[0.5, 0.2], [0.3, -0.6]], 15.0, 0.4, "stuck")))
    got = MHBJob(s, FREQS, load_scale=3.0, mu=0.2, k=(20.0, 1.0, 10.0), **HS).contacts()
    assert list(got[0].normal_load) == [6.0, 1.5 + 0.75j] and got[1].stuck
    assert all(g.mu == 0.2 and g.k.tolist() == [[20.0, 1.0], [1.0, 10.0]] for g in got)


def test_resume_does_not_recompute_finished_mhb_jobs(serial, jobs, models, tmp_path):
    res, jr = serial
    copy = tmp_path / "j.jsonl"
    lines = jr.read_text().splitlines()
    copy.write_text("\n".join(lines[:2]) + "\n" + lines[2][:100])       # killed mid-line on the third row
    more = jobs + [MHBJob(models["two"], FREQS, load_scale=1.0, **HS)]
    again = run_sweep(more, scheduler="serial", journal=copy, resume=True)
    assert again.n_reused == 2 and again.n_computed == 2 and again.journal_skipped == 1
    for a, b in zip(res.rows[:2], again.rows[:2]):
        assert a["finished_at"] == b["finished_at"] and a["elapsed_s"] == b["elapsed_s"]   # from the journal
        assert all(a[c] == b[c] for c in COLUMNS)
    for a, b in zip(res.rows[2:], again.rows[2:]):
        assert all(a[c] == b[c] for c in COLUMNS if c not in VOLATILE)
    assert len(load_journal(copy).rows) == 4


def test_tampered_mhb_rows_are_computed_again(serial, jobs):
    row = serial[0].rows[1]
    assert validate_row(row, jobs[1]) == row
    bad = [dict(row, frf_amp_x=row["frf_amp_x"][:-1]), dict(row, frf_amp_x=[-1.0] * len(row["frf_amp_x"])),
           dict(row, frf_freq_hz=[9.0] * len(row["frf_freq_hz"])), dict(row, peak_amp_x=math.nan),
           dict(row, frf_amp_y="[1, 2]"), dict(row, model_sha256="0" * 64), dict(row, harmonics=3.0),
           dict(row, load_scale=0.25), dict(row, n_freqs=4), dict(row, amp_x=1.0), dict(row, k_xx=20.0),
           dict(row, frf_amp_x=[1e-3] * (5 * MAX_MHB_FREQS)), dict(row, n_peaks=7), dict(row, peak_amp_x=None)]
    assert [validate_row(b, jobs[1]) for b in bad] == [None] * len(bad)
    assert validate_row(dict(row, tag="mine"), jobs[1])["tag"] == ""          # the job's tag, not the row's
    assert validate_row(row, jobs[0]) is None and validate_row(serial[0].rows[0], jobs[1]) is None


def test_changed_model_file_changes_the_key(models, tmp_path):
    d = json.loads(models["two"].read_text())
    p = tmp_path / "m.json"
    p.write_text(json.dumps(d))
    key = MHBJob(p, FREQS, **HS).key
    p.write_text(json.dumps(d, indent=4) + "\n")                        # the same content: the same key
    assert MHBJob(p, FREQS, **HS).key == key
    d["contacts"][1]["mu"] = 0.41
    p.write_text(json.dumps(d))
    assert MHBJob(p, FREQS, **HS).key != key
    # the mode table a model names is part of its content
    csv = models["3d"].with_name("table1_3d_modes.csv")
    k3 = MHBJob(models["3d"], FREQS, **HS).key
    (tmp_path / "table1_3d.json").write_bytes(models["3d"].read_bytes())
    (tmp_path / "table1_3d_modes.csv").write_text(csv.read_text().replace("0.02", "0.03"))
    assert MHBJob(tmp_path / "table1_3d.json", FREQS, **HS).key != k3
    # and the grid, H, S and the load set are in it
    keys = {MHBJob(p, f, harmonics=h, samples=s, load_scale=ls).key
            for f in (FREQS, FREQS[:-1], FREQS[:-1] + (1.2 + 1e-15,)) for h, s in ((3, 64), (4, 64), (3, 65))
            for ls in (None, 1.0)}
    assert len(keys) == 3 * 3 * 2


def test_model_travels_as_checked_text(jobs):
    """What a worker gets: the job without the model text plus the text by SHA-256; a text that is not
    the one hashed is refused (an error row, not a wrong result); the canonical text rebuilds the
    same model (the same SHA-256)."""
    j = jobs[2]
    d = j.to_dict()
    assert "text" not in json.dumps(d) and len(json.dumps(d)) < 1000
    assert pack_model(MHBJob.from_dict(d, {j.model.sha256: j.model.text}).model.system).sha256 == j.model.sha256
    row = run_job(d, models={j.model.sha256: j.model.text.replace("40.0", "41.0")})
    assert row["status"] == "error" and "does not match its SHA-256" in row["error"] and row["key"] == j.key
    assert run_job(d)["error"].endswith("was not shipped with it")


@pytest.mark.parametrize("kw, match", [
    (dict(freqs_hz=()), "`freqs_hz` must hold 1 to 2000 frequencies (MAX_MHB_FREQS), got 0"),
    (dict(freqs_hz=[1.0] * (MAX_MHB_FREQS + 1)), "`freqs_hz` must hold 1 to 2000 frequencies"),
    (dict(freqs_hz=(1.0, math.nan)), "`freqs_hz` must be finite, got nan"),
    (dict(freqs_hz=(1.0, 0.9)), "`freqs_hz` must be strictly increasing, got 0.9 after 1.0 (index 1)"),
    (dict(freqs_hz=(-1.0,)), "`freqs_hz` must be > 0, got -1.0"),
    (dict(freqs_hz="1.2"), "`freqs_hz` must be a sequence of frequencies"),
    (dict(harmonics=0), "`harmonics` must be an integer >= 1, got 0"),
    (dict(harmonics=3.0), "`harmonics` must be an integer >= 1, got 3.0"),
    (dict(samples=15), "`samples` must be an integer >= 4 harmonics + 4 (16 at H = 3), got 15"),
    # the balance's memory bound, when the job is made (it was a failed row, exit 1)
    (dict(samples=10 ** 12), "`samples` must be <= 2581086 (memory limit 1 GiB"),
    (dict(harmonics=5000, samples=20004), "`harmonics` must be <= 1093 (memory limit 1 GiB"),
    (dict(normal_load=-1.0), "`normal_load` must be >= 0, got -1.0"),
    (dict(normal_load="loose"), "`normal_load` must be a number >= 0 or 'stuck', got 'loose'"),
    (dict(normal_load=None), "`normal_load` must be given for a model without contacts (model 'table1')"),
    (dict(normal_load=None, load_scale=2.0), "`load_scale` needs a model with contacts (model 'table1' has none"),
    (dict(model="3d", load_scale=-0.5), "`load_scale` must be >= 0, got -0.5"),
    (dict(model="3d", normal_load=1.0, load_scale=2.0), "`normal_load` and `load_scale` must not both be given, got 1.0 and 2.0"),
    (dict(model="3d", normal_load="stuck"), "`normal_load` 'stuck' is not a preload of a 3D contact"),
    (dict(mu=-0.1), "`mu` must be >= 0, got -0.1"),
    (dict(k=(20.0, 30.0, 20.0)), "`k` must be symmetric positive definite"),
    (dict(k=0.0), "`k` must be > 0, got 0.0"),
    (dict(tag=3), "`tag` must be a string"),
    (dict(model=3), "`model` must be None, a model file path or a ModalSystem, got int"),
    (dict(model="missing.json"), "`model` file"),
])
def test_bad_parameters_are_named(kw, match, models):
    args = dict(model=None, freqs_hz=FREQS, normal_load=1.0, **HS)
    args.update(kw)
    if args["model"] in models:
        args["model"] = models[args["model"]]
        if "normal_load" not in kw:
            args["normal_load"] = None
    with pytest.raises(FrictionInputError, match=re.escape(match)):
        MHBJob(**args)


def test_make_mhb_grid_and_the_table(models, serial, tmp_path):
    js = make_mhb_grid(models["3d"], FREQS, normal_loads=[1.0, 2.0], mus=[0.4, 0.5], **HS)
    assert len(js) == 4 and len({j.key for j in js}) == 4 and len({id(j.model) for j in js}) == 1
    with pytest.raises(FrictionInputError, match="must not both be given"):
        make_mhb_grid(None, FREQS, normal_loads=[1.0], load_scales=[2.0])
    from oscillator.sweep import write_table
    rows = serial[0].rows
    p = write_table(rows, tmp_path / "t.csv")
    import csv
    with open(p, newline="") as fh:
        got = list(csv.DictReader(fh))
    assert json.loads(got[0]["frf_amp_x"]) == rows[0]["frf_amp_x"] and got[0]["harmonics"] == "3"
    assert "amp_x" not in got[0] and "steps_per_period" not in got[0] and "success" in got[0]
    # a table of points keeps exactly its columns (no mhb ones); a mixed one has both
    from oscillator.sweep import SweepJob, table_columns
    point = run_job(SweepJob("timeint", 1.0, 1.2, steps_per_period=64))
    assert table_columns([point]) == [c for c in COLUMNS if c not in MHB_COLUMNS]
    assert table_columns([point] + rows) == list(COLUMNS)
    import pyarrow.parquet as pq
    t = pq.read_table(write_table(rows, tmp_path / "t.parquet"))
    assert t.column("frf_amp_x").to_pylist() == [r["frf_amp_x"] for r in rows]
    assert str(t.schema.field("n_freqs").type) == "int64"


def test_local_cluster_runs_mhb_jobs(serial, jobs, tmp_path, cluster_address):  # noqa: F811
    """The model text is shipped to worker processes (the session's 2-worker cluster) and the rows
    equal the serial ones bit for bit."""
    d = run_sweep(jobs[1:], scheduler=cluster_address, journal=tmp_path / "d.jsonl")
    assert d.success and d.workers == 2 and d.scheduler == cluster_address
    for a, b in zip(serial[0].rows[1:], d.rows):
        assert all(a[c] == b[c] for c in COLUMNS if c not in VOLATILE), a["key"]
        assert a["worker"] != b["worker"]


_JSON = st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20),
                     lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=5), kids, max_size=3),
                     max_leaves=8)


@settings(deadline=None, max_examples=200, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.sampled_from(COLUMNS), _JSON), min_size=1, max_size=4))
def test_any_edited_mhb_row_is_clean_or_refused(serial, jobs, edits):
    """A journal row edited anyhow (any columns set to any JSON values) is either refused or returned
    clean: every column, the job's identity, lists of finite floats; validation never raises."""
    row = dict(serial[0].rows[1])
    for c, v in edits:
        row[c] = v
    got = validate_row(row, jobs[1])
    if got is not None:
        assert list(got) == list(COLUMNS) and got["key"] == jobs[1].key
        assert all(isinstance(x, float) and math.isfinite(x) for c in ("frf_freq_hz", "frf_amp_x")
                   for x in got[c])
        assert len(got["frf_freq_hz"]) == len(got["frf_amp_x"]) == len(got["frf_amp_y"])


def test_point_rows_written_before_the_mhb_kind_are_still_reused():
    """A time-integration row of an older journal has no mhb columns: it is reused as it was; a
    point row that holds an mhb result is not a point row."""
    from oscillator.sweep import SweepJob
    job = SweepJob("timeint", 1.0, 1.2, steps_per_period=64)
    row = run_job(job)
    old = {c: v for c, v in row.items() if c not in MHB_COLUMNS}
    assert validate_row(old, job) == row
    assert validate_row(dict(row, frf_amp_x=[0.1]), job) is None
