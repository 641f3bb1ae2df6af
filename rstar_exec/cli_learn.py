"""`rstar learn ...`: learned, terrain-aware mode selection (seed 000).

``rstar learn schema`` prints the model file's JSON Schema.
``rstar learn fit DATASET --out model.json`` fits seed 000's model on a collected dataset
and writes the model product. Exit 0 written; 1 the dataset is refused (located
diagnostics: unreadable, collected against another dictionary, graph or mode set, or
unusable for fitting), or ``--out`` exists and ``--force`` was not given; 2 a usage
error. Nothing is written unless the fit succeeded, and then atomically.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import click

from rstar_exec import cli_learn_data
from rstar_exec.cli_options import DICTIONARY_OPTION, GRAPH_OPTION

if TYPE_CHECKING:  # numpy and the learners stay out of `rstar --help`
    from rstar_exec.learn.gp_model import GpFitConfig
    from rstar_exec.learn.model import FittedModel
    from rstar_exec.learn.transitions import TransitionSet


def _finite(value: float | None, name: str) -> float | None:
    """Refuse NaN (``FloatRange`` lets it through: no comparison with it is true)."""
    if value is not None and value != value:
        raise click.BadParameter(f"{name} must be a number, got nan")
    return value


def load_transitions(dataset: Path, reward: Any = None) -> TransitionSet:
    """Read a collected dataset (``rstar_exec.learn.dataset``), scored with ``reward``.

    ``reward`` is a ``RewardConfig`` (None: the shipped reward file): every row's reward is
    rebuilt from what the files keep, so a model records the reward it was fitted on.

    Raises:
        InputError: the loader's located diagnostics, or one saying the path is missing.
    """
    from rstar_exec.diagnostics import Diagnostic
    from rstar_exec.errors import InputError
    from rstar_exec.learn.dataset import load_dataset

    if not dataset.exists():
        raise InputError([Diagnostic(str(dataset), 0, 0, "dataset", "no such dataset")])
    return load_dataset(dataset, reward)


def check_pins(ts: TransitionSet, dictionary: Any, graph: Any, where: str) -> None:
    """Refuse a dataset collected against another dictionary, graph or mode set.

    Raises:
        InputError: one located diagnostic per mismatch.
    """
    from rstar_exec.diagnostics import Diagnostic
    from rstar_exec.errors import InputError

    problems = []
    for what, got, want in (
        ("dictionary", ts.dictionary_sha256, dictionary.sha256),
        ("graph", ts.graph_sha256, graph.sha256),
    ):
        if got != want:
            problems.append(
                f"collected against {what} sha256 {got[:12]}…, not the one in use ({want[:12]}…)"
            )
    if tuple(ts.modes) != tuple(dictionary.modes):
        problems.append(f"modes {list(ts.modes)}, the dictionary's are {list(dictionary.modes)}")
    if problems:
        raise InputError([Diagnostic(where, 0, 0, "dataset-pin", m) for m in problems])


def fit_dataset(ts: TransitionSet, where: str, config: Any = None) -> FittedModel:
    """Fit the model; a dataset the pipeline cannot use becomes a located error.

    Raises:
        InputError: the pipeline's refusal, located at the dataset.
    """
    from rstar_exec.diagnostics import Diagnostic
    from rstar_exec.errors import InputError
    from rstar_exec.learn.model import fit_model

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", UserWarning)
            fitted = fit_model(ts, config)
    except ValueError as exc:
        raise InputError([Diagnostic(where, 0, 0, "dataset-fit", str(exc))]) from None
    for w in caught:
        click.echo(f"{where}: warning[dataset-fit]: {w.message}", err=True)
    return fitted


@click.group(name="learn")
def learn() -> None:
    """Learned, terrain-aware mode selection (seed 000's fitted Q-iteration)."""


@learn.command(name="fit")
@click.argument("dataset", type=click.Path())
@click.option("--out", "out", type=click.Path(), required=True, help="The model file to write.")
@click.option("--force", is_flag=True, help="Replace an existing --out file.")
@click.option(
    "--reward",
    "reward_path",
    type=click.Path(),
    default=None,
    help="Reward weights to fit on, every row re-scored with them (default: reward.yaml).",
)
@click.option(
    "--learner",
    type=click.Choice(["pwc", "gp"]),
    default="pwc",
    show_default=True,
    help="pwc: seed 000's piecewise-constant Q with feature selection; gp: seed 001's GP Q "
    "(its fixed inputs; --bins and --max-features do not apply).",
)
@click.option(
    "--forests",
    "forests_path",
    type=click.Path(),
    default=None,
    help="With --learner gp: the occlusion forests file (rstar_exec.learn.occlusion) the "
    "model pins, for the QPDF over Gibbs samples on board; uplink it beside the model.",
)
@click.option(
    "--min-lengthscale",
    type=click.FloatRange(1e-4, 1e4, max_open=True),
    default=None,
    callback=lambda _c, _p, v: _finite(v, "--min-lengthscale"),
    help="With --learner gp: the likelihood search's lower bound on each GP length scale, "
    "standardised units (default 0.1; 1e-4 lets a length scale collapse).",
)
@click.option("--bins", type=click.IntRange(1, 100), default=10, show_default=True)
@click.option("--max-features", type=click.IntRange(1, 1000), default=10, show_default=True)
@click.option("--iterations", type=click.IntRange(1, 10_000), default=30, show_default=True)
@click.option("--seed", type=click.IntRange(0, 2**32 - 1), default=0, show_default=True)
@DICTIONARY_OPTION
@GRAPH_OPTION
def fit(
    dataset: str,
    out: str,
    force: bool,
    reward_path: str | None,
    learner: str,
    forests_path: str | None,
    min_lengthscale: float | None,
    bins: int,
    max_features: int,
    iterations: int,
    seed: int,
    dictionary_path: str | None,
    graph_path: str | None,
) -> int:
    """Fit a model on DATASET and write it to --out (one checksummed JSON file)."""
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.learn.gp_model import GpFitConfig
    from rstar_exec.learn.model import FitConfig
    from rstar_exec.learn.product import save_model
    from rstar_exec.learn.reward import load_reward_config

    target = Path(out)
    refuse_output(target, force)
    dictionary, graph = load_dictionary(dictionary_path), load_graph(graph_path)
    reward = load_reward_config(reward_path)
    ts = load_transitions(Path(dataset), reward)
    check_pins(ts, dictionary, graph, dataset)
    for given, name in ((forests_path, "--forests"), (min_lengthscale, "--min-lengthscale")):
        if given is not None and learner != "gp":
            raise click.UsageError(f"{name} goes with --learner gp")
    if learner == "gp":
        gp_cfg = GpFitConfig(iterations=iterations, seed=seed)
        if min_lengthscale is not None:
            gp_cfg = replace(gp_cfg, min_lengthscale=min_lengthscale)
        return _fit_gp(ts, dataset, target, reward, force, gp_cfg, forests_path)
    cfg = FitConfig(bins=bins, max_features=max_features, iterations=iterations, seed=seed)
    fitted = fit_dataset(ts, dataset, cfg)
    digest = save_model(target, fitted, reward, force=force)
    s = fitted.summary
    stop = "converged" if s.converged else "stopped at the iteration count"
    click.echo(
        f"fitted on {s.rows:,} rows ({s.rows_trained:,} with perturbed copies), "
        f"{sum(s.episodes_by_kind.values())} episodes; FQI {s.iterations_run} iterations, {stop}"
    )
    names = [fitted.q.feature_names[k] for k in fitted.q.selected]
    click.echo(f"selected features: {', '.join(names)}")
    click.echo(f"wrote {target} (sha256 {digest[:16]}…)")
    return 0


def _fit_gp(
    ts: TransitionSet,
    where: str,
    target: Path,
    reward: Any,
    force: bool,
    config: GpFitConfig,
    forests_path: str | None,
) -> int:
    """``rstar learn fit --learner gp``: seed 001's GP Q, written as a model product."""
    from rstar_exec.diagnostics import Diagnostic
    from rstar_exec.errors import InputError
    from rstar_exec.learn.gp_model import fit_gp_model, with_forests
    from rstar_exec.learn.product import save_model

    if forests_path is not None and Path(forests_path).resolve().parent != target.resolve().parent:
        raise click.UsageError(
            f"--forests {forests_path} must sit in the --out file's folder: the model names it "
            "there, and both are uplinked together"
        )

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", UserWarning)
            fitted = fit_gp_model(ts, config)
    except ValueError as exc:
        raise InputError([Diagnostic(where, 0, 0, "dataset-fit", str(exc))]) from None
    for w in caught:
        click.echo(f"{where}: warning[dataset-fit]: {w.message}", err=True)
    if forests_path is not None:
        try:
            fitted = with_forests(fitted, forests_path)
        except ValueError as exc:
            raise InputError([Diagnostic(forests_path, 0, 0, "model-forests", str(exc))]) from None
    try:
        digest = save_model(target, fitted, reward, force=force)
    except ValueError as exc:  # larger than the model door reads
        raise InputError([Diagnostic(where, 0, 0, "dataset-fit", str(exc))]) from None
    s = fitted.summary
    stop = "converged" if s.converged else "stopped at the iteration count"
    if s.unseen_modes:
        click.echo(
            f"{where}: warning[dataset-fit]: no rows in mode(s) {', '.join(s.unseen_modes)}: "
            "no Q is learned for them and the selector never chooses them",
            err=True,
        )
    click.echo(
        f"fitted a GP Q on {s.rows:,} rows, {sum(s.episodes_by_kind.values())} episodes, "
        f"{len(fitted.q.columns)} input columns; FQI {s.iterations_run} iterations, {stop}"
    )
    if fitted.forests is not None:
        f = fitted.forests
        click.echo(f"pins forests {f['file']} ({f['cells']} cells, sha256 {f['sha256'][:16]}…)")
    click.echo(f"wrote {target} (sha256 {digest[:16]}…)")
    return 0


@learn.command(name="schema")
def schema() -> int:
    """Print the JSON Schema (draft 2020-12) of a model file."""
    import json

    from rstar_exec.learn.product_schema import model_schema

    click.echo(json.dumps(model_schema(), indent=2))
    return 0


def refuse_output(target: Path, force: bool) -> None:
    """Refuse an existing --out unless ``force``; never a directory or a symlink.

    Raises:
        RunRefused: the path is taken (the message says what to do).
    """
    from rstar_exec.errors import RunRefused

    if target.is_symlink() or (target.exists() and not target.is_file()):
        raise RunRefused(f"--out {target} is not a regular file; give a file path")
    if target.exists() and not force:
        raise RunRefused(
            f"--out {target} already exists; give a new --out, or --force to replace it"
        )


# the data side (the expert's manual sequence, collection) is defined beside this module
learn.add_command(cli_learn_data.manual_sequence)
learn.add_command(cli_learn_data.collect)
learn.add_command(cli_learn_data.evaluate)

COMMANDS: list[click.Command] = [learn]
