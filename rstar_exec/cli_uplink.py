"""`rstar uplink`: validate a sol's sequence, then execute it on a plant (seed 002, Alg. 1)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import click

from rstar_exec.cli_options import PRODUCTS_OPTION

if TYPE_CHECKING:  # the plants import numpy: keep `rstar --help` fast
    from rstar_exec.feasibility_graph import FeasibilityGraph
    from rstar_exec.sim.plant import Plant
    from rstar_exec.sim.scenario import Scenario

PLANTS = ("surrogate", "pybullet")
DEFAULT_PLANT = "pybullet"  # issue 7: the physics robot; --plant surrogate for speed


def _fresh_out_dir(sequence: str) -> Path:
    import tempfile

    return Path(tempfile.mkdtemp(prefix=f"uplink-{sequence}-", dir=Path.cwd()))


def _plant_factory(
    name: str, scenario: Scenario, graph: FeasibilityGraph
) -> Callable[[int, str], Plant]:
    """Return (seed, posture) -> plant for the named plant, through the closed factory."""
    from rstar_exec.sim.plants import make_plant

    def build(seed: int, posture: str) -> Plant:
        return make_plant(name, scenario, graph, seed, posture=posture)

    return build


@click.command("uplink")
@click.argument("sequence", type=click.Path(dir_okay=False, allow_dash=False))
@click.option(
    "--plant",
    type=click.Choice(PLANTS),
    default=DEFAULT_PLANT,
    show_default=True,
    help="The robot to drive: the fast surrogate model or PyBullet physics.",
)
@click.option(
    "--scenario",
    default="flat",
    show_default=True,
    help="Shipped scenario name (flat, slip-rope, ...) or a scenario YAML path.",
)
@click.option(
    "--seed",
    type=click.IntRange(0, 2**63 - 1),
    default=0,
    show_default=True,
    help="Seed of the plant's randomness (per command: derived from seed and index).",
)
@click.option(
    "--state",
    "state_path",
    type=click.Path(dir_okay=False),
    default=None,
    help="On-board state file: learned lower bounds persist from sol to sol; "
    "an interrupted run of the same sequence resumes from it.",
)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Output folder (default: a fresh ./uplink-<sequence>-* folder).",
)
@PRODUCTS_OPTION
@click.option("--no-plot", is_flag=True, default=False, help="Skip the PNG plot.")
def uplink_command(
    sequence: str,
    plant: str,
    scenario: str,
    seed: int,
    state_path: str | None,
    out_dir: str | None,
    products_dir: str | None,
    no_plot: bool,
) -> int:
    """Validate SEQUENCE, then run it as one sol on the robot.

    SEQUENCE is a YAML sequence or an F Prime binary F.bin (with its companion F.bin.yaml).

    Writes OUT/events.jsonl and OUT/telemetry.csv as it goes, OUT/summary.json,
    OUT/energy_vs_distance.png and OUT/report.html (one self-contained page) at the end.
    Exit 0: sequence completed; 1: refused (invalid sequence, scenario, state or output
    folder, or another process using the same --state/--out: nothing moved); 3: a fault
    stopped the robot in its safe posture (the rest of the sol skipped), an output that
    could not be written once the robot moved included; 5: halted in place, brakes on, for
    an operator decision (a LEARNED or GUARDED selector's gate permitted no mode; the DEM
    and the QPDF plot are in OUT, the state saved for the next sol's commands).
    """
    from rstar_exec.cli import EXIT_INVALID, emit_diagnostics
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.executive import session
    from rstar_exec.feasibility_graph import load_graph
    from rstar_exec.interop.fprime_check import check_path
    from rstar_exec.sim.scenario import load_scenario

    dictionary = load_dictionary()
    graph = load_graph()
    products = Path(products_dir) if products_dir else Path(sequence).parent
    result = check_path(sequence, dictionary, graph, products)  # YAML, or F Prime .bin
    if not result.ok or result.plan is None:
        emit_diagnostics(result.diagnostics, err=True)
        click.echo(f"rstar uplink: {sequence} refused; nothing was executed", err=True)
        return EXIT_INVALID
    plan = result.plan
    world = load_scenario(scenario, plant)  # InputError -> diagnostics, exit 1, nothing written

    state_file = Path(state_path) if state_path else None
    if state_file is not None and not state_file.parent.resolve().is_dir():
        click.echo(
            f"rstar uplink: the folder of --state {state_file} does not exist; "
            f"nothing was executed",
            err=True,
        )
        return EXIT_INVALID
    from dataclasses import replace

    from rstar_exec.errors import RunRefused
    from rstar_exec.filedoor import FileDoorError, probe, read_regular
    from rstar_exec.progress import LineProgress

    try:
        # The state is locked before it is read, and stays locked until this process
        # ends: a second uplink on the same state is refused, never flies the same commands.
        if state_file is not None:
            if probe(state_file) in ("symlink", "other"):
                # Refused before a lock file is made beside it (no /dev/zero.lock): the
                # door's own refusal names what is there, without reading it.
                read_regular(state_file, 0, follow_symlinks=False)
            session.lock_state(state_file)
        loaded = session.open_state(state_file, dictionary.sha256)
        req = session.SolRequest(
            sequence_sha256=session.file_sha256(Path(sequence)),
            plant=plant,
            scenario=scenario,
            seed=seed,
            out_dir=Path("."),
            state_path=state_file,
            plot=not no_plot,
            products_dir=products,
        )
        ck = session.resumable_checkpoint(loaded, req)
        if out_dir is not None:
            out = Path(out_dir)
        elif ck is not None:
            # Output paths never come from the state: the operator names the folder.
            raise RunRefused(
                f"the state holds an interrupted run of this sol writing to {ck.out_dir}; "
                f"to resume it pass --out {ck.out_dir}"
            )
        else:
            out = _fresh_out_dir(plan.sequence)
        req = replace(req, out_dir=out)
        click.echo(
            f"rstar uplink: sol {plan.sol} '{plan.sequence}' on {plant}/{scenario} "
            f"seed {seed} -> {out}",
            err=True,
        )
        with LineProgress() as shown:
            report = session.run_sol(
                plan=plan,
                dictionary=dictionary,
                graph=graph,
                request=req,
                loaded=loaded,
                make_plant=_plant_factory(plant, world, graph),
                progress=shown,
            )
    except (RunRefused, FileDoorError) as exc:
        click.echo(f"rstar uplink: refused: {exc}; nothing was executed", err=True)
        return EXIT_INVALID
    s = report.summary
    if report.resumed_at is not None:
        click.echo(f"resumed at command {report.resumed_at + 1}", err=True)
    if report.state_note:
        click.echo(report.state_note, err=True)
    jpm = f"{s['j_per_m']:,.1f} J/m" if s["j_per_m"] is not None else "- J/m"
    line = (
        f"{s['status']}: {s['distance_m']:,.3f} m, {s['energy_j']:,.1f} J ({jpm}), "
        f"{s['time_s']:,.0f} s, {s['rstar_switches']} R* mode switches, "
        f"{s['commanded_mode_changes']} commanded mode changes, "
        f"{s['commands_uplinked']} commands uplinked; outputs in {out}"
    )
    click.echo(line)
    for problem in report.problems:
        click.echo(f"io-failure: could not write {problem}", err=True)
    if s["status"] == "halted":
        click.echo(
            f"operator call: {s['fault']['message']}; halted in "
            f"{s['final_state']['posture']}, brakes on; exit 5 (operator decision needed)",
            err=True,
        )
    elif s["fault"]:
        click.echo(
            f"fault: {s['fault']['kind']}: {s['fault']['message']}; robot in "
            f"{s['final_state']['posture']}",
            err=True,
        )
    return report.exit_code


COMMANDS: list[click.Command] = [uplink_command]
