"""The data side of `rstar learn` (seed 000): the expert's manual sequence and collection.

The ``learn`` group lives in ``cli_learn.py``, which adds these two commands to it.

- ``rstar learn manual-sequence SCENARIO --out FILE``: the expert's plan over a scenario
  as an uplinkable manual sequence. Exit 0 written; 1 the scenario or the expert's rules
  are refused (located), or FILE exists without ``--force``; 2 a usage error.
- ``rstar learn collect --out DIR``: episodes on PyBullet over the training scenarios
  (expert, perturbed expert, autonomous with ``--model``), one file per episode; a rerun
  with the same settings continues. Exit 0 done; 1 refused (located: another collection
  in DIR, a corrupt episode file, an unreachable or empty Dask cluster); 2 usage.
"""

from __future__ import annotations

import time
from pathlib import Path

import click

from rstar_exec.cli_options import (
    CONNECT_TIMEOUT_OPTION,
    GRAPH_OPTION,
    SCHEDULER_OPTION,
    WAIT_WORKERS_OPTION,
    check_cluster_options,
    scheduler_errors,
)


@click.command(name="manual-sequence")
@click.argument("scenario")
@click.option("--out", "out_path", type=click.Path(), required=True, help="Sequence YAML to write.")
@click.option("--sol", type=click.IntRange(0, 1_000_000), default=100, show_default=True)
@click.option("--force", is_flag=True, help="Replace FILE if it exists.")
@GRAPH_OPTION
def manual_sequence(
    scenario: str, out_path: str, sol: int, force: bool, graph_path: str | None
) -> None:
    """Write the expert's manual control of SCENARIO (a shipped name or a path) to --out."""
    from rstar_exec.atomicfile import write_atomic
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.learn.expert import plan_course
    from rstar_exec.learn.manual_sequence import manual_sequence_text
    from rstar_exec.sim.scenario import load_scenario

    out = Path(out_path)
    if (out.exists() or out.is_symlink()) and not force:
        raise click.ClickException(f"{out} exists (give --force to replace it)")
    if not out.parent.is_dir() and str(out.parent):
        raise click.ClickException(f"{out.parent} is not a directory")
    graph, dictionary = load_graph(graph_path), load_dictionary()
    sc = load_scenario(scenario)
    plan = plan_course(sc, graph)
    text = manual_sequence_text(
        plan, graph, sol=sol, dictionary=(dictionary.name, dictionary.version)
    )
    write_atomic(out, text)
    stop = plan.impassable_from()
    runs: list[list] = []
    for p in plan.pieces:
        if stop is not None and p.start_m >= stop - 1e-9:
            break
        if runs and runs[-1][0] == p.mode:
            runs[-1][2] = p.end_m
        else:
            runs.append([p.mode, p.start_m, p.end_m])
    plan_line = ", ".join(f"{m} {a:.1f}-{b:.1f} m" for m, a, b in runs)
    click.echo(f"{sc.scenario}: {plan_line or 'nothing'}")
    if stop is not None:
        click.echo(
            f"{sc.scenario}: impassable from {stop:.2f} m for every mode; the sequence stops there"
        )
    click.echo(f"wrote {out}")


def _names(ctx: click.Context, param: click.Parameter, value: str | None) -> tuple[str, ...] | None:
    if value is None:
        return None
    names = tuple(v.strip() for v in value.split(",") if v.strip())
    if not names:
        raise click.BadParameter("give at least one scenario name", ctx=ctx, param=param)
    return names


MAX_DECISIONS_OPTION = click.option(
    "--max-decisions", type=click.IntRange(1, 10_000), default=60, show_default=True
)
LENGTH_OPTION = click.option(
    "--length",
    "length_m",
    type=click.FloatRange(0.05, 100.0),
    default=None,
    help="Goal distance in metres (default: each scenario's length).",
)
WORKERS_OPTION = click.option(
    "--workers", type=click.IntRange(1, 256), default=None, help="Local processes."
)
QUIET_OPTION = click.option("--quiet", is_flag=True, help="No progress bar.")


@click.command(name="collect")
@click.option("--out", "out_dir", type=click.Path(), required=True, help="Dataset directory.")
@click.option(
    "--scenarios",
    callback=_names,
    default=None,
    help="Comma-separated scenarios (default: train-pallet,train-pallet-stairs,train-shoal).",
)
@click.option("--seeds", type=click.IntRange(1, 1000), default=2, show_default=True)
@click.option(
    "--perturbed",
    type=click.IntRange(0, 100),
    default=1,
    show_default=True,
    help="Perturbed-expert episodes per scenario and seed.",
)
@click.option(
    "--p",
    "p",
    type=click.FloatRange(0.0, 1.0),
    default=0.2,
    show_default=True,
    help="Probability that a perturbed expert takes another permitted mode.",
)
@click.option(
    "--model", type=click.Path(), default=None, help="Model JSON for autonomous episodes."
)
@click.option(
    "--autonomous",
    type=click.IntRange(0, 100),
    default=1,
    show_default=True,
    help="With --model: autonomous episodes per scenario and seed.",
)
@MAX_DECISIONS_OPTION
@LENGTH_OPTION
@WORKERS_OPTION
@SCHEDULER_OPTION
@WAIT_WORKERS_OPTION
@CONNECT_TIMEOUT_OPTION
@QUIET_OPTION
def collect(
    out_dir: str,
    scenarios: tuple[str, ...] | None,
    seeds: int,
    perturbed: int,
    p: float,
    model: str | None,
    autonomous: int,
    max_decisions: int,
    length_m: float | None,
    workers: int | None,
    scheduler: str | None,
    wait_workers: float,
    connect_timeout: float,
    quiet: bool,
) -> None:
    """Collect episodes on PyBullet into --out (one .npz per episode; reruns continue)."""
    from rstar_exec.learn.collect import (
        CollectSettings,
        pending,
        plan_collection,
        prepare,
        run_collection,
    )
    from rstar_exec.progress import LineProgress
    from rstar_exec.sim.scenario import TRAINING_OBSTACLES, load_scenario

    check_cluster_options(scheduler, workers)
    names = scenarios or TRAINING_OBSTACLES
    for name in names:
        load_scenario(name, plant="pybullet")  # refused here, located, before anything runs
    if model is not None:
        from rstar_exec.dictionary import load_dictionary
        from rstar_exec.feasibility_graph import load_graph
        from rstar_exec.learn.product import load_model

        # a tampered or foreign model is refused (located) before any run
        load_model(Path(model), load_dictionary(), load_graph())
    settings = CollectSettings(
        scenarios=tuple(names),
        seeds=seeds,
        perturbed=perturbed,
        p=p,
        autonomous=autonomous if model is not None else 0,
        model=str(Path(model).resolve()) if model is not None else None,
        max_decisions=max_decisions,
        length_m=length_m,
    )
    out = Path(out_dir)
    prepare(out, settings)
    tasks = plan_collection(settings)
    todo = pending(out, tasks)
    click.echo(
        f"collect: {len(tasks)} episodes planned, {len(tasks) - len(todo)} already in {out}, "
        f"{len(todo)} to run",
        err=True,
    )
    started = time.perf_counter()
    shown = LineProgress()

    def step(done: int, total: int, name: str) -> None:
        if not quiet:
            shown(
                f"collect: {done}/{total} episodes, {time.perf_counter() - started:,.0f} s, {name}"
            )

    with scheduler_errors(scheduler):
        with shown:
            run_collection(
                out,
                todo,
                workers=workers or 1,
                scheduler=scheduler,
                wait_workers_s=wait_workers,
                connect_timeout_s=connect_timeout,
                progress=step,
            )
    click.echo(f"dataset: {out} ({len(tasks)} episodes)")


@click.command(name="evaluate")
@click.argument("model", type=click.Path())
@click.option("--out", "out_dir", type=click.Path(), required=True, help="Report directory (new).")
@click.option(
    "--scenarios",
    callback=_names,
    default=None,
    help="Comma-separated test obstacles (default: the five test-* scenarios).",
)
@click.option("--seeds", type=click.IntRange(1, 1000), default=3, show_default=True)
@MAX_DECISIONS_OPTION
@LENGTH_OPTION
@WORKERS_OPTION
@SCHEDULER_OPTION
@WAIT_WORKERS_OPTION
@CONNECT_TIMEOUT_OPTION
@QUIET_OPTION
def evaluate(
    model: str,
    out_dir: str,
    scenarios: tuple[str, ...] | None,
    seeds: int,
    max_decisions: int,
    length_m: float | None,
    workers: int | None,
    scheduler: str | None,
    wait_workers: float,
    connect_timeout: float,
    quiet: bool,
) -> None:
    """Run AC (MODEL), MC (the expert) and R* on PyBullet and write seed 000's tables."""
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.errors import RunRefused
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.learn.collect import map_tasks
    from rstar_exec.learn.evaluation import Window
    from rstar_exec.learn.evaluation import evaluate as measure
    from rstar_exec.learn.evaluation_report import write_report
    from rstar_exec.learn.evaluation_runs import obstacle_window, plan_evaluation, run_eval_task
    from rstar_exec.learn.expert import plan_course
    from rstar_exec.learn.product import load_model
    from rstar_exec.progress import LineProgress
    from rstar_exec.sim.scenario import TEST_OBSTACLES, load_scenario

    check_cluster_options(scheduler, workers)
    out = Path(out_dir)
    if out.exists() or out.is_symlink():
        raise RunRefused(f"--out {out} already exists; give a new --out (never overwritten)")
    graph = load_graph()
    product = load_model(model, load_dictionary(), graph)  # refused, located, before any run
    names = scenarios or TEST_OBSTACLES
    windows = {}
    for name in names:
        sc = load_scenario(name, plant="pybullet")
        goal = sc.length_m if length_m is None else length_m
        windows[name] = Window(*obstacle_window(plan_course(sc, graph), goal))
    # the model's absolute path: a Dask worker need not share this process's directory
    tasks = plan_evaluation(
        tuple(names), seeds, str(Path(model).resolve()), max_decisions, length_m
    )
    started = time.perf_counter()
    shown = LineProgress()
    episodes = []
    runs = map_tasks(
        run_eval_task,
        tasks,
        workers=workers or 1,
        scheduler=scheduler,
        wait_workers_s=wait_workers,
        connect_timeout_s=connect_timeout,
    )
    with scheduler_errors(scheduler), shown:
        for k, (t, steps) in enumerate(runs, 1):
            episodes.append(steps)
            if not quiet:
                took = time.perf_counter() - started
                shown(f"evaluate: {k}/{len(tasks)} runs, {took:,.0f} s, {t.scenario} {t.selector}")
    order = {(t.scenario, t.selector, t.seed): i for i, t in enumerate(tasks)}
    episodes.sort(key=lambda e: order[(e.scenario, e.selector, e.seed)])
    written = write_report(measure(episodes, windows), episodes, out, model_sha256=product.sha256)
    click.echo(f"report: {written[-1]}")
