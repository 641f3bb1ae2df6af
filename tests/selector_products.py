"""Model products for the SELECTOR_SET tests: fitted in the test, against this dictionary.

A model fitted before a dictionary change is refused (its dictionary pin), so the tests fit
a fresh one from a small synthetic TransitionSet over the executive's own feature vector:
every row of the favoured mode earns +1, every other −1, so the learned selector picks the
favoured mode whatever it sees.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from rstar_exec.dictionary import load_dictionary
from rstar_exec.feasibility_graph.loader import load_graph
from rstar_exec.learn.features import FEATURE_NAMES
from rstar_exec.learn.model import FitConfig, fit_model
from rstar_exec.learn.product import encode_model
from rstar_exec.learn.reward import load_reward_config
from rstar_exec.learn.transitions import TransitionSet

D = load_dictionary()
G = load_graph()


def model_bytes(
    favour: str = "INCHWORM",
    pins: tuple[str, str] | None = None,
    rows: int = 120,
    forbid: tuple[str, ...] = (),
) -> bytes:
    """Return the bytes of a model file whose selector always picks ``favour``.

    Rows of a mode in ``forbid`` earn −10: its Q is negative everywhere, so the QPDF gate
    never permits it (forbid every mode and the gate permits none: the operator call).
    """
    dsha, gsha = pins or (D.sha256, G.sha256)
    rng = np.random.default_rng(0)
    n, f = rows, len(FEATURE_NAMES)
    modes = tuple(D.modes)
    C = np.arange(n) % len(modes)
    R = np.where(C == modes.index(favour), 1.0, -1.0)
    R[np.isin(C, [modes.index(m) for m in forbid])] = -10.0
    ts = TransitionSet.build(
        feature_names=FEATURE_NAMES,
        modes=modes,
        reward_names=("label",),
        S=rng.normal(0, 1, (n, f)),
        S_next=rng.normal(0, 1, (n, f)),
        C=C,
        R=R,
        reward_components=R.reshape(n, 1),
        done=np.arange(n) % 20 == 19,
        episode=np.arange(n) // 20,
        scenario=["synthetic"] * n,
        kind=["expert"] * n,
        dictionary_sha256=dsha,
        graph_sha256=gsha,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        fitted = fit_model(ts, FitConfig(max_features=1, iterations=5))
    return encode_model(fitted, load_reward_config())


def write_model(path: Path, favour: str = "INCHWORM", **kw: Any) -> str:
    """Write a model file at ``path``; return its envelope sha256 (the pin)."""
    data = model_bytes(favour, **kw)
    path.write_bytes(data)
    return str(json.loads(data)["sha256"])


def selector_sequence(
    folder: Path, body: str, *, selector: str = "LEARNED", product: str = "", pin: str = ""
) -> Path:
    """Write a sequence that starts with a SELECTOR_SET, then ``body`` (command lines)."""
    path = folder / "learned.yaml"
    path.write_text(
        "sequence: sol-0090-learned\nsol: 90\ndictionary: {name: robosimian, version: 1}\n"
        "commands:\n"
        f"  - cmd: SELECTOR_SET\n"
        f"    args: {{selector: {selector}, product: '{product}', model_sha256: '{pin}'}}\n"
        f"{body}"
    )
    return path


def first_switch(out: Path, selector: str) -> tuple[str, str]:
    """Return (from, to) of a run's first MODE_SWITCH, which ``selector`` must have made."""
    from rstar_exec.executive.eventlog import read_events

    events = read_events(out / "events.jsonl")
    switches = [e["args"] for e in events if e["event"] == "MODE_SWITCH"]
    assert switches and switches[0]["selector"] == selector, switches[:1]
    # the gate that decided it is in the event, and permitted the mode switched to
    to = switches[0]["to_mode"]
    assert switches[0]["gate"]["p_positive"][to] > 0.8, switches[0]["gate"]
    return switches[0]["from_mode"], to


def fly_on_pybullet(seq: Path, out: Path, *extra: str | Path) -> Any:
    """Run ``rstar uplink SEQ`` on the PyBullet robot over ``train-pallet`` (a subprocess)."""
    from test_uplink_hardening import uplink

    return uplink(seq, "--plant", "pybullet", "--scenario", "train-pallet", "--out", out, *extra)
