"""Fly a selector campaign: one executive run per (scenario, selector, noise, seed).

Each run gets its own folder ``runs/<scenario>/<selector>/<noise>/seed-<n>/`` holding the
scenario variant it flew (``scenario.yaml``: the course cut, the noise cell's sense noise
seeded from the run's seed), the sequence (``sequence.yaml``) and the executive's own
outputs (``exec/``: summary.json, events.jsonl, telemetry.csv). The executive runs in a
subprocess (``rstar uplink``), so a run that crashes, hangs past ``timeout_s`` or is
killed is recorded as a failed run (its exit code and the tail of its stderr) and the
campaign goes on. :func:`run_record` reads a finished run folder into a plain record; the
aggregation (:mod:`vv.selector_report`) reads only those records.
"""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import sys
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from rstar_exec.yamlio import load_file
from vv.selector_campaign import LoadedSelectorCampaign, NoiseCell, variant_data

_RSTAR = "import sys; from rstar_exec.cli import main; main(sys.argv[1:])"
MOBILITY = ("TRAVERSE", "SET_DISTANCE_GOAL")


@dataclass(frozen=True)
class RunSpec:
    """One run to fly."""

    scenario_index: int
    scenario: str  # the scenario's name
    selector: str
    noise: NoiseCell
    seed: int
    folder: Path


def plan_runs(loaded: LoadedSelectorCampaign, out: Path) -> list[RunSpec]:
    """Return every run of the campaign, in a fixed order."""
    c = loaded.campaign
    runs = []
    for i, sc in enumerate(loaded.scenarios):
        for sel in c.selectors:
            for cell in c.noise:
                for seed in c.seeds:
                    folder = out / "runs" / sc.scenario / sel / cell.name / f"seed-{seed}"
                    runs.append(RunSpec(i, sc.scenario, sel, cell, seed, folder))
    return runs


def prepare_product(loaded: LoadedSelectorCampaign, out: Path) -> tuple[Path, str] | None:
    """Put the campaign's model product in ``out/products/model.json``; return it and its pin.

    ``product.fit``: ``rstar learn fit DATASET --out out/products/model.json --learner L``
    (the fit's own defaults otherwise); ``product.path``: a copy of the file.

    Raises:
        RuntimeError: the fit failed (its stderr's tail in the message).
    """
    p = loaded.campaign.product
    if p is None or loaded.product_path is None:
        return None
    folder = out / "products"
    folder.mkdir(parents=True, exist_ok=True)
    model = folder / "model.json"
    if p.fit is not None:
        cmd = [sys.executable, "-c", _RSTAR, "learn", "fit", str(loaded.product_path)]
        done = subprocess.run(
            [*cmd, "--out", str(model), "--learner", p.learner or "pwc"],
            capture_output=True,
            text=True,
            check=False,
        )
        (folder / "fit.log").write_text(done.stdout + done.stderr)
        if done.returncode != 0 or not model.is_file():
            raise RuntimeError(f"rstar learn fit failed ({done.returncode}): {done.stderr[-800:]}")
    else:
        shutil.copyfile(loaded.product_path, model)
    return model, str(json.loads(model.read_text())["sha256"])


def sequence_text(
    loaded: LoadedSelectorCampaign, spec: RunSpec, pin: str | None, variant: Path
) -> str:
    """Return the sequence ``spec`` flies (deterministic)."""
    from rstar_exec.dictionary import load_dictionary
    from rstar_exec.feasibility_graph import load_graph

    d = load_dictionary()
    head = f"sol: {300 + spec.seed % 1000}\ndictionary: {{name: {d.name}, version: {d.version}}}\n"
    if spec.selector == "MANUAL":
        from rstar_exec.learn.expert import plan_course
        from rstar_exec.learn.manual_sequence import manual_sequence_text
        from rstar_exec.sim.scenario import load_scenario

        graph = load_graph()
        plan = plan_course(load_scenario(variant, "pybullet"), graph)
        text = manual_sequence_text(
            plan, graph, sol=300 + spec.seed % 1000, dictionary=(d.name, d.version)
        )
        # The course ends where the TRAVERSE ends: no stow (on every selector alike).
        lines = text.splitlines()
        cut = next(
            (k for k, ln in enumerate(lines) if ln.strip() == "args: {posture: STOWED}"), None
        )
        if cut is not None:
            lines = lines[: cut - 1]
        lines = [ln for ln in lines if ln.strip() not in ("- cmd: DOWNLINK",)]
        return "\n".join(lines) + "\n"
    course = loaded.course_m(spec.scenario_index)
    mode = loaded.campaign.start_mode
    body = ""
    if spec.selector != "RSTAR":
        body = (
            "  - cmd: SELECTOR_SET\n"
            f"    args: {{selector: {spec.selector}, product: model.json, "
            f"model_sha256: '{pin}'}}\n"
        )
    return (
        f"sequence: vv-{spec.selector.lower()}-{spec.scenario}\n{head}"
        f"description: {spec.selector} over {course:g} m of {spec.scenario}.\n"
        f"commands:\n{body}"
        f"  - cmd: TRAVERSE\n    args: {{distance_m: {course:g}, mode: {mode}}}\n"
    )


def fly(
    loaded: LoadedSelectorCampaign,
    spec: RunSpec,
    products: Path | None,
    pin: str | None,
) -> dict[str, Any]:
    """Fly one run in its folder (a subprocess) and return its record."""
    spec.folder.mkdir(parents=True, exist_ok=False)
    src = loaded.sources[spec.scenario_index]
    raw = load_file(src).data
    assert isinstance(raw, dict)
    data = variant_data(raw, loaded.course_m(spec.scenario_index), spec.noise, spec.seed)
    variant = spec.folder / "scenario.yaml"
    variant.write_text(yaml.safe_dump(data, sort_keys=False))
    seq = spec.folder / "sequence.yaml"
    started = time.perf_counter()
    try:
        seq.write_text(sequence_text(loaded, spec, pin, variant))
        cmd = [
            sys.executable, "-c", _RSTAR, "uplink", str(seq), "--plant", "pybullet",
            "--scenario", str(variant), "--seed", str(spec.seed), "--out",
            str(spec.folder / "exec"), "--no-plot",
        ]  # fmt: skip
        if products is not None:
            cmd += ["--products", str(products)]
        done = subprocess.run(
            cmd, capture_output=True, text=True, timeout=loaded.campaign.timeout_s, check=False
        )
        rc: int | None = done.returncode
        err = done.stderr
    except subprocess.TimeoutExpired as exc:
        rc = None
        err = (exc.stderr.decode() if isinstance(exc.stderr, bytes) else exc.stderr or "") + (
            f"\ntimed out after {loaded.campaign.timeout_s:g} s"
        )
    except Exception as exc:  # noqa: BLE001 - a run that cannot start is a failed run
        rc, err = None, f"{type(exc).__name__}: {exc}"
    wall = time.perf_counter() - started
    (spec.folder / "stderr.txt").write_text(err)
    meta = {
        "scenario": spec.scenario,
        "selector": spec.selector,
        "noise": spec.noise.name,
        "seed": spec.seed,
        "exit_code": rc,
        "wall_s": round(wall, 2),
        "course_m": loaded.course_m(spec.scenario_index),
        "folder": str(spec.folder),
    }
    record = run_record(spec.folder, meta, err)
    (spec.folder / "record.json").write_text(json.dumps(record, indent=1) + "\n")
    return record


def _mobility_commands(seq: Path) -> int:
    try:
        data = yaml.safe_load(seq.read_text())
        return sum(1 for c in data.get("commands", ()) if c.get("cmd") in MOBILITY)
    except (OSError, yaml.YAMLError, AttributeError):
        return 0


def _trace(telemetry: Path) -> tuple[list[float], list[float], list[str | None]]:
    """Return the per-row (odometer, energy, mode) of a run's telemetry."""
    d: list[float] = []
    e: list[float] = []
    m: list[str | None] = []
    if not telemetry.is_file():
        return d, e, m
    with telemetry.open(newline="") as fh:
        for row in csv.DictReader(fh):
            try:
                d.append(round(float(row["odometer_m"]), 4))
                e.append(round(float(row["energy_j"]), 2))
            except (KeyError, ValueError):
                continue
            m.append(row.get("mode") or None if row.get("kind") == "mobility" else None)
    return d, e, m


def run_record(folder: Path, meta: dict[str, Any], stderr: str = "") -> dict[str, Any]:
    """Read a finished run folder into its record (a failed run when there is no summary)."""
    from rstar_exec.executive.eventlog import read_events

    out = folder / "exec"
    rec: dict[str, Any] = dict(meta)
    rec["mobility_commands"] = _mobility_commands(folder / "sequence.yaml")
    summary_path = out / "summary.json"
    try:
        summary = json.loads(summary_path.read_text())
    except (OSError, ValueError):
        summary = None
    if summary is None:
        rec.update(failed=True, status="crashed", error=stderr[-1500:])
        rec.update(distance_m=0.0, energy_j=0.0, mobility_energy_j=0.0, time_s=0.0)
        rec.update(fault=None, operator_calls=[], trace={"d": [], "e": [], "mode": []})
        return rec
    try:
        events = read_events(out / "events.jsonl")
    except Exception:  # noqa: BLE001 - a torn events file: what the summary says stands
        events = []
    calls = [
        {"odometer_m": e["args"].get("odometer_m"), "command": e.get("command")}
        for e in events
        if e.get("event") == "OPERATOR_CALL"
    ]
    fault = summary.get("fault") or None
    d, e, m = _trace(out / "telemetry.csv")
    rec.update(
        failed=False,
        status=summary.get("status"),
        fault=None if fault is None else fault.get("kind"),
        distance_m=float(summary.get("distance_m") or 0.0),
        energy_j=float(summary.get("energy_j") or 0.0),
        mobility_energy_j=float(
            sum(v.get("energy_j", 0.0) for v in (summary.get("by_mode") or {}).values())
        ),
        time_s=float(summary.get("time_s") or 0.0),
        by_mode={k: v.get("distance_m") for k, v in (summary.get("by_mode") or {}).items()},
        operator_calls=calls,
        trace={"d": d, "e": e, "mode": m},
    )
    return rec


def run_campaign(
    loaded: LoadedSelectorCampaign,
    out: Path,
    *,
    workers: int = 1,
    progress: Callable[[int, int, dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Fly every run (``workers`` at a time) and return their records, in plan order."""
    made = prepare_product(loaded, out)
    products, pin = (made[0].parent, made[1]) if made is not None else (None, None)
    specs = plan_runs(loaded, out)
    records: list[dict[str, Any] | None] = [None] * len(specs)
    count = 0

    def one(k: int) -> None:
        nonlocal count
        rec = fly(loaded, specs[k], products, pin)
        records[k] = rec
        count += 1
        if progress is not None:
            progress(count, len(specs), rec)

    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        list(pool.map(one, range(len(specs))))
    return [r for r in records if r is not None]
