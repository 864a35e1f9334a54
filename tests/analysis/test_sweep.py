"""Sweeps on dask.distributed: the same numbers as `response_spectrum`, resumable, errors kept.

Most tests share one LocalCluster of 2 worker *processes* (started by spawn, as `inerter
sweep` starts its own) and reach it by address, the path of `--scheduler`; the killed-run
test starts the default LocalCluster of `run_sweep` in a subprocess.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from conftest import DATA, ROOT
from inerter.errors import InputError
from inerter.motions.specs import parse_motion
from inerter.analysis.spectra import parse_design, response_spectrum
from inerter.analysis.cluster import local_cluster
from inerter.analysis.sweep import SCHEMA, load_study, read_sweep, run_from_cli, run_sweep

STUDIES = DATA / "studies"
SRC = ROOT / "src"


@pytest.fixture(scope="module")
def scheduler():
    cluster = local_cluster(workers=2)
    yield cluster.scheduler_address
    cluster.close()


def write_study(path: Path, records, designs, periods="[0.5, 1.0]", extra="") -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"records = {json.dumps(records)}\nperiods = {periods}\ndesigns = {json.dumps(designs)}\n"
                    + extra)
    return path


def tiny_at2(path: Path, scale: float, n: int = 50) -> str:
    """A short PEER-format record (n samples at 0.01 s) whose cases take ~0.3 ms."""
    a = scale * np.sin(np.arange(n) * 0.3)
    lines = ["PEER NGA STRONG MOTION DATABASE RECORD", "tiny test record", "ACCELERATION TIME SERIES IN UNITS OF G",
             f"NPTS=   {n}, DT=   .0100 SEC,"]
    lines += ["".join(f"{x:15.7E}" for x in a[i:i + 5]) for i in range(0, n, 5)]
    path.write_text("\n".join(lines) + "\n")
    return path.name


def parts(output: Path, kind: str = "part") -> list[str]:
    return sorted(p.name for p in output.glob(f"{kind}-*.parquet"))


# ------------------------------------------------------------------ numbers


def test_sweep_rows_equal_response_spectrum_called_directly(scheduler, tmp_path):
    study = load_study(STUDIES / "small.toml")
    summary = run_sweep(study, tmp_path / "out", scheduler=scheduler, progress=False)
    assert (summary.total, summary.computed, summary.skipped, summary.failed) == (4, 4, 0, 0)
    table = read_sweep(tmp_path / "out", study=study)
    assert table.num_rows == 2 * 2 * 4
    assert set(table["status"].to_pylist()) == {"ok"}
    records = [parse_motion(str(r.path) if r.path else r.label) for r in study.records]
    direct = response_spectrum(records, study.periods, designs=[parse_design(d, zeta=study.zeta) for d in study.designs])
    for name, value in direct.quantities().items():
        np.testing.assert_array_equal(table[name].to_numpy().reshape(value.shape), value)  # bitwise
    rows = table.slice(0, 4).to_pylist()
    assert [r["record"] for r in rows] == ["../RSN6_IMPVALL.I_I-ELC180-hor1.AT2"] * 4
    assert [r["design"] for r in rows] == ["inerter:sigma=1"] * 4
    assert [r["period"] for r in rows] == [0.2, 0.5, 1.0, 2.0]


def test_a_small_sweep_runs_here_without_a_cluster_and_writes_the_clusters_rows_to_the_bit(scheduler, tmp_path,
                                                                                          monkeypatch):
    import inerter.analysis.sweep as sweep

    study = load_study(STUDIES / "small.toml")
    assert study.n_cases <= sweep.SMALL_SWEEP
    run_sweep(study, tmp_path / "cluster", scheduler=scheduler, progress=False)

    def no_cluster(*args, **kwargs):
        raise AssertionError("a small sweep started a cluster")

    monkeypatch.setattr(sweep, "connect", no_cluster)
    summary = run_sweep(study, tmp_path / "here", progress=False)
    assert (summary.computed, summary.failed) == (study.n_cases, 0)
    assert read_sweep(tmp_path / "here", study=study).equals(read_sweep(tmp_path / "cluster", study=study),
                                                             check_metadata=True)
    assert run_sweep(study, tmp_path / "here", progress=False).skipped == study.n_cases  # and it resumes


def test_mujoco_engine_rows_equal_the_multibody_spectrum_and_agree_with_the_reduced_one(scheduler, tmp_path):
    path = write_study(tmp_path / "s.toml", ["ricker:ap=0.3g,Tp=0.3,t0=0.5"], ["inerter:sigma=1"],
                       periods="[0.3, 0.6]", extra='engines = ["reduced", "mujoco"]\n')
    study = load_study(path)
    assert run_sweep(study, tmp_path / "out", scheduler=scheduler, progress=False).computed == 2
    table = read_sweep(tmp_path / "out", study=study)
    assert table["engine"].to_pylist() == ["reduced"] * 2 + ["mujoco"] * 2
    sd = table["sd"].to_numpy().reshape(2, 2)
    direct = response_spectrum(parse_motion(study.records[0].label), study.periods,
                               designs=parse_design("inerter:sigma=1", zeta=study.zeta), engine="mujoco")
    np.testing.assert_array_equal(sd[1], direct.sd[0, 0])  # bitwise: the worker runs the same model
    np.testing.assert_allclose(sd[1], sd[0], rtol=1e-4)  # the multibody model against the paper's


def test_dataset_schema_carries_units():
    units = json.loads(SCHEMA.metadata[b"inerter.units"])
    assert units["period"] == "s" and units["sd"] == "m" and units["psa"] == "m/s^2"
    assert units["frame_force"] == "N" and SCHEMA.field("sa_total").metadata[b"unit"] == b"m/s^2"


def test_case_keys_are_stable_and_change_with_every_input(tmp_path):
    record = tiny_at2(tmp_path / "r.AT2", 0.1)
    path = write_study(tmp_path / "s.toml", [record, "ricker:ap=0.5g,Tp=0.5,t0=1.5"], ["bare", "inerter:sigma=1"])
    keys = [c.key for c in load_study(path).cases()]
    assert keys == [c.key for c in load_study(path).cases()] and len(set(keys)) == 4
    assert all(len(k) == 16 and set(k) <= set("0123456789abcdef") for k in keys)  # 64 bits in hex
    write_study(path, [record, "ricker:ap=0.5g,Tp=0.5,t0=1.5"], ["bare", "inerter:sigma=1"], extra="zeta = 0.02\n")
    assert not set(keys) & {c.key for c in load_study(path).cases()}
    write_study(path, [record, "ricker:ap=0.5g,Tp=0.5,t0=1.5"], ["bare", "inerter:sigma=1"], periods="[0.5, 1.1]")
    assert not set(keys) & {c.key for c in load_study(path).cases()}
    write_study(path, [record, "ricker:ap=0.5g,Tp=0.5,t0=1.5"], ["bare", "inerter:sigma=1"])
    tiny_at2(tmp_path / "r.AT2", 0.2)  # same name, other bytes: only that record's cases change
    changed = [c.key for c in load_study(path).cases()]
    assert changed[:2] != keys[:2] and changed[2:] == keys[2:]


# ------------------------------------------------------------------ resume


def test_second_run_of_a_finished_sweep_computes_nothing(scheduler, tmp_path):
    study = load_study(STUDIES / "small.toml")
    run_sweep(study, tmp_path / "out", scheduler=scheduler, progress=False)
    before = {p: (tmp_path / "out" / p).stat().st_mtime_ns for p in parts(tmp_path / "out")}
    start = time.perf_counter()
    again = run_sweep(study, tmp_path / "out", scheduler="tcp://127.0.0.1:9", progress=False)  # never contacted
    assert (again.computed, again.skipped, again.failed) == (0, 4, 0)
    assert time.perf_counter() - start < 1.0
    assert {p: (tmp_path / "out" / p).stat().st_mtime_ns for p in parts(tmp_path / "out")} == before


@pytest.mark.slow  # over 5 s on a quiet 2-core machine (measured with --durations)
def test_killed_run_resumes_computing_only_missing_cases_and_equals_a_clean_run(scheduler, tmp_path):
    records = [f"ricker:ap={0.2 + 0.05 * i:.2f}g,Tp=0.3,t0=0.5" for i in range(4)]
    designs = ["bare", "inerter:sigma=1", "pair:sigma=1", "damper:zeta_d=0.2", "flexible:sigma=1,lambda=0.02,tau=0.01",
               "pair:sigma=0.5"]
    path = write_study(tmp_path / "kill.toml", records, designs, periods='"0.2:2:4"')
    study = load_study(path)
    killed = tmp_path / "killed"
    code = ("import sys; from inerter.analysis.sweep import run_from_cli\n"
            f"sys.exit(run_from_cli({str(path)!r}, {str(killed)!r}, scheduler=None, workers=2, quiet=True))\n")
    env = {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    # its own session, so that SIGKILL reaches the client and its LocalCluster's workers at once
    proc = subprocess.Popen([sys.executable, "-c", code], env=env, start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 90
        while len(parts(killed)) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.002)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    written = parts(killed)
    assert 3 <= len(written) < study.n_cases, proc.stderr.read().decode()[-2000:]
    assert not parts(killed, "error")

    resumed = run_sweep(study, killed, scheduler=scheduler, progress=False)
    assert resumed.skipped == len(written)
    assert resumed.computed == study.n_cases - len(written) and resumed.failed == 0
    assert not [p for p in os.listdir(killed) if p.startswith(".")]  # temporary files of the killed run removed
    clean = run_sweep(study, tmp_path / "clean", scheduler=scheduler, progress=False)
    assert clean.computed == study.n_cases
    assert read_sweep(killed, study=study).equals(read_sweep(tmp_path / "clean", study=study), check_metadata=True)


# ------------------------------------------------------------------ errors


def test_failing_case_is_recorded_with_its_error_and_the_others_complete(scheduler, tmp_path):
    # sigma = 1e6 passes the study's checks, but the worker cannot size its hardware (a rack
    # force of 4.9e11 N needs a module above 100 mm): that case's rows carry the error, the
    # other case completes
    path = write_study(tmp_path / "s.toml", ["ricker:ap=0.5g,Tp=0.5,t0=1.5"], ["inerter:sigma=1", "inerter:sigma=1e6"])
    study = load_study(path)
    out = tmp_path / "out"
    summary = run_sweep(study, out, scheduler=scheduler, progress=False)
    assert (summary.computed, summary.failed) == (1, 1)
    table = read_sweep(out, study=study).to_pylist()
    good, bad = table[:2], table[2:]
    assert all(r["status"] == "ok" and r["error"] is None and r["sd"] > 0 for r in good)
    assert all(r["status"] == "error" and r["error"] and np.isnan(r["sd"]) for r in bad)
    assert bad[0]["design"] == "inerter:sigma=1e6" and len(bad[0]["error"].splitlines()) == 1
    assert len(parts(out)) == 1 and len(parts(out, "error")) == 1

    retried = run_sweep(study, out, scheduler=scheduler, progress=False)  # errors are retried by default
    assert (retried.computed, retried.skipped, retried.failed, retried.retried) == (0, 1, 1, 1)
    kept = run_sweep(study, out, scheduler="tcp://127.0.0.1:9", progress=False, keep_errors=True)
    assert (kept.computed, kept.skipped, kept.failed) == (0, 2, 0)


def test_case_that_failed_before_and_now_succeeds_replaces_its_error_rows(scheduler, tmp_path):
    study = load_study(STUDIES / "small.toml")
    out = tmp_path / "out"
    run_sweep(study, out, scheduler=scheduler, progress=False)
    key = next(study.cases()).key
    (out / f"part-{key}.parquet").rename(out / f"error-{key}.parquet")  # as if that case had failed
    summary = run_sweep(study, out, scheduler=scheduler, progress=False)
    assert (summary.computed, summary.skipped, summary.retried) == (1, 3, 1)
    assert not parts(out, "error") and len(parts(out)) == 4


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("name, words", [
    ("typo_key", ["'desings'", "did you mean 'designs'", "allowed: name, records, periods"]),
    ("empty_records", ["records = []"]),
    ("zero_period", ["periods[1] = 0", "must be > 0"]),
    ("unknown_design_key", ["designs[1]", "'sgima'", "allowed: sigma"]),
    ("missing_record", ["records[0] = 'no_such_record.AT2'", "no such file"]),
    ("mujoco_damper", ["designs[1] = 'damper:zeta_d=0.2' with engines 'mujoco'", "has no damper"]),
])
def test_bad_study_file_raises_one_line_input_error_naming_the_field(name, words):
    with pytest.raises(InputError) as info:
        load_study(STUDIES / f"{name}.toml")
    message = str(info.value)
    assert f"{name}.toml" in message and "\n" not in message
    for word in words:
        assert word in message


@pytest.mark.parametrize("periods, words", [
    ('"0:1:3"', ["periods", "0 < a <= b"]),
    ('"1:2:0"', ["periods", "n = '0'"]),
    ("[0.5, -1]", ["periods[1] = -1", "> 0"]),
    ("[]", ["periods = []"]),
    ("3", ["periods = 3"]),
])
def test_bad_periods_raise_input_error_naming_periods(tmp_path, periods, words):
    path = write_study(tmp_path / "s.toml", ["ricker:ap=0.5g,Tp=0.5,t0=1.5"], ["bare"], periods=periods)
    with pytest.raises(InputError) as info:
        load_study(path)
    for word in words:
        assert word in str(info.value)


def test_bad_values_raise_input_error_naming_the_field(tmp_path):
    cases = [
        (dict(designs=["flexible:sigma=1"]), "designs[0]"),  # lambda missing
        (dict(designs=["tmd:mu=0.1"]), "unknown kind 'tmd'"),
        (dict(designs=["bare", "bare"]), "designs[1] = 'bare': listed twice"),
        (dict(records=["ricker:ap=0.5g"]), "records[0]"),
        (dict(records="ricker:ap=0.5g,Tp=0.5,t0=1.5"), "records = "),
        (dict(extra="zeta = -0.1\n"), "zeta = -0.1: must be >= 0"),
        (dict(extra="engines = ['exact']\n"), "engines[0] = 'exact': unknown engine; allowed: reduced, mujoco"),
        (dict(extra="engines = ['mujoco', 'mujoco']\n"), "engines[1] = 'mujoco': listed twice"),
        (dict(extra="mass = 0\n"), "mass = 0"),
    ]
    for i, (change, word) in enumerate(cases):
        kw = dict(records=["ricker:ap=0.5g,Tp=0.5,t0=1.5"], designs=["bare"])
        extra = change.pop("extra", "")
        kw.update(change)
        path = write_study(tmp_path / f"s{i}.toml", kw["records"], kw["designs"], extra=extra)
        with pytest.raises(InputError) as info:
            load_study(path)
        assert word in str(info.value), (change, str(info.value))
    (tmp_path / "broken.toml").write_text("records = [\n")
    with pytest.raises(InputError, match="not valid TOML"):
        load_study(tmp_path / "broken.toml")
    with pytest.raises(InputError, match="cannot read"):
        load_study(tmp_path / "none.toml")


@pytest.mark.slow  # over 5 s on a quiet 2-core machine (measured with --durations)
def test_unreachable_scheduler_raises_input_error_within_seconds(tmp_path):
    with socket.socket() as s:  # a port that nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    study = load_study(STUDIES / "small.toml")
    start = time.perf_counter()
    with pytest.raises(InputError, match=rf"^scheduler 'tcp://127.0.0.1:{port}': cannot reach"):
        run_sweep(study, tmp_path / "out", scheduler=f"tcp://127.0.0.1:{port}", progress=False)
    assert time.perf_counter() - start < 15
    with pytest.raises(InputError, match="^scheduler 'foo://x': cannot reach"):
        run_sweep(study, tmp_path / "out", scheduler="foo://x", progress=False)
    with pytest.raises(InputError, match="^workers 2: only for the local cluster; with `scheduler` the "):
        run_sweep(study, tmp_path / "out", scheduler="tcp://127.0.0.1:9", workers=2, progress=False)
    (tmp_path / "file").write_text("")
    with pytest.raises(InputError, match="is not a directory"):
        run_sweep(study, tmp_path / "file", progress=False)


def test_run_from_cli_prints_the_summary_line(scheduler, tmp_path, capsys):
    out = tmp_path / "out"
    assert run_from_cli(STUDIES / "small.toml", out, scheduler=scheduler, workers=None, quiet=True) == 0
    assert capsys.readouterr().out == f"4 cases: 4 computed, 0 skipped (already done), 0 failed; wrote {out}\n"
    assert run_from_cli(STUDIES / "small.toml", out, scheduler=scheduler, workers=None, quiet=True) == 0
    assert capsys.readouterr().out.startswith("4 cases: 0 computed, 4 skipped (already done), 0 failed")
    with pytest.raises(InputError, match="desings"):
        run_from_cli(STUDIES / "typo_key.toml", out, scheduler=scheduler, workers=None, quiet=True)
    assert pq.read_schema(next(out.glob("part-*.parquet"))).metadata[b"inerter.version"]


# ------------------------------------------------------------------ memory


MEMORY_PROBE = textwrap.dedent("""
    import gc, json, resource, sys, tracemalloc
    from pathlib import Path
    import inerter.analysis.sweep as sweep

    address, tmp, specs = sys.argv[1], Path(sys.argv[2]), json.loads(sys.argv[3])
    # ru_maxrss survives fork + exec (the parent's peak); reset this process's own mark
    Path("/proc/self/clear_refs").write_text("5")
    peaks = {}
    for name, records, designs in specs:
        path = tmp / name / "study.toml"
        path.parent.mkdir()
        path.write_text(f"records = {json.dumps(records)}\\nperiods = [0.5]\\ndesigns = {json.dumps(designs)}\\n")
        for r in records:
            (path.parent / r).write_bytes((tmp / "tiny.AT2").read_bytes())
        study = sweep.load_study(path)
        gc.collect()
        tracemalloc.start()
        summary = sweep.run_sweep(study, path.parent / "out", scheduler=address, progress=False)
        peaks[summary.computed] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    hwm = next(l for l in Path("/proc/self/status").read_text().splitlines() if l.startswith("VmHWM:"))
    print(json.dumps({"peaks": peaks, "maxrss": int(hwm.split()[1]) * 1024}))
""")


@pytest.mark.slow
def test_client_memory_stays_flat_from_200_to_1000_cases(scheduler, tmp_path):
    # The client runs in a subprocess (against the shared cluster) so that its peaks are its
    # own. dask keeps the last `low-level-log-length` (1000) messages of a comm for debugging:
    # bounded, but at 1000 cases not yet full; shrunk here so that any growth of ours shows.
    tiny_at2(tmp_path / "tiny.AT2", 0.1)
    designs = [f"inerter:sigma={0.1 + 0.01 * j:.2f}" for j in range(20)]
    specs = [["warm", ["w0.AT2"], designs[:5]],
             ["small", [f"a{i}.AT2" for i in range(10)], designs],
             ["large", [f"b{i}.AT2" for i in range(50)], designs]]
    env = {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
           "DASK_DISTRIBUTED__ADMIN__LOW_LEVEL_LOG_LENGTH": "20"}
    done = subprocess.run([sys.executable, "-c", MEMORY_PROBE, scheduler, str(tmp_path), json.dumps(specs)],
                          env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    report = json.loads(done.stdout.splitlines()[-1])
    small, large = report["peaks"]["200"], report["peaks"]["1000"]
    print(f"client: traced peak {small / 2**20:.2f} MiB (200 cases), {large / 2**20:.2f} MiB (1000 cases); "
          f"peak RSS {report['maxrss'] / 2**20:.0f} MiB")
    # 800 more cases. A client that kept each result would add 1.8 MiB; flat runs spread by
    # 0.03-0.56 MiB (measured over six runs, in the clean clone too: when dask's comms'
    # garbage and its bounded logs happen to peak), so the bound sits between the two.
    assert large < small + 1.0 * 2**20
    assert report["maxrss"] < 2**30
    assert len(list((tmp_path / "large" / "out").glob("part-*.parquet"))) == 1000


def test_a_local_cluster_leaves_this_processs_environment_as_it_was_and_its_kernels_running():
    # dask's nanny writes the workers' environment (NUMBA_NUM_THREADS = cores / workers)
    # into the calling process's own: a RotD spectrum after a sweep then failed with
    # "Cannot set NUMBA_NUM_THREADS to a different value once the threads have been launched"
    import dask

    keys = sorted({"NUMBA_NUM_THREADS", *dask.config.get("distributed.nanny.pre-spawn-environ", {})})
    before = {key: os.environ.get(key) for key in keys}
    cluster = local_cluster(workers=2)
    try:
        assert {key: os.environ.get(key) for key in keys} == before, keys
    finally:
        cluster.close()
    code = ("import os; from inerter.analysis.cluster import local_cluster; "
            "c = local_cluster(workers=2); c.close(); "
            "import numpy as np, inerter; "
            "r = inerter.bundled_record('RSN6_IMPVALL.I_I-ELC180-hor1.AT2'); "
            "s = inerter.rotd_spectrum(r, r, np.array([0.5, 1.0]), designs=[inerter.parse_design('bare')]); "
            "print(os.environ.get('NUMBA_NUM_THREADS'), s.psa.shape)")
    env = {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    env.pop("NUMBA_NUM_THREADS", None)
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split()[0] == "None"
