"""End-to-end tests of the ``slamkit`` command, run as a user runs it (subprocess)."""

import csv
import io
import json
import os

import pytest
from helpers import slamkit, write_experiment, write_raw_carmen

SIM = "{name: sim, source: simulated, world: office-loop, seed: 2}"


def _one_line_error(proc, *fragments):
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    errors = [l for l in proc.stderr.splitlines() if l.startswith("error: ")]
    assert len(errors) == 1, proc.stderr
    for fragment in fragments:
        assert fragment in errors[0], errors[0]
    return errors[0]


def test_run_in_worker_processes_then_table_formats(tmp_path):
    exp = write_experiment(tmp_path, f"""
        name: smoke
        seeds: [0, 1]
        workers: 2
        datasets: [{SIM}, w100]
        backends: [odometry]
    """)
    proc = slamkit("run", str(exp), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    assert "| sim | odometry |" in proc.stdout and "n/a" in proc.stdout
    out = tmp_path / "out"
    table = slamkit("table", str(out), "--format", "csv")
    rows = list(csv.DictReader(io.StringIO(table.stdout)))
    for column in ("dataset", "backend", "n_runs", "ate_rmse_mean", "ate_rmse_std", "wall_s_mean",
                   "peak_rss_mb_mean"):
        assert column in rows[0]
    sim = next(r for r in rows if r["dataset"] == "sim")
    assert int(sim["n_runs"]) == 2 and float(sim["ate_rmse_mean"]) > 0.05
    assert float(sim["peak_rss_mb_mean"]) > 10  # measured in the worker process
    latex = slamkit("table", str(out), "--format", "latex").stdout
    assert r"\toprule" in latex and r"\bottomrule" in latex
    data = json.loads(slamkit("table", str(out), "--format", "json").stdout)
    assert {r["dataset"] for r in data["rows"]} == {"sim", "w100"}
    sim_json = next(r for r in data["rows"] if r["dataset"] == "sim")
    assert sim_json["ate_rmse_median"] == pytest.approx(sim_json["ate_rmse_mean"])  # no seed use
    assert sim_json["ate_rmse_iqr"] == pytest.approx(0.0)
    median = slamkit("table", str(out), "--stats", "median", "--metrics", "ate_rmse").stdout
    assert "[IQR 0.000]" in median and "| sim | odometry | 2 |" in median
    known = tmp_path / "baselines.yaml"
    known.write_text("lit: {citation: A. Author 2020, metric: ATE m, compare_with: ate_rmse, "
                     "reference: r, conditions: c, verified: false, quoted_from: q,\n"
                     "      rows: [{dataset: sim, method: theirs, mean: 0.25}]}\n")
    marked = slamkit("table", str(out), "--baselines-file", str(known), "--metrics", "ate_rmse")
    assert "| sim | † theirs [lit] | ref | 0.250 |" in marked.stdout, marked.stderr
    assert "† [lit] A. Author 2020" in marked.stdout


def test_external_backend_through_entry_point_is_deterministic(tmp_path):
    exp = write_experiment(tmp_path, f"""
        name: plugin
        seeds: [0, 1]
        datasets: [{SIM}]
        backends: [{{name: plugin-noisy-odometry, params: {{sigma: 0.02}}}}]
    """)
    listed = slamkit("backends", "--format", "json", plugins=True)
    assert "plugin-noisy-odometry" in {b["name"] for b in json.loads(listed.stdout)}
    first = slamkit("run", str(exp), "--no-progress", plugins=True)
    assert first.returncode == 0, first.stderr
    second = slamkit("run", str(exp), "--no-progress", "--set", f"output={tmp_path / 'again'}",
                     plugins=True)
    assert second.returncode == 0, second.stderr

    def ates(folder):
        out = json.loads(slamkit("table", str(folder), "--format", "json").stdout)["rows"][0]
        return out["ate_rmse_mean"], out["ate_rmse_std"]

    mean_a, std_a = ates(tmp_path / "out")
    mean_b, std_b = ates(tmp_path / "again")
    assert (mean_a, std_a) == (mean_b, std_b)  # same seeds, same numbers
    assert std_a > 0  # different seeds, different numbers


def test_crashing_and_hanging_runs_are_recorded_and_the_sweep_goes_on(tmp_path):
    raw = write_raw_carmen(tmp_path / "raw.log")
    exp = write_experiment(tmp_path, f"""
        name: crash
        workers: 2
        limits: {{timeout_s: 3}}
        datasets: [{{name: sim, source: carmen, path: {raw}}}]
        backends:
          - {{name: plugin-misbehave, label: raises, params: {{mode: raise}}}}
          - {{name: plugin-misbehave, label: killed, params: {{mode: kill}}}}
          - {{name: plugin-misbehave, label: hangs, params: {{mode: ok, seconds: 60}}}}
          - odometry
          - plugin-needs-landmarks
    """)
    proc = slamkit("run", str(exp), "--no-progress", "--format", "json", plugins=True)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    rows = {r["backend"]: r for r in json.loads(proc.stdout)["rows"]}
    assert rows["odometry"]["n_runs"] == 1
    assert rows["raises"]["n_failed"] == 1 and "deliberate failure" in rows["raises"]["reason"]
    assert rows["killed"]["n_failed"] == 1 and "signal 9" in rows["killed"]["reason"]
    assert rows["hangs"]["n_failed"] == 1 and "timed out" in rows["hangs"]["reason"]
    assert rows["plugin-needs-landmarks"]["n_not_applicable"] == 1
    assert "landmarks" in rows["plugin-needs-landmarks"]["reason"]
    assert proc.stderr.count("error: run sim") == 3


@pytest.mark.parametrize(
    "body, fragments",
    [
        ("name: t\ndatasets: [office-loop]\nbackends: [odometri]\n",
         ["exp.yaml:3", "backends[0].name", "did you mean 'odometry'"]),
        ("name: t\ndatasets: [office-loop]\nbackends: [odometry]\nseedz: [1]\n",
         ["exp.yaml:4", "seedz", "did you mean 'seeds'"]),
        ("name: t\ndatasets: [ofice-loop]\nbackends: [odometry]\n",
         ["datasets[0].name", "did you mean 'office-loop'"]),
    ],
)
def test_bad_experiment_files_give_one_line_errors(tmp_path, body, fragments):
    path = tmp_path / "exp.yaml"
    path.write_text(body)
    _one_line_error(slamkit("run", str(path)), *fragments)


@pytest.mark.parametrize(
    "content, fragment",
    [
        ("FLASER 3 1.0 2.0 3.0 0 0 0 0 0 0 1.0 host\n", ":1:"),
        ("FLASER 3 1.0 abc 3.0 0 0 0 0 0 0 1.0 host 1.0\n", ":1:"),
        ("", "bad.log"),
    ],
    ids=["truncated-line", "non-numeric-range", "empty-file"],
)
def test_bad_carmen_logs_fail_the_run_with_file_and_line(tmp_path, content, fragment):
    bad = tmp_path / "bad.log"
    bad.write_text(content)
    exp = write_experiment(tmp_path, f"""
        name: t
        workers: 0
        datasets: [{{name: bad, source: carmen, path: {bad}}}]
        backends: [odometry]
    """)
    line = _one_line_error(slamkit("run", str(exp), "--no-progress"), "bad.log", fragment)
    assert "LogFormatError" in line


def test_missing_registered_log_under_ci_is_an_error(tmp_path):
    exp = write_experiment(tmp_path, """
        name: t
        datasets: [{name: intel, when_available: true}]
        backends: [odometry]
    """)
    env = {**os.environ, "CI": "true"}
    proc = slamkit("run", str(exp), "--data-path", str(tmp_path / "nowhere"), env=env)
    _one_line_error(proc, "intel", "not found")
    env["CI"] = "false"
    proc = slamkit("run", str(exp), "--data-path", str(tmp_path / "nowhere"), env=env)
    assert "skipping dataset 'intel'" in proc.stderr


def test_evaluate_two_tum_files(tmp_path):
    exp = write_experiment(tmp_path, f"""
        name: ev
        workers: 0
        datasets: [{SIM}]
        backends: [odometry]
    """)
    assert slamkit("run", str(exp), "--no-progress").returncode == 0
    folder = next((tmp_path / "out" / "runs" / "sim" / "odometry").iterdir())
    proc = slamkit("evaluate", str(folder / "reference.tum"), str(folder / "trajectory.tum"),
                   "--format", "json")
    result = json.loads(proc.stdout)
    stored = json.loads((folder / "metrics.json").read_text())
    assert result["ate_rmse"] == pytest.approx(stored["ate_rmse"], rel=1e-6)
    _one_line_error(slamkit("evaluate", str(folder / "nope.tum"), str(folder / "trajectory.tum")),
                    "nope.tum")


def test_bench_ate_json_and_unknown_benchmark():
    proc = slamkit("bench", "ate", "--format", "json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["ms_100k_poses"] > 0 and data["n_poses"] == 100_000
    _one_line_error(slamkit("bench", "atee"), "did you mean 'ate'")


def test_bench_takes_parameters_and_lists_benchmarks():
    proc = slamkit("bench", "ate", "-p", "n_poses=2000", "-p", "repeats=2", "--format", "json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["n_poses"] == 2000
    _one_line_error(slamkit("bench", "ate", "-p", "n_pose=5"), "did you mean 'n_poses'")
    _one_line_error(slamkit("bench", "ate", "-p", "n_poses"), "not NAME=VALUE")
    listed = {d["name"] for d in json.loads(slamkit("bench", "--format", "json").stdout)}
    assert {"ate", "fitness", "scanmatch", "pso-ga", "kiss-icp"} <= listed


@pytest.mark.parametrize("args, message", [
    (("run", "x.yaml", "--dry-run"), "No such option: --dry-run"),
    (("run",), "Missing argument"),
    (("bogus",), "No such command 'bogus'"),
    (("run", "x.yaml", "-j", "two"), "Invalid value for '--workers'"),
])
def test_usage_errors_print_the_usage_not_a_traceback(args, message):
    proc = slamkit(*args)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    assert message in proc.stderr and "Usage: slamkit" in proc.stderr


def test_version_and_listings():
    assert slamkit("--version").stdout.startswith("slamkit ")
    names = {d["name"] for d in json.loads(slamkit("datasets", "--format", "json").stdout)}
    assert {"office-loop", "long-corridor", "intel", "w100"} <= names


def test_sigkill_mid_sweep_then_rerun_loses_nothing_and_duplicates_nothing(tmp_path):
    import signal
    import sqlite3
    import subprocess
    import time

    from helpers import PLUGINS

    exp = write_experiment(tmp_path, f"""
        name: kill
        seeds: [0, 1, 2, 3, 4, 5, 6, 7]
        workers: 1
        datasets: [{SIM}]
        backends: [{{name: plugin-misbehave, params: {{mode: ok, seconds: 0.5}}}}]
    """)
    env = {**os.environ, "PYTHONPATH": str(PLUGINS)}
    exe = os.path.join(os.path.dirname(os.sys.executable), "slamkit")
    sweep = subprocess.Popen([exe, "run", str(exp), "--no-progress"], env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True)
    db_path = tmp_path / "out" / "results.sqlite"
    deadline = time.monotonic() + 120
    before = []
    while time.monotonic() < deadline and len(before) < 2:
        time.sleep(0.2)
        if db_path.exists():
            with sqlite3.connect(db_path) as db:
                before = db.execute("SELECT seed, finished_at FROM runs").fetchall()
    os.killpg(sweep.pid, signal.SIGKILL)
    sweep.wait()
    assert 2 <= len(before) < 8, "the sweep should have been killed part-way"

    proc = slamkit("run", str(exp), "--no-progress", plugins=True)
    assert proc.returncode == 0, proc.stderr
    with sqlite3.connect(db_path) as db:
        after = dict(db.execute("SELECT seed, finished_at FROM runs").fetchall())
        count = db.execute("SELECT COUNT(*) FROM runs WHERE status = 'ok'").fetchone()[0]
    assert count == 8 and sorted(after) == list(range(8))
    for seed, finished_at in before:
        assert after[seed] == finished_at  # finished results were not redone or overwritten
    assert not list((tmp_path / "out").glob("runs/*/*/.*.tmp-*"))


def test_plot_draws_trajectories_map_and_convergence(tmp_path):
    exp = write_experiment(tmp_path, f"""
        name: plot
        workers: 0
        datasets: [{SIM}]
        backends: [{{name: duckett-ga, params: {{population_size: 6, generations: 3}}}}]
    """)
    assert slamkit("run", str(exp), "--no-progress").returncode == 0
    folder = next((tmp_path / "out" / "runs" / "sim" / "duckett-ga").iterdir())
    proc = slamkit("plot", str(folder), "--out", str(tmp_path / "figs"))
    assert proc.returncode == 0, proc.stderr
    for name in ("trajectories.png", "map.png", "convergence.png"):
        png = tmp_path / "figs" / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert (tmp_path / "figs" / "map.pgm").read_bytes()[:2] == b"P5"
    assert "resolution: 0.1" in (tmp_path / "figs" / "map.yaml").read_text()
    _one_line_error(slamkit("plot", str(tmp_path)), "not a finished run folder")


def test_workers_of_a_killed_sweep_stop_by_themselves(tmp_path):
    import signal
    import subprocess
    import time

    from helpers import PLUGINS

    pid_file = tmp_path / "worker.pid"
    exp = write_experiment(tmp_path, f"""
        name: orphan
        workers: 1
        datasets: [{SIM}]
        backends: [{{name: plugin-misbehave, params: {{mode: ok, seconds: 60, pid_file: {pid_file}}}}}]
    """)
    exe = os.path.join(os.path.dirname(os.sys.executable), "slamkit")
    sweep = subprocess.Popen([exe, "run", str(exp), "--no-progress"],
                             env={**os.environ, "PYTHONPATH": str(PLUGINS)},
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while not pid_file.exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    worker = int(pid_file.read_text())
    os.kill(sweep.pid, signal.SIGKILL)  # the sweep alone, not its process group
    sweep.wait()
    deadline = time.monotonic() + 10
    alive = True
    while alive and time.monotonic() < deadline:
        time.sleep(0.2)
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            alive = False
    assert not alive, "the worker outlived its sweep"


def test_compare_ranks_backends_and_draws_the_cd_diagram(tmp_path):
    from toolkit.runner.store import ResultStore

    store = ResultStore(tmp_path / "res")
    for i in range(8):
        for j, (backend, ate) in enumerate((("good", 0.1), ("fair", 0.5), ("poor", 1.0))):
            store.record({"experiment": "e", "dataset": f"d{i}", "backend": backend, "seed": 0,
                          "config_hash": "h", "status": "ok", "metrics": {"ate_rmse": ate + i},
                          "started_at": f"2026-01-01T00:00:{i}{j}", "finished_at": "x",
                          "run_dir": "r"})
    store.close()
    figure = tmp_path / "cd.png"
    proc = slamkit("compare", str(tmp_path / "res"), "--figure", str(figure))
    assert proc.returncode == 0, proc.stderr
    assert "| good | 1.00 |" in proc.stdout and "significant at α = 0.05" in proc.stdout
    assert figure.stat().st_size > 1000
    data = json.loads(slamkit("compare", str(tmp_path / "res"), "--backends", "good,fair",
                              "--format", "json").stdout)
    assert data["test"] == "wilcoxon" and data["significant"] and data["p_value"] < 0.05
    bad = slamkit("compare", str(tmp_path / "res"), "--backends", "good")
    assert bad.returncode == 1 and "two or more backends" in bad.stderr
