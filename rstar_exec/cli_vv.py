"""`rstar vv run CAMPAIGN`: Monte-Carlo V&V of the traverse loop, with a report.

Exit 0 when every bound holds (an expected failure demonstrated counts as holding); 1 when
a bound is violated, or nothing was run: the campaign is refused (located diagnostics),
``--out`` already exists, the Dask scheduler cannot be reached, no worker joined it within
``--wait-workers`` seconds, or its workers run other package versions; 2 for a usage
error (e.g. a ``--scheduler`` that is not a Dask address). Nothing is written unless the
campaign ran.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import TYPE_CHECKING

import click

from rstar_exec.cli_options import (
    CONNECT_TIMEOUT_OPTION,
    SCHEDULER_OPTION,
    WAIT_WORKERS_OPTION,
    check_cluster_options,
    scheduler_errors,
)

if TYPE_CHECKING:  # vv imports numpy: keep `rstar --help` fast
    from vv.bounds import BoundResult
    from vv.campaign import LoadedCampaign


def _default_out(name: str) -> Path:
    """Return the first free of vv-out/NAME, vv-out/NAME-2, ... (never an existing path)."""
    base = Path("vv-out") / name
    k = 1
    while (candidate := base if k == 1 else base.with_name(f"{name}-{k}")).exists() or (
        candidate.is_symlink()
    ):
        k += 1
    return candidate


def _verdict_line(b: BoundResult) -> str:
    """Return a bound's verdict line: status, runs violating it, its figure with a unit."""
    from vv.bounds import figure_name, figure_unit
    from vv.page import plain

    bad = sum(v.violating_runs for v in b.cells)
    runs = sum(v.runs for v in b.cells)
    line = (
        f"{b.status:>16}  {b.bound.name} ({b.bound.kind}, expect {b.bound.expect}): "
        f"{bad:,} of {runs:,} runs violate it"
    )
    worst = [v.worst for v in b.cells if v.worst is not None]
    unit = figure_unit(b.bound)
    if worst and unit:
        value = max(worst)
        if b.bound.kind == "envelope" and value <= 0:
            line += f"; every run stayed inside, the closest {plain(-value, unit)} from its edge"
        else:
            line += f"; {figure_name(b.bound)} {plain(value, unit)}"
    return line


@click.group(name="vv")
def vv() -> None:
    """Verification and validation: Monte-Carlo campaigns under injected noise."""


@vv.command(name="run")
@click.argument("campaign")
@click.option(
    "--runs",
    type=click.IntRange(1, 10_000_000),
    default=None,
    help="Runs per (policy, noise level) cell, instead of the campaign's.",
)
@click.option(
    "--workers",
    type=click.IntRange(1, 256),
    default=None,
    help="Local worker processes (default: the CPU count; 1 runs in-process).",
)
@SCHEDULER_OPTION
@WAIT_WORKERS_OPTION
@CONNECT_TIMEOUT_OPTION
@click.option(
    "--plant",
    type=click.Choice(["surrogate", "pybullet"]),
    default=None,
    help="Plant to run on, instead of the campaign's (pybullet: the plain loop, "
    "one run at a time; keep --runs small).",
)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(),
    default=None,
    help="Report directory, created fresh: an existing path is refused "
    "(default: vv-out/<campaign name>, or <name>-2, -3, ... if taken).",
)
@click.option("--quiet", is_flag=True, help="No progress bar.")
@click.option(
    "--yes",
    "allow_large",
    is_flag=True,
    help="Run a campaign above the work limits (run-steps, simulated seconds, report "
    "size) anyway; the hard ceilings still apply.",
)
def run(
    campaign: str,
    runs: int | None,
    workers: int | None,
    scheduler: str | None,
    wait_workers: float,
    connect_timeout: float,
    plant: str | None,
    out_dir: str | None,
    quiet: bool,
    allow_large: bool,
) -> int:
    """Run CAMPAIGN (a shipped name such as fig8-noise, or a path) and write its report.

    Writes report.json, report.html and the PNGs, and prints the bound verdicts.
    """
    from rstar_exec.progress import LineProgress
    from vv.campaign import MAX_TRAVERSES, load_campaign
    from vv.report import refuse_existing, write_report
    from vv.runner import run_campaign

    loaded = load_campaign(campaign)  # InputError -> located diagnostics, exit 1
    cells = len(loaded.campaign.policies) * len(loaded.campaign.noise_levels)
    if runs is not None and runs * cells > MAX_TRAVERSES:
        raise click.UsageError(f"--runs {runs} x {cells} cells exceeds {MAX_TRAVERSES:,} traverses")
    check_cluster_options(scheduler, workers)
    out = refuse_existing(out_dir) if out_dir else _default_out(loaded.campaign.campaign)
    _check_work(loaded, runs, plant, allow_large)
    started = time.perf_counter()
    shown = LineProgress()

    def chunk_done(done: int, total: int) -> None:
        took = time.perf_counter() - started
        shown(f"vv: {done}/{total} chunks done, {took:,.0f} s")

    with scheduler_errors(scheduler):
        with shown:
            result = run_campaign(
                loaded,
                runs=runs,
                workers=workers,
                scheduler=scheduler,
                plant=plant,
                progress=None if quiet else chunk_done,
                wait_workers_s=wait_workers,
                connect_timeout_s=connect_timeout,
            )
    elapsed = time.perf_counter() - started
    written = write_report(result, out)
    click.echo(
        f"{loaded.campaign.campaign}: {result.campaign.runs} runs x {cells} cells in "
        f"{elapsed:.1f} s ({result.campaign.runs * cells / max(elapsed, 1e-9):,.1f} "
        f"runs/s)",
        err=True,
    )
    for b in result.bounds:
        click.echo(_verdict_line(b))
    click.echo(f"report: {written[-1]}")
    return 0 if result.passed else 1


def _check_work(
    loaded: LoadedCampaign, runs: int | None, plant: str | None, allow_large: bool
) -> None:
    """Print the work estimate; refuse work above the limits (located, nothing written)."""
    from rstar_exec.errors import InputError
    from rstar_exec.yamlio import load_file
    from vv.budget import estimate, work_diagnostics
    from vv.worlds import shipped_graph

    update = {k: v for k, v in (("runs", runs), ("plant", plant)) if v is not None}
    work = estimate(loaded.campaign.model_copy(update=update), shipped_graph())
    click.echo(work.line(), err=True)
    given = f"--runs {runs:,}" if runs is not None else ""
    problems = work_diagnostics(
        work, load_file(loaded.path), allow_large=allow_large, runs_from=given
    )
    if problems:
        raise InputError(problems)


@vv.command(name="selectors")
@click.argument("campaign")
@click.option(
    "--out",
    "out_dir",
    type=click.Path(),
    default=None,
    help="Campaign folder, created fresh: an existing path is refused "
    "(default: vv-out/<campaign name>, or <name>-2, ... if taken).",
)
@click.option(
    "--workers",
    type=click.IntRange(1, 64),
    default=1,
    show_default=True,
    help="Executive runs at a time (each a PyBullet subprocess).",
)
@click.option("--yes", "allow_large", is_flag=True, help="Run above the work limit anyway.")
def selectors(campaign: str, out_dir: str | None, workers: int, allow_large: bool) -> int:
    """Fly the executive with each mode selector over CAMPAIGN's scenarios and noise cells.

    RSTAR, LEARNED and GUARDED fly one TRAVERSE over each course (after a SELECTOR_SET
    naming the campaign's product), MANUAL the expert's manual sequence. Writes
    runs/<scenario>/<selector>/<noise>/seed-<n>/ (the scenario variant and sequence flown,
    the executive's outputs, record.json), report.json, report.html and the PNGs; prints
    the bound verdicts. Exit 0 every bound holds or is vacuous; 1 a bound is violated, the
    campaign refused (located) or --out exists; a crashed run is recorded, not fatal.
    """
    from rstar_exec.errors import InputError
    from rstar_exec.progress import LineProgress
    from vv.report import refuse_existing
    from vv.selector_campaign import estimate, load_selector_campaign, work_diagnostics

    loaded = load_selector_campaign(campaign)
    work = estimate(loaded)
    click.echo(work.line(), err=True)
    problems = work_diagnostics(work, loaded, allow_large=allow_large)
    if problems:
        raise InputError(problems)
    out = refuse_existing(out_dir) if out_dir else _default_out(loaded.campaign.campaign)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.mkdir(mode=0o755)
    from vv.selector_report import report_for, write_report
    from vv.selector_runs import run_campaign

    started = time.perf_counter()
    with LineProgress() as shown:

        def done(k: int, n: int, rec: dict) -> None:
            took = time.perf_counter() - started
            shown(
                f"selectors: {k}/{n} runs done, {took:,.0f} s ({rec['selector']} "
                f"{rec['noise']} seed {rec['seed']}: {rec.get('status')})"
            )

        records = run_campaign(loaded, out, workers=workers, progress=done)
    report = report_for(loaded, records, time.perf_counter() - started)
    written = write_report(out, report)
    for b in report["bounds"]:
        click.echo(
            f"{b['status']:>9}  {b['name']}: {b['judged']} judged, {len(b['violations'])} violating"
        )
    click.echo(f"report: {written[-1]}")
    return 1 if any(b["status"] == "violated" for b in report["bounds"]) else 0


COMMANDS: list[click.Command] = [vv]
