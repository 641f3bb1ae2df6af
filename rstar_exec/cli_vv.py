"""`rstar vv run CAMPAIGN`: Monte-Carlo V&V of the traverse loop, with a report.

Exit 0 when every bound holds (an expected failure demonstrated counts as holding), 1 when
a bound is violated or the campaign is refused (located diagnostics, nothing written).
"""

from __future__ import annotations

import os
import time

import click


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
@click.option(
    "--scheduler",
    metavar="ADDRESS",
    default=None,
    help="Run on the Dask cluster whose scheduler is at ADDRESS (tcp://host:port).",
)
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
    type=click.Path(file_okay=False),
    default=None,
    help="Report directory (default: vv-out/<campaign name>).",
)
@click.option("--quiet", is_flag=True, help="No progress bar.")
def run(
    campaign: str,
    runs: int | None,
    workers: int | None,
    scheduler: str | None,
    plant: str | None,
    out_dir: str | None,
    quiet: bool,
) -> int:
    """Run CAMPAIGN (a shipped name such as fig8-noise, or a path) and write its report.

    Writes report.json, report.html and the PNGs, and prints the bound verdicts.
    """
    from rstar_exec.progress import LineProgress
    from vv.campaign import MAX_TRAVERSES, load_campaign
    from vv.report import write_report
    from vv.runner import run_campaign

    loaded = load_campaign(campaign)  # InputError -> located diagnostics, exit 1
    cells = len(loaded.campaign.policies) * len(loaded.campaign.noise_levels)
    if runs is not None and runs * cells > MAX_TRAVERSES:
        raise click.UsageError(f"--runs {runs} x {cells} cells exceeds {MAX_TRAVERSES:,} traverses")
    if scheduler is not None and workers is not None:
        raise click.UsageError("--workers applies to local processes; not with --scheduler")
    out = out_dir or f"vv-out/{loaded.campaign.campaign}"
    if os.path.exists(out) and not os.path.isdir(out):
        raise click.UsageError(f"--out {out} exists and is not a directory")
    started = time.perf_counter()
    shown = LineProgress()

    def chunk_done(done: int, total: int) -> None:
        took = time.perf_counter() - started
        shown(f"vv: {done}/{total} chunks done, {took:,.0f} s")

    try:
        with shown:
            result = run_campaign(
                loaded,
                runs=runs,
                workers=workers,
                scheduler=scheduler,
                plant=plant,
                progress=None if quiet else chunk_done,
            )
    except OSError as exc:
        if scheduler is not None:
            raise click.ClickException(
                f"cannot reach the Dask scheduler {scheduler}: {exc}"
            ) from exc
        raise
    elapsed = time.perf_counter() - started
    written = write_report(result, out)
    click.echo(
        f"{loaded.campaign.campaign}: {result.campaign.runs} runs x {cells} cells in "
        f"{elapsed:.1f} s ({result.campaign.runs * cells / max(elapsed, 1e-9):,.1f} "
        f"runs/s)",
        err=True,
    )
    for b in result.bounds:
        worst = [v.worst for v in b.cells if v.worst is not None]
        bad = sum(v.violating_runs for v in b.cells)
        click.echo(
            f"{b.status:>16}  {b.bound.name} ({b.bound.kind}, expect {b.bound.expect}):"
            f" {bad} violating runs" + (f", worst {max(worst):.4g}" if worst else "")
        )
    click.echo(f"report: {written[-1]}")
    return 0 if result.passed else 1


COMMANDS: list[click.Command] = [vv]
