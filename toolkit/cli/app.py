"""The ``slamkit`` command: subcommands over library functions, one error handler on top."""

from __future__ import annotations

import logging
import signal
import sys
from pathlib import Path
from typing import Optional

import click
import typer

from toolkit import __version__
from toolkit.cli.output import Format, render_mapping, render_records
from toolkit.datapath import resolve_data_path
from toolkit.errors import SlamkitError

app = typer.Typer(
    help="slamkit: run 2D SLAM backends on the same logs and compare them.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

FORMAT_HELP = "Output format: table (human), json, csv, md, latex."
DATA_PATH_HELP = "Folder holding the real logs (default: $SLAMKIT_DATA or ../shared/data)."


def _version(value: bool) -> None:
    if value:
        typer.echo(f"slamkit {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Show the version and exit."),
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Log debug messages."),
) -> None:
    logging.basicConfig(level=logging.DEBUG if verbose else logging.INFO,
                        format="slamkit: %(levelname)s: %(message)s", stream=sys.stderr)


@app.command()
def run(
    experiment: Path = typer.Argument(..., help="Experiment YAML file."),
    set_: list[str] = typer.Option([], "--set", help="Override a field: path=value (repeatable)."),
    data_path: Optional[Path] = typer.Option(None, "--data-path", help=DATA_PATH_HELP),
    workers: Optional[int] = typer.Option(None, "--workers", "-j", help="Worker processes."),
    fmt: Format = typer.Option(Format.table, "--format", help=FORMAT_HELP),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Show a progress bar."),
) -> None:
    """Run an experiment and print its comparison table."""
    from toolkit.config.loading import load_experiment
    from toolkit.runner.sweep import run_experiment

    exp = load_experiment(experiment, set_)
    # SIGTERM ends the sweep like Ctrl-C: workers are stopped, finished runs are kept.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    result = run_experiment(exp, resolve_data_path(data_path), workers, show_progress=progress)
    logging.getLogger("slamkit").info(
        "%d runs planned, %d executed, %d already finished, %d recovered, %d failed; results in %s",
        result.planned, result.executed, result.skipped, result.recovered, len(result.failed),
        result.output)
    _print_table(result.output, fmt, exp.name)
    for row in result.failed:
        typer.echo(f"error: run {row['dataset']} / {row['backend']} / seed {row['seed']} failed: "
                   f"{row['error']}", err=True)
    if result.failed:
        raise typer.Exit(1)


@app.command()
def table(
    results: Path = typer.Argument(..., help="Results folder (or its results.sqlite)."),
    experiment: Optional[str] = typer.Option(None, "--experiment", help="Only this experiment."),
    fmt: Format = typer.Option(Format.md, "--format", help=FORMAT_HELP),
    metrics: Optional[str] = typer.Option(
        None, "--metrics", help="Comma-separated columns for md/latex, or 'all' (default: "
        "ATE, RPE, wall time, peak memory). CSV and JSON always hold every metric."),
    stats: str = typer.Option(
        "mean", "--stats", help="md/latex cells: 'mean' (mean ± std) or 'median' (median "
        "[IQR]). CSV and JSON always hold mean, std, median and IQR."),
    baselines: bool = typer.Option(
        False, "--baselines", help="Add the known figures of data/baselines.yaml for these "
        "datasets as marked reference rows († in md/latex, row_kind in CSV/JSON)."),
    baselines_file: Optional[Path] = typer.Option(
        None, "--baselines-file", help="Another baselines file (implies --baselines)."),
) -> None:
    """Print the comparison table of a results folder: mean ± std (or median and IQR) over
    seeds, with the failed runs counted; optionally with known reference figures beside."""
    _print_table(results, fmt, experiment, metrics, stats,
                 baselines or baselines_file is not None, baselines_file)


def _print_table(results: Path, fmt: Format, experiment: str | None,
                 metrics: str | None = None, stats: str = "mean", baselines: bool = False,
                 baselines_file: Path | None = None) -> None:
    from evaluation import baselines as known
    from evaluation import table_formats as formats
    from evaluation import tables
    from toolkit.runner.store import ResultStore

    store = ResultStore(results, create=False)
    try:
        summary = tables.summarize(store.rows(experiment))
    finally:
        store.close()
    refs = None
    if baselines:
        refs = known.reference_rows(list(dict.fromkeys(r.dataset for r in summary)),
                                    baselines_file)
    if fmt is Format.json:
        typer.echo(render_mapping({"rows": formats.to_json(summary, refs)}, fmt))
    elif fmt is Format.csv:
        typer.echo(formats.to_csv(summary, refs).rstrip("\n"))
    else:
        columns = (tables.headline_metrics(summary) if metrics is None else
                   None if metrics == "all" else [m.strip() for m in metrics.split(",")])
        if refs and columns is not None:
            columns += [m for m in dict.fromkeys(r.metric for r in refs) if m not in columns]
        render = formats.to_latex if fmt is Format.latex else tables.to_markdown
        typer.echo(render(summary, columns, stats=stats, references=refs).rstrip("\n"))
        for line in known.footnotes(refs or [], baselines_file):
            typer.echo(("\n" if fmt is Format.md else "\n% ") + line)


@app.command()
def compare(
    results: Path = typer.Argument(..., help="Results folder (or its results.sqlite)."),
    metric: str = typer.Option("ate_rmse", "--metric", help="Metric to rank by (lower is "
                               "better)."),
    backends: Optional[str] = typer.Option(
        None, "--backends", help="Comma-separated backend labels (default: all with ok runs)."),
    alpha: float = typer.Option(0.05, "--alpha", help="Significance level."),
    experiment: Optional[str] = typer.Option(None, "--experiment", help="Only this experiment."),
    figure: Optional[Path] = typer.Option(
        None, "--figure", help="Write the critical-difference diagram (PNG) here."),
    fmt: Format = typer.Option(Format.md, "--format", help=FORMAT_HELP),
) -> None:
    """Rank backends across logs: Wilcoxon signed-rank for two, Friedman with average ranks
    and the Nemenyi critical difference for several (Demšar 2006)."""
    from evaluation import plots
    from evaluation.statistics import compare_backends
    from toolkit.runner.store import ResultStore

    store = ResultStore(results, create=False)
    try:
        rows = store.rows(experiment)
    finally:
        store.close()
    chosen = [b.strip() for b in backends.split(",")] if backends else None
    result = compare_backends(rows, metric, chosen, alpha)
    if figure is not None and result.critical_difference is not None:
        plots.plot_critical_difference(result.average_ranks, result.critical_difference, figure,
                                       title=f"{metric}, {len(result.datasets)} datasets")
    if fmt is Format.json:
        typer.echo(render_mapping(result.as_dict(), fmt))
        return
    typer.echo("| backend | average rank |\n|---|---:|")
    for name in sorted(result.average_ranks, key=result.average_ranks.get):
        typer.echo(f"| {name} | {result.average_ranks[name]:.2f} |")
    typer.echo(f"\n{result.message()}")
    if result.dropped:
        typer.echo(f"Left out (a backend has no ok run there): {', '.join(result.dropped)}")


@app.command()
def report(
    results: Path = typer.Argument(..., help="Results folder (or its results.sqlite)."),
    out: Optional[Path] = typer.Option(None, "--out", help="HTML file to write (default: "
                                       "<results>/report.html)."),
    data_path: Optional[Path] = typer.Option(None, "--data-path", help=DATA_PATH_HELP),
    experiment: Optional[str] = typer.Option(None, "--experiment", help="Only this experiment."),
) -> None:
    """Write one self-contained HTML report: tables, ranks, trajectories, maps, convergence,
    robustness curves and failed runs."""
    from toolkit.report import write_report

    typer.echo(str(write_report(results, out, resolve_data_path(data_path), experiment)))


@app.command()
def evaluate(
    reference: Path = typer.Argument(..., help="Reference trajectory (TUM)."),
    estimate: Path = typer.Argument(..., help="Estimated trajectory (TUM)."),
    align: str = typer.Option("se2", "--align", help="se2, sim2 or none."),
    rpe_delta: float = typer.Option(1.0, "--rpe-delta", help="RPE pair spacing."),
    rpe_unit: str = typer.Option("m", "--rpe-unit", help="RPE spacing unit: frames or m."),
    max_diff: float = typer.Option(0.01, "--max-diff", help="Max stamp difference (s)."),
    fmt: Format = typer.Option(Format.table, "--format", help=FORMAT_HELP),
) -> None:
    """ATE and RPE of one trajectory file against another (stamps associated)."""
    from toolkit.cli.commands import evaluate_files

    typer.echo(render_mapping(evaluate_files(reference, estimate, align, rpe_delta, rpe_unit,
                                             max_diff), fmt))


@app.command()
def bench(
    name: Optional[str] = typer.Argument(None, help="Benchmark name; leave out to list them."),
    params: list[str] = typer.Option(
        [], "--param", "-p", help="A benchmark argument, NAME=VALUE (VALUE read as YAML), e.g. "
        "-p log=aces -p particles=30. Repeatable."),
    fmt: Format = typer.Option(Format.table, "--format", help=FORMAT_HELP),
) -> None:
    """Run a named benchmark and print its absolute figures (and ratio to a reference)."""
    from toolkit.runner.benchmarks import all_benchmarks, get_benchmark, parse_params

    if name is None:
        typer.echo(render_records([{"name": b.name, "description": b.description}
                                   for b in sorted(all_benchmarks().values(),
                                                   key=lambda b: b.name)], fmt))
        return
    benchmark = get_benchmark(name)
    kwargs = parse_params(benchmark, params)
    typer.echo(render_mapping({"benchmark": name, **benchmark.run(**kwargs)}, fmt))


@app.command()
def plot(
    run_dir: Path = typer.Argument(..., help="A run folder under results/<exp>/runs/."),
    data_path: Optional[Path] = typer.Option(None, "--data-path", help=DATA_PATH_HELP),
    out: Optional[Path] = typer.Option(None, "--out", help="Folder for the PNGs (default: run)."),
) -> None:
    """Draw a run's trajectories over the reference, its map, and its convergence curve."""
    from toolkit.cli.commands import plot_run

    for path in plot_run(run_dir, resolve_data_path(data_path), out):
        typer.echo(str(path))


@app.command()
def validate(
    full: bool = typer.Option(False, "--full", help="Also the checks on the shared real logs."),
    only: Optional[str] = typer.Option(None, "--only", help="Only checks whose name starts "
                                       "with this, e.g. simulated/rbpf or gtsam."),
    data_path: Optional[Path] = typer.Option(None, "--data-path", help=DATA_PATH_HELP),
    fmt: Format = typer.Option(Format.table, "--format", help=FORMAT_HELP),
) -> None:
    """Check that the installed toolkit reproduces what it should: evo's ATE, gtsam's optimum
    on its pose graphs, each backend's documented accuracy on a simulated world and, with
    --full, the shared logs' dead-reckoning figures. Exit code 1 if any check fails."""
    from toolkit.runner.validate import run_checks

    checks = []
    for check in run_checks(resolve_data_path(data_path), full, only):
        checks.append(check)
        if fmt is Format.table:
            typer.echo(f"{'pass' if check.passed else 'FAIL'}  {check.name}: "
                       f"{_figure(check.measured)} (expected {check.expected}; "
                       f"{check.seconds:.1f} s){'  ' + check.detail if check.detail else ''}")
    failed = [c for c in checks if not c.passed]
    if fmt is not Format.table:
        typer.echo(render_records([c.as_dict() for c in checks], fmt))
    else:
        typer.echo(f"{len(checks) - len(failed)} of {len(checks)} checks passed")
    if failed or not checks:
        raise typer.Exit(1)


def _figure(value: float | None) -> str:
    return "—" if value is None else f"{value:.6g}"


@app.command()
def export(
    run_dir: Path = typer.Argument(..., help="A run folder under results/<exp>/runs/."),
    out: Path = typer.Option(..., "--out", "-o", help="File to write."),
    fmt: str = typer.Option("tum", "--format", help="tum, kitti or g2o (the backend's own "
                            "graph where it has one, else the trajectory as a chain)."),
    which: str = typer.Option("estimate", "--which", help="estimate or reference."),
) -> None:
    """Export a run's trajectory as TUM or KITTI, or its pose graph as g2o."""
    from toolkit.cli.commands import export_run

    typer.echo(str(export_run(run_dir, fmt, out, which)))


@app.command()
def backends(fmt: Format = typer.Option(Format.table, "--format", help=FORMAT_HELP)) -> None:
    """List the registered backends and what each needs."""
    from toolkit.cli.commands import backend_records

    typer.echo(render_records(backend_records(), fmt, ["name", "needs", "kind", "description"]))


@app.command()
def datasets(
    data_path: Optional[Path] = typer.Option(None, "--data-path", help=DATA_PATH_HELP),
    fmt: Format = typer.Option(Format.table, "--format", help=FORMAT_HELP),
) -> None:
    """List the registered datasets and simulator worlds, and whether each is available."""
    from toolkit.cli.commands import dataset_records

    records = dataset_records(resolve_data_path(data_path))
    typer.echo(render_records(records, fmt, ["name", "source", "available", "description"]))


def main() -> None:
    """Console entry point: a :class:`SlamkitError` becomes one line and exit code 1."""
    try:
        code = app(standalone_mode=False)
    except SlamkitError as exc:
        for line in str(exc).splitlines():
            typer.echo(f"error: {line}", err=True)
        sys.exit(1)
    except (FileNotFoundError, PermissionError, IsADirectoryError) as exc:
        typer.echo(f"error: {exc.filename}: {exc.strerror}", err=True)
        sys.exit(1)
    # typer >= 0.2x parses with its own copy of click, whose exceptions derive from typer's.
    except (click.exceptions.Exit, typer.Exit) as exc:
        sys.exit(exc.exit_code)
    except (click.exceptions.Abort, typer.Abort):
        typer.echo("aborted", err=True)
        sys.exit(130)
    except (click.ClickException, typer.TyperException) as exc:
        show = getattr(exc, "show", None)
        if show is None:
            typer.echo(f"error: {exc}", err=True)
        else:
            show()
        sys.exit(getattr(exc, "exit_code", 2))
    if isinstance(code, int) and code:
        sys.exit(code)


if __name__ == "__main__":
    main()
