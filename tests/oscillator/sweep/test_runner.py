"""oscillator.sweep.runner: the Dask validation engine (resume, failures, LocalCluster, CLI).

Reference values: the library functions themselves (``time_integrate``,
``cosimulate``, ``hb_point``) called directly in this process; the engine must
return them bit for bit, serially and on a 2-worker ``LocalCluster``.
"""

from __future__ import annotations

import json

import pytest

from _support.fmu import fmus  # noqa: F401 (session fixture)
from _support.sweep import FAILING_ERROR, failing_job
from contact import FrictionInputError
from oscillator import ModalSystem, hb_point, time_integrate
from oscillator.cli import main
from oscillator.sweep import COLUMNS, SweepJob, make_grid, read_journal, run_sweep

SYSTEM = ModalSystem.yang_menq()


def _jobs():
    # cheap points: the time integration converges in < 0.1 s, co-simulation at 128 steps per period
    js = make_grid([0.5, 5.0, "stuck"], [1.1, 1.45], kinds=("timeint",))
    js += make_grid([2.0, 20.0], [1.3], kinds=("cosim",), steps_per_period=128)
    js.append(SweepJob("timeint", 2.0, 1.2, mu=0.3, k=(20.0, 0.0, 20.0)))
    js.append(failing_job(2.0, 1.2))                            # fails: beyond the stability limit
    return js


@pytest.fixture(scope="module")
def serial(fmus, tmp_path_factory):  # noqa: F811
    jr = tmp_path_factory.mktemp("sweep") / "serial.jsonl"
    return run_sweep(_jobs(), scheduler="serial", journal=jr, contact_fmu=fmus["contact"],
                     oscillator_fmu=fmus["oscillator"])


def test_rows_equal_direct_calls(serial):
    """Each row holds exactly what the library returns for that point (same start)."""
    rows = {r["key"]: r for r in serial.rows}
    for n, f in ((0.5, 1.1), (5.0, 1.45), ("stuck", 1.1)):
        r = rows[SweepJob("timeint", n, f).key]
        hb = hb_point(SYSTEM, n, f)
        ti = time_integrate(SYSTEM, n, f, initial=hb)
        assert r["status"] == "ok" and r["success"]
        assert r["amp_x"] == ti.amp_x and r["aspect_ratio"] == ti.aspect_ratio
        assert r["hb_amp_x"] == hb.amp_x
        assert r["rel_dev_hb"] == pytest.approx(hb.amp_x / ti.amp_x - 1.0, rel=1e-12)
    assert set(serial.rows[0]) == set(COLUMNS)


def test_mu_and_stiffness_reach_the_model(serial):
    rows = {r["key"]: r for r in serial.rows}
    r = rows[SweepJob("timeint", 2.0, 1.2, mu=0.3, k=(20.0, 0.0, 20.0)).key]
    import dataclasses
    s = dataclasses.replace(SYSTEM, mu=0.3)
    ti = time_integrate(s, 2.0, 1.2, initial=hb_point(s, 2.0, 1.2))
    assert r["mu"] == 0.3 and r["k_xx"] == 20.0 and r["amp_x"] == ti.amp_x


def test_failed_job_is_reported_not_fatal(serial):
    bad = [r for r in serial.rows if r["status"] != "ok"]
    assert len(bad) == 1 and serial.n_failed == 1 and not serial.success
    assert bad[0]["error"].startswith(FAILING_ERROR)
    assert serial.message.startswith(f"1 of {len(_jobs())} jobs failed: 1 x {FAILING_ERROR}")
    assert bad[0]["amp_x"] is None
    assert all(r["status"] == "ok" for r in serial.rows if r is not bad[0])
    assert serial.summary()["failures"][0]["key"] == bad[0]["key"]


def test_cosim_rows_agree_with_time_integration(serial):
    """128 steps per period: 0.11 % at 400 steps (n = 20, 1.3 Hz) scaled by (400/128)^2 is ~1.1 %; tol 2 %."""
    for r in serial.rows:
        if r["kind"] == "cosim":
            ti = time_integrate(SYSTEM, r["normal_load"], r["freq_hz"])
            assert r["status"] == "ok", r["error"]
            assert abs(r["amp_x"] / ti.amp_x - 1.0) < 0.02


def test_local_cluster_two_workers_same_numbers(serial, fmus, tmp_path, monkeypatch):  # noqa: F811
    """The same jobs on a LocalCluster of 2 worker processes: the same rows, bit for bit; the
    workers' private FMU directories (in their TMPDIR) exist while they work and are gone after."""
    import os
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))            # the worker processes' tempfile.gettempdir()
    seen, dirs = [], set()

    def progress(i, n, row):
        seen.append(i)
        dirs.update(e for e in os.listdir(tmp) if e.startswith("frictionfmu"))

    d = run_sweep(_jobs(), n_workers=2, journal=tmp_path / "dask.jsonl", contact_fmu=fmus["contact"],
                  oscillator_fmu=fmus["oscillator"], progress=progress)
    assert d.workers == 2 and d.scheduler == "local"
    assert seen == list(range(1, len(_jobs()) + 1))
    assert dirs and all(e.startswith("frictionfmu-worker-") for e in dirs)
    assert not [e for e in os.listdir(tmp) if e.startswith("frictionfmu")]
    for a, b in zip(serial.rows, d.rows):
        assert a["key"] == b["key"] and a["status"] == b["status"]
        for c in ("amp_x", "amp_y", "aspect_ratio", "energy_per_cycle", "cycles", "hb_amp_x"):
            assert a[c] == b[c], (a["key"], c)
    workers = {r["worker"] for r in d.rows}
    assert len(workers) == 2            # both processes did work, none is this process
    assert all(w != serial.rows[0]["worker"] for w in workers)


class _RecordingClient:
    """The two calls of ``distributed.Client`` that the warm-up uses, recorded."""

    def __init__(self, workers):
        self.workers, self.calls = workers, []

    def scheduler_info(self):
        return {"workers": {w: {} for w in self.workers}}

    def run(self, fn, *args, workers=None):
        self.calls.append((fn, args, workers))


@pytest.mark.parametrize("n", [0, 1, 3])
def test_warm_up_runs_on_one_worker_before_the_others(n):
    """The first worker compiles the kernels (and fills the Numba cache) alone; only then do
    the others warm up, loading them from the cache instead of each compiling them again."""
    from oscillator.sweep import runner

    names = [f"tcp://127.0.0.1:{4000 + i}" for i in reversed(range(n))]
    client = _RecordingClient(names)
    runner._warm_workers(client, len, "arg")
    first, rest = sorted(names)[:1], sorted(names)[1:]
    assert client.calls == ([(len, ("arg",), first)] if n else []) + ([(len, ("arg",), rest)] if rest else [])


def test_resume_computes_only_missing(tmp_path):
    jr = tmp_path / "j.jsonl"
    first = make_grid([1.0], [1.2, 1.3]) + [failing_job(1.0, 1.4)]
    r1 = run_sweep(first, scheduler="serial", journal=jr)
    assert r1.n_failed == 1
    # an interrupted writer leaves a partial line: it must be ignored
    with open(jr, "a") as fh:
        fh.write('{"key": "timeint|n=1.0|f=1.5')
    more = first + make_grid([1.0], [1.5, 1.6])
    r2 = run_sweep(more, scheduler="serial", journal=jr, resume=True)
    assert r2.n_reused == 2 and r2.n_computed == 3          # 2 new + the failed one retried
    old = {r["key"]: r for r in r1.rows}
    for r in r2.rows[:2]:
        assert r["finished_at"] == old[r["key"]]["finished_at"]
        assert r["elapsed_s"] == old[r["key"]]["elapsed_s"]  # taken from the journal, not rerun
    j = read_journal(jr)
    assert len(j) == 5 and all(k in j for k in (x.key for x in more))
    r3 = run_sweep(more[:2], journal=jr, resume=True)     # nothing to do: no cluster is started
    assert r3.n_computed == 0 and r3.workers == 0 and r3.wall_s == 0.0


def test_missing_fmu_fails_cosim_jobs_only(tmp_path):
    jobs = [SweepJob("cosim", 2.0, 1.3, steps_per_period=64), SweepJob("timeint", 2.0, 1.3)]
    r = run_sweep(jobs, scheduler="serial", contact_fmu=tmp_path / "nope.fmu",
                  oscillator_fmu=tmp_path / "nope2.fmu")
    assert [x["status"] for x in r.rows] == ["error", "ok"]
    assert "not found" in r.rows[0]["error"] and "build-fmu" in r.rows[0]["error"]


def test_bad_arguments(tmp_path):
    with pytest.raises(FrictionInputError, match="distinct"):
        run_sweep([SweepJob("timeint", 1, 1.2)] * 2, scheduler="serial")
    with pytest.raises(FrictionInputError, match="`resume` needs"):
        run_sweep([SweepJob("timeint", 1, 1.2)], scheduler="serial", resume=True)
    with pytest.raises(FrictionInputError, match="`n_workers`"):
        run_sweep([SweepJob("timeint", 1, 1.2)], n_workers=0)
    with pytest.raises(FrictionInputError, match="`scheduler`"):
        run_sweep([SweepJob("timeint", 1, 1.2)], scheduler="localhost")
    with pytest.raises(FrictionInputError, match="SweepJob"):
        run_sweep([("timeint", 1, 1.2)], scheduler="serial")
    from oscillator.sweep import jobs as jobs_mod
    three = make_grid([1.0], [1.2, 1.3, 1.4])
    with pytest.MonkeyPatch.context() as m:
        m.setattr(jobs_mod, "MAX_JOBS", 2)
        with pytest.raises(FrictionInputError, match="`jobs` must give at most 2 jobs"):
            run_sweep(three, scheduler="serial")


def _cli(monkeypatch, capsys, argv):
    code = main(argv)
    out = capsys.readouterr().out
    return code, json.loads(out)


def test_cli_sweep_json_and_grid_file(monkeypatch, capsys, tmp_path):
    out = tmp_path / "res.csv"
    code, d = _cli(monkeypatch, capsys, ["sweep", "--normal-load", "1", "stuck", "--freq", "1.2", "1.3",
                                         "--serial", "--out", str(out), "--json"])
    assert code == 0 and d["n_jobs"] == 4 and d["n_failed"] == 0 and out.is_file()
    assert (tmp_path / "res.csv.jsonl").is_file()
    ti = time_integrate(SYSTEM, 1.0, 1.2, initial=hb_point(SYSTEM, 1.0, 1.2))
    assert d["rows"][0]["amp_x"] == ti.amp_x
    # resume: nothing to do
    code, d2 = _cli(monkeypatch, capsys, ["sweep", "--normal-load", "1", "stuck", "--freq", "1.2", "1.3",
                                          "--serial", "--out", str(out), "--resume", "--json"])
    assert d2["n_computed"] == 0 and d2["n_reused"] == 4
    grid = tmp_path / "grid.csv"
    grid.write_text("normal_load,freq_hz,mu,k_xx,tag\n2,1.25,0.4,25,mine\n3,1.25,,,\n")
    code, d3 = _cli(monkeypatch, capsys, ["sweep", "--grid", str(grid), "--serial",
                                          "--out", str(tmp_path / "g.parquet"), "--json"])
    assert code == 0 and d3["n_jobs"] == 2
    assert "mu=0.4" in d3["rows"][0]["key"] and "k=25.0,0.0,25.0" in d3["rows"][0]["key"]


def test_cli_sweep_reports_failures(monkeypatch, capsys, tmp_path):
    """A failing job: exit 1, and the one line saying how many failed and why (stderr without
    --json, ``message`` with it)."""
    argv = ["sweep", "--normal-load", "1", "--freq", "1.2", "--k", "20", "1e6", "--steps-per-period", "64",
            "--serial", "--out", str(tmp_path / "r.csv")]
    code, d = _cli(monkeypatch, capsys, argv + ["--json"])
    assert code == 1 and d["n_failed"] == 1 and not d["success"]
    assert d["failures"][0]["error"].startswith(FAILING_ERROR)
    assert d["message"].startswith(f"1 of 2 jobs failed: 1 x {FAILING_ERROR}") and "\n" not in d["message"]
    assert main(argv + ["--resume"]) == 1
    err = [ln for ln in capsys.readouterr().err.strip().splitlines()
           if not ln.startswith("sweep: ")]                 # the progress lines (not a terminal)
    assert len(err) == 1 and "1 of 2 jobs failed: 1 x FrictionInputError" in err[0]


def test_failure_summary_groups_the_reasons():
    from oscillator.sweep.runner import failure_summary
    rows = [{"error": "FrictionInputError: `contact_fmu` not found: 'x'"}] * 3 + [{"error": "A\n  b"}]
    rows += [{"error": "E" * 300}, {"error": "F"}, {"error": None}]
    msg = failure_summary(rows, 12)
    assert msg.startswith("7 of 12 jobs failed: 3 x FrictionInputError: `contact_fmu` not found: 'x'; 1 x A b; ")
    assert msg.endswith("2 other error(s)") and "E" * 117 + "..." in msg and "\n" not in msg


@pytest.mark.parametrize("argv, match", [
    (["sweep", "--freq", "1.2", "--out", "x.csv"], "--normal-load"),
    (["sweep", "--normal-load", "1", "--out", "x.csv"], "--freq"),
    (["sweep", "--normal-load", "1", "--freq", "1.2", "--out", "x.txt"], "--out"),
    (["sweep", "--normal-load", "1", "--fmin", "1.3", "--fmax", "1.2", "--out", "x.csv"], "--fmax"),
    (["sweep", "--grid", "/nonexistent.csv", "--out", "x.csv"], "--grid"),
])
def test_cli_sweep_errors(monkeypatch, capsys, argv, match):
    code = main(argv + ["--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 2 and match in d["error"]


def test_existing_scheduler_address(serial, fmus, cluster_address):  # noqa: F811
    """``scheduler="tcp://..."``: an already running cluster (the session's LocalCluster,
    reached only through its address, as a remote one would be)."""
    from distributed import Client

    addr = cluster_address
    assert addr.startswith("tcp://")
    jobs = _jobs()[-4:]                       # 2 co-simulations, the mu/k job, the failing job
    r = run_sweep(jobs, scheduler=addr, contact_fmu=fmus["contact"], oscillator_fmu=fmus["oscillator"])
    assert r.scheduler == addr and r.workers == 2
    ref = {x["key"]: x for x in serial.rows}
    for row in r.rows:
        assert row["status"] == ref[row["key"]]["status"]
        assert row["amp_x"] == ref[row["key"]]["amp_x"]
    with Client(addr) as client:              # the cluster is not shut down by the sweep
        assert len(client.scheduler_info()["workers"]) == 2


def test_unreachable_scheduler(monkeypatch):
    from oscillator.sweep import runner
    monkeypatch.setattr(runner, "CONNECT_TIMEOUT", "2s")
    with pytest.raises(FrictionInputError, match="could not be reached"):
        run_sweep([SweepJob("timeint", 1, 1.2)], scheduler="tcp://127.0.0.1:9")


@pytest.mark.skipif(not hasattr(__import__("os"), "openpty"), reason="needs a pseudo-terminal")
@pytest.mark.parametrize("json_flag", [False, True])
def test_progress_bar_on_a_terminal_json_on_stdout(tmp_path, json_flag):
    """A terminal on stderr: the live bar is drawn there, with or without ``--json`` (issue 19: long
    work is never silent); stdout keeps exactly the one JSON object."""
    import os
    import subprocess
    import sys
    m, s = os.openpty()
    argv = [sys.executable, "-m", "oscillator.cli", "sweep", "--normal-load", "1", "--freq", "1.2", "1.3",
            "--serial", "--out", str(tmp_path / "p.csv")] + (["--json"] if json_flag else [])
    p = subprocess.run(argv, stdin=s, stdout=subprocess.PIPE, stderr=s, timeout=300)
    os.close(s)
    data = b""
    while True:
        try:
            chunk = os.read(m, 65536)
        except OSError:
            break
        if not chunk:
            break
        data += chunk
    os.close(m)
    assert p.returncode == 0
    assert b"sweep [" in data and b"2/2" in data
    if json_flag:
        assert json.loads(p.stdout)["n_jobs"] == 2 and p.stdout.count(b"\n") == 1


def test_worker_killed_mid_sweep_loses_nothing(serial, fmus, tmp_path, monkeypatch):  # noqa: F811
    """SIGKILL one worker process after the first row: its nanny restarts it, Dask reruns the job it
    held, and every job still returns its row, equal to the serial run's."""
    import os
    import signal
    monkeypatch.setenv("TMPDIR", str(tmp_path))       # the killed worker's FMU copies stay there

    killed = []

    def progress(i, n, row):
        if not killed and row.get("worker"):
            pid = int(row["worker"].rsplit(":", 1)[1])
            if pid != os.getpid():
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)

    jobs = _jobs()
    r = run_sweep(jobs, n_workers=2, contact_fmu=fmus["contact"], oscillator_fmu=fmus["oscillator"],
                  progress=progress)
    assert killed
    ref = {x["key"]: x for x in serial.rows}
    assert len(r.rows) == len(jobs)
    for row in r.rows:
        assert row["status"] == ref[row["key"]]["status"], row["error"]
        assert row["amp_x"] == ref[row["key"]]["amp_x"]


# ------------------------------------------------------------------ the native FMUs
from _support.native import native_fmus  # noqa: E402, F401 (session fixture)


def test_native_fmus_on_a_cluster(native_fmus, tmp_path, monkeypatch, cluster_address):  # noqa: F811
    """``fmus="native"``: the native bytes are the ones scattered to the workers (the session's
    cluster), each cosim row records the build that ran, and the rows equal those of the
    pythonfmu build of the same sources to round-off (the same kernels; 1e-9 relative)."""
    jobs = make_grid([2.0, 20.0], [1.3], kinds=("cosim",), steps_per_period=128)
    dist = tmp_path / "dist"
    (dist / "native").mkdir(parents=True)
    for key, dest in (("contact", dist / "native"), ("oscillator", dist / "native")):
        (dest / native_fmus[key].name).write_bytes(native_fmus[key].read_bytes())
    monkeypatch.setenv("FRICTIONFMU_DIST", str(dist))     # the client's default paths: dist/native/
    nat = run_sweep(jobs, scheduler=cluster_address, fmus="native", journal=tmp_path / "j.jsonl")
    py = run_sweep(jobs, scheduler="serial", contact_fmu=native_fmus["pythonfmu_contact"],
                   oscillator_fmu=native_fmus["pythonfmu_oscillator"])
    assert nat.success and py.success and nat.fmu_build == "native" and py.fmu_build == "pythonfmu"
    assert nat.summary()["fmu_build"] == "native"
    for a, b in zip(nat.rows, py.rows):
        assert (a["fmu_build"], b["fmu_build"]) == ("native", "pythonfmu")
        assert a["steps"] == b["steps"] and a["cycles"] == b["cycles"]
        for c in ("amp_x", "amp_y", "aspect_ratio", "energy_per_cycle"):
            assert abs(a[c] - b[c]) <= 1e-9 * abs(b[c]), c
    assert {r["fmu_build"] for r in read_journal(tmp_path / "j.jsonl").values()} == {"native"}


def test_resume_recomputes_the_other_build(native_fmus, tmp_path):  # noqa: F811
    jobs = make_grid([2.0], [1.3], kinds=("cosim", "timeint"), steps_per_period=128)
    jr = tmp_path / "j.jsonl"
    py = dict(contact_fmu=native_fmus["pythonfmu_contact"], oscillator_fmu=native_fmus["pythonfmu_oscillator"])
    nat = dict(contact_fmu=native_fmus["contact"], oscillator_fmu=native_fmus["oscillator"])
    first = run_sweep(jobs, scheduler="serial", journal=jr, **py)
    assert first.n_computed == 2 and first.rows[0]["fmu_build"] == "pythonfmu"
    assert first.rows[1]["fmu_build"] is None                      # time integration: no FMU
    again = run_sweep(jobs, scheduler="serial", journal=jr, resume=True, fmus="native", **nat)
    assert again.n_computed == 1 and again.rows[0]["fmu_build"] == "native"   # the cosim job only
    same = run_sweep(jobs, scheduler="serial", journal=jr, resume=True, fmus="native", **nat)
    assert same.n_computed == 0


def test_fmus_argument_is_checked():
    with pytest.raises(FrictionInputError, match=r"`fmus` must be one of 'pythonfmu', 'native', got 'c'"):
        run_sweep([SweepJob("timeint", 1, 1.2)], scheduler="serial", fmus="c")


#: A tiny sweep on a 2-worker LocalCluster in its own process.  The scheduler is made to refuse every
#: worker heartbeat once the shutdown has begun (``retire_workers`` waits 2 s first: four heartbeats
#: of each worker at the 0.5 s interval of a small cluster), which is what the race between a
#: heartbeat and the scheduler closing its connections does now and then on a loaded machine
#: (issue 19, item 2: a 30-line ``CommClosedError`` traceback after a successful ``reproduce``).
_SHUTDOWN_SCRIPT = """
import asyncio, logging
from distributed import Scheduler
from distributed.comm.core import CommClosedError
from oscillator.sweep import SweepJob, run_sweep

state = {"closing": False}
retire, beat = Scheduler.retire_workers, Scheduler.heartbeat_worker

async def slow_retire(self, *a, **k):
    state["closing"] = True
    await asyncio.sleep(2.0)
    return await retire(self, *a, **k)

def failing_beat(self, *a, **k):
    if state["closing"]:
        raise CommClosedError("in: TCP (closed): the scheduler is shutting down")
    return beat(self, *a, **k)

if __name__ == "__main__":
    Scheduler.retire_workers, Scheduler.heartbeat_worker = slow_retire, failing_beat
    levels = {n: logging.getLogger(n).level for n in ("distributed", "distributed.worker", "tornado")}
    r = run_sweep([SweepJob("timeint", 1.0, f, steps_per_period=64) for f in (1.2, 1.3)], n_workers=2)
    after = {n: logging.getLogger(n).level for n in levels}
    print(r.success, r.workers, after == levels)
"""


def test_local_cluster_shutdown_prints_no_traceback(tmp_path):
    """A successful sweep on a LocalCluster prints no traceback, even when heartbeats fail while the
    cluster shuts down; the log levels of this process are restored after (later errors are seen)."""
    import os
    import subprocess
    import sys
    script = tmp_path / "tiny_sweep.py"
    script.write_text(_SHUTDOWN_SCRIPT)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    assert p.stdout.split() == ["True", "2", "True"]
    assert "Traceback" not in p.stderr and "CommClosedError" not in p.stderr, p.stderr[-2000:]
