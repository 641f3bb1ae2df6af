"""The learned model as a product: one checksummed JSON file, and the door that reads it.

:func:`encode_model` turns a :class:`~rstar_exec.learn.model.FittedModel` (seed 000's
piecewise-constant Q) or a :class:`~rstar_exec.learn.gp_model.GpFittedModel` (seed 001's
GP Q) into the bytes of a model file (format in :mod:`rstar_exec.learn.product_schema`,
the payload's ``learner`` says which); :func:`load_model` reads
one back through the file door (regular file, bounded read) and the YAML door (a JSON
document is a YAML one: every value keeps its line and column), and refuses, with located
diagnostics and nothing half-loaded:

- a file the door refuses, text that is not one JSON object, a foreign envelope;
- a format ``version`` this code does not read (rule ``model-version``);
- a payload whose sha256 is not the one recorded (``model-checksum``: tampered or corrupt);
- a payload the schema refuses (``model-schema``), or whose parts disagree
  (``model-consistency``: a table for a feature that is not selected, a wrong bin count,
  a GP whose inputs are not one row per target);
- a model trained against another dictionary or graph (``model-pin``) or another mode set
  or mode order (``model-modes``).

Numbers are written so that they read back bit for bit (``repr``), and in a spelling the
YAML door reads as numbers (``1.0e-05``, never ``1e-05``, which YAML 1.1 takes for text):
the loaded model predicts exactly what the fitted one did.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from pydantic import ValidationError

from rstar_exec.atomicfile import write_atomic
from rstar_exec.diagnostics import Diagnostic
from rstar_exec.errors import InputError, OutputError, RunRefused
from rstar_exec.executive.state import canonical_json
from rstar_exec.filedoor import FileDoorError, read_regular
from rstar_exec.learn.gp_model import (
    GpFittedModel,
    GpLearnedQ,
    gp_consistency,
    gp_payload,
    rebuild_gp_q,
)
from rstar_exec.learn.model import FittedModel, LearnedQ
from rstar_exec.learn.product_schema import (
    FORMAT,
    GP_LEARNER,
    LEARNER,
    VERSION,
    GpPayload,
    ModelPayload,
)
from rstar_exec.learn.pwc import Binning, PiecewiseConstantQ
from rstar_exec.learn.reward import RewardConfig
from rstar_exec.schema_errors import located
from rstar_exec.yamlio import Document, Limits, load_text

MAX_FOREST_BYTES = 128 * 1024 * 1024
"""The largest forests file a GP model may pin (all 360 cells' 24 trees: about 23 MB)."""

MAX_MODEL_BYTES = 4 * 1024 * 1024
"""The largest model file read or written (a PWC model of 50 features × 4 modes × 10 bins
is about 60 kB; a GP model about 0.6 kB per training row of its 32 columns, so some
6,000 rows in all)."""

_P = TypeVar("_P", ModelPayload, GpPayload)

_LIMITS = Limits(max_bytes=MAX_MODEL_BYTES, max_nodes=400_000)


@dataclass(frozen=True, slots=True, eq=False)
class ModelProduct:
    """A model read back from its file: the Q to predict with and the checked payload."""

    q: LearnedQ | GpLearnedQ
    modes: tuple[str, ...]
    sha256: str
    payload: ModelPayload | GpPayload
    forests: Any = None  # a GP model's forests over the state vector ({cell: conditional})


def _floats(a: Any) -> list[float]:
    return [float(v) for v in np.asarray(a, dtype=float).reshape(-1)]


def model_payload(fitted: FittedModel, reward: RewardConfig) -> dict[str, Any]:
    """Return the payload of ``fitted`` as plain JSON data (see ``product_schema``)."""
    q, s = fitted.q, fitted.summary
    names = [q.feature_names[k] for k in q.selected]
    tables = []
    for mode, reg in zip(fitted.modes, q.regressors, strict=True):
        if reg is None:
            tables.append({"mode": mode, "fitted": False, "intercept": 0.0, "features": []})
            continue
        b = reg.binning_
        feats = [
            {
                "feature": names[int(k)],
                "mean": float(b.mean[j]),
                "std": float(b.std[j]),
                "low": float(b.low[j]),
                "width": float(b.width[j]),
                "constants": _floats(reg.table_[j]),
            }
            for j, k in enumerate(b.keep)
        ]
        tables.append(
            {"mode": mode, "fitted": True, "intercept": float(reg.intercept_), "features": feats}
        )
    return {
        "learner": LEARNER,
        "dictionary_sha256": fitted.dictionary_sha256,
        "graph_sha256": fitted.graph_sha256,
        "modes": list(fitted.modes),
        "features": list(q.feature_names),
        "selected": names,
        "normalisation": {"mean": _floats(q.mean), "std": _floats(q.std)},
        "bins": fitted.config.bins,
        "tables": tables,
        "reward": reward.model_dump(mode="json"),
        "fit": asdict(fitted.config),
        "training": {
            "rows": s.rows,
            "rows_trained": s.rows_trained,
            "episodes_by_kind": dict(s.episodes_by_kind),
            "dropped_features": list(s.dropped_features),
            "unseen_modes": list(s.unseen_modes),
            "iterations_run": s.iterations_run,
            "converged": s.converged,
            "max_change": [float(v) for v in s.max_change],
            "selection": {
                "rows": s.selection_rows,
                "stages": [
                    {
                        "feature": st.name,
                        "train_mse": st.train_mse,
                        "validation_mse": st.validation_mse,
                    }
                    for st in s.stages
                ],
                "baseline_validation_mse": s.baseline_validation_mse,
                "stopped": s.selection_stopped,
                "validation_episodes": list(s.validation_episodes),
            },
        },
    }


def _number(x: float) -> str:
    if not math.isfinite(x):
        raise ValueError(f"a model file cannot hold the number {x!r}")
    text = repr(x)
    mantissa, e, exponent = text.partition("e")
    if e and "." not in mantissa:  # YAML 1.1 reads 1e-05 as text, 1.0e-05 as a number
        text = f"{mantissa}.0e{exponent}"
    return text


def _dump(obj: Any, depth: int = 0) -> str:
    """JSON text, one key per line, lists of numbers on one line, floats by ``repr``."""
    pad, inner = " " * depth, " " * (depth + 1)
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {_dump(v, depth + 1)}" for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list):
        if all(isinstance(v, int | float) and not isinstance(v, bool) for v in obj):
            return "[" + ", ".join(_dump(v) for v in obj) + "]"
        if all(isinstance(v, str) for v in obj):
            return "[" + ", ".join(json.dumps(v, ensure_ascii=False) for v in obj) + "]"
        return "[\n" + ",\n".join(inner + _dump(v, depth + 1) for v in obj) + "\n" + pad + "]"
    if isinstance(obj, bool) or obj is None:
        return json.dumps(obj)
    if isinstance(obj, int):
        return str(obj)
    if isinstance(obj, float):
        return _number(obj)
    return json.dumps(obj, ensure_ascii=False)


def payload_sha256(payload: Any) -> str:
    """Return the hex sha256 of a payload's canonical JSON."""
    return hashlib.sha256(canonical_json(payload)).hexdigest()


def _encode(fitted: FittedModel | GpFittedModel, reward: RewardConfig) -> tuple[bytes, str]:
    if isinstance(fitted, GpFittedModel):
        payload = gp_payload(fitted, reward)
        GpPayload.model_validate(payload)  # what we write, we could read back
    else:
        payload = model_payload(fitted, reward)
        ModelPayload.model_validate(payload)
    digest = payload_sha256(payload)
    envelope = {"format": FORMAT, "version": VERSION, "sha256": digest, "payload": payload}
    data = (_dump(envelope) + "\n").encode("utf-8")
    if len(data) > MAX_MODEL_BYTES:
        raise ValueError(
            f"the model file would be {len(data) / 2**20:.1f} MiB; the model door reads at most "
            f"{MAX_MODEL_BYTES / 2**20:.0f} MiB (fit a GP on fewer rows)"
        )
    return data, digest


def encode_model(fitted: FittedModel | GpFittedModel, reward: RewardConfig) -> bytes:
    """Return the bytes of the model file of ``fitted`` (envelope, checksum, payload)."""
    return _encode(fitted, reward)[0]


def save_model(
    path: str | Path,
    fitted: FittedModel | GpFittedModel,
    reward: RewardConfig,
    *,
    force: bool = False,
) -> str:
    """Write the model file atomically (whole or not at all); return its sha256.

    Raises:
        RunRefused: ``path`` exists and ``force`` is False, or it is not a regular file.
        OutputError: the file could not be written (its directory is missing, say).
        ValueError: the file would be larger than the model door reads.
    """
    target = Path(path)
    if target.is_symlink() or (target.exists() and not target.is_file()):
        raise RunRefused(f"{target} is not a regular file; give a file path")
    if target.exists() and not force:
        raise RunRefused(f"{target} already exists; give a new path, or force to replace it")
    data, digest = _encode(fitted, reward)
    try:
        write_atomic(target, data)
    except OSError as exc:
        raise OutputError(f"cannot write {target}: {exc.strerror or exc}") from None
    return digest


def _refuse(doc: Document, loc: tuple[Any, ...], rule: str, message: str) -> InputError:
    return InputError([doc.diagnostic(loc, rule, message)])


def _no_constant(name: str) -> float:
    raise ValueError(f"non-finite number {name}")


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) != len(pairs):
        seen: set[str] = set()
        dup = next(k for k, _ in pairs if k in seen or seen.add(k))  # type: ignore[func-returns-value]
        raise ValueError(f"duplicate key {dup!r}")
    return out


def _read(path: Path) -> Document:
    """Read a model file: JSON decides the data, the YAML door gives the positions.

    A file another JSON tool rewrote (``1e-05`` spellings the YAML door refuses) still
    loads; its diagnostics then point at line 1.
    """
    try:
        raw = read_regular(path, MAX_MODEL_BYTES)
    except FileDoorError as exc:
        raise InputError([Diagnostic(str(path), 0, 0, "model-file", exc.message)]) from None
    try:
        data = json.loads(
            raw.decode("utf-8"), parse_constant=_no_constant, object_pairs_hook=_no_duplicates
        )
    except json.JSONDecodeError as exc:
        raise InputError(
            [Diagnostic(str(path), exc.lineno, exc.colno, "model-json", exc.msg)]
        ) from None
    except (UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise InputError(
            [Diagnostic(str(path), 1, 1, "model-json", f"not valid JSON: {exc}")]
        ) from None
    if not isinstance(data, dict):
        raise InputError(
            [Diagnostic(str(path), 1, 1, "model-envelope", "a model file is one JSON object")]
        )
    try:
        return load_text(raw, str(path), _LIMITS)
    except InputError:
        return Document(str(path), data)


def _envelope(doc: Document) -> dict[str, Any]:
    data = doc.data
    if data.get("format") != FORMAT or not {"version", "sha256", "payload"} <= set(data):
        raise _refuse(
            doc,
            (),
            "model-envelope",
            f"not an {FORMAT} file (format, version, sha256 and payload expected)",
        )
    extra = sorted(set(data) - {"format", "version", "sha256", "payload"})
    if extra:
        raise InputError(
            [doc.diagnostic((extra[0],), "model-envelope", f"unknown key {extra[0]!r}", key=True)]
        )
    if data["version"] != VERSION:
        raise _refuse(
            doc,
            ("version",),
            "model-version",
            f"model format version {data['version']!r}; this rstar reads version {VERSION}",
        )
    if not isinstance(data["payload"], dict) or payload_sha256(data["payload"]) != data["sha256"]:
        raise _refuse(
            doc,
            ("sha256",),
            "model-checksum",
            "the payload's sha256 is not the one recorded: the file was altered or is corrupt",
        )
    return data["payload"]


def _consistency(doc: Document, p: ModelPayload) -> list[Diagnostic]:
    out: list[Diagnostic] = []

    def bad(loc: tuple[Any, ...], message: str) -> None:
        out.append(doc.diagnostic(("payload", *loc), "model-consistency", message))

    for name, items in (("features", p.features), ("selected", p.selected), ("modes", p.modes)):
        seen: set[str] = set()
        for i, v in enumerate(items):
            if v in seen:
                bad((name, i), f"{name} lists {v!r} twice")
            seen.add(v)
    for i, v in enumerate(p.selected):
        if v not in p.features:
            bad(("selected", i), f"selected feature {v!r} is not one of the input features")
    n = len(p.selected)
    if len(p.normalisation.mean) != n or len(p.normalisation.std) != n:
        bad(
            ("normalisation",),
            f"normalisation needs one mean and one std per selected feature ({n})",
        )
    if [t.mode for t in p.tables] != p.modes:
        bad(("tables",), "tables must hold one entry per mode, in the order of 'modes'")
    order = {v: i for i, v in enumerate(p.selected)}
    for i, t in enumerate(p.tables):
        if not t.fitted and (t.features or t.intercept != 0.0):
            bad(("tables", i, "fitted"), f"mode {t.mode} is not fitted but has a table")
        last = -1
        for j, f in enumerate(t.features):
            if f.feature not in order or order[f.feature] <= last:
                bad(
                    ("tables", i, "features", j, "feature"),
                    f"{f.feature!r} is not a selected feature, or out of selection order",
                )
            else:
                last = order[f.feature]
            if len(f.constants) != p.bins:
                bad(
                    ("tables", i, "features", j, "constants"),
                    f"{len(f.constants)} constants for {p.bins} bins",
                )
    return out


def _pins(
    doc: Document, p: ModelPayload | GpPayload, dictionary: Any, graph: Any
) -> list[Diagnostic]:
    out = []
    for key, want, what in (
        (
            "dictionary_sha256",
            dictionary.sha256,
            f"dictionary {dictionary.name} v{dictionary.version}",
        ),
        ("graph_sha256", graph.sha256, f"graph {graph.name} v{graph.version}"),
    ):
        got = getattr(p, key)
        if got != want:
            out.append(
                doc.diagnostic(
                    ("payload", key),
                    "model-pin",
                    f"model trained against {key.split('_')[0]} {got[:12]}…, "
                    f"not the {what} in use ({want[:12]}…)",
                )
            )
    for what, modes in (("dictionary", tuple(dictionary.modes)), ("graph", tuple(graph.modes))):
        if tuple(p.modes) != modes:
            out.append(
                doc.diagnostic(
                    ("payload", "modes"),
                    "model-modes",
                    f"model modes {list(p.modes)}, the {what}'s are {list(modes)} "
                    "(same names, same order)",
                )
            )
    return out


def _rebuild(p: ModelPayload) -> LearnedQ:
    index = {v: i for i, v in enumerate(p.selected)}
    regs: list[PiecewiseConstantQ | None] = []
    for t in p.tables:
        if not t.fitted:
            regs.append(None)
            continue
        k = len(t.features)
        binning = Binning(
            keep=np.array([index[f.feature] for f in t.features], dtype=np.intp),
            mean=np.array([f.mean for f in t.features], dtype=float).reshape(k),
            std=np.array([f.std for f in t.features], dtype=float).reshape(k),
            low=np.array([f.low for f in t.features], dtype=float).reshape(k),
            width=np.array([f.width for f in t.features], dtype=float).reshape(k),
            bins=p.bins,
        )
        table = np.array([f.constants for f in t.features], dtype=float).reshape(k, p.bins)
        regs.append(PiecewiseConstantQ.from_parts(binning, table, t.intercept, len(p.selected)))
    return LearnedQ(
        feature_names=tuple(p.features),
        selected=tuple(p.features.index(v) for v in p.selected),
        mean=np.array(p.normalisation.mean, dtype=float),
        std=np.array(p.normalisation.std, dtype=float),
        regressors=tuple(regs),
    )


def load_model(path: str | Path, dictionary: Any, graph: Any) -> ModelProduct:
    """Read and check a model file against the dictionary and graph in use.

    Args:
        path: the model file.
        dictionary: the dictionary in use (its ``sha256`` and ``modes``).
        graph: the feasibility graph in use (its ``sha256`` and ``modes``).

    Returns:
        The model, ready to predict.

    Raises:
        InputError: located diagnostics (see the module docstring); nothing is loaded.
    """
    doc = _read(Path(path))
    raw = _envelope(doc)
    if raw.get("learner") == GP_LEARNER:
        return _load_gp(doc, raw, dictionary, graph)
    p = _validated(doc, raw, ModelPayload)
    problems = _consistency(doc, p) or _pins(doc, p, dictionary, graph)
    if problems:
        raise InputError(problems)
    return ModelProduct(_rebuild(p), tuple(p.modes), doc.data["sha256"], p)


def _validated(doc: Document, raw: dict[str, Any], model: type[_P]) -> _P:
    """Validate the payload against its learner's schema, or raise its located diagnostics."""
    try:
        return model.model_validate(raw)
    except ValidationError as exc:
        raise InputError(
            located(doc, exc, "model-schema", model=model, prefix=("payload",))
        ) from None


def _load_gp(doc: Document, raw: dict[str, Any], dictionary: Any, graph: Any) -> ModelProduct:
    p = _validated(doc, raw, GpPayload)
    problems = [
        doc.diagnostic(("payload", *loc), "model-consistency", message)
        for loc, message in gp_consistency(p)
    ] or _pins(doc, p, dictionary, graph)
    if problems:
        raise InputError(problems)
    try:
        q = rebuild_gp_q(p)
    except (ValueError, np.linalg.LinAlgError) as exc:  # a kernel matrix that does not factor
        raise InputError(
            [doc.diagnostic(("payload", "gps"), "model-consistency", f"GP does not rebuild: {exc}")]
        ) from None
    forests = None if p.forests is None else _companion_forests(doc, p.forests)
    return ModelProduct(q, tuple(p.modes), doc.data["sha256"], p, forests)


def _companion_forests(doc: Document, ref: Any) -> Any:
    """Read and check the forests file a GP model pins, beside the model file.

    Raises:
        InputError: ``model-forests`` at the reference: missing or unreadable, another
            sha256, not a forests file, not every DEM cell, a split the board cannot map.
    """
    import hashlib

    from rstar_exec.learn.occlusion import forests_from_bytes
    from rstar_exec.learn.precision import N_DEM, forests_over_columns

    def refuse(key: str, message: str) -> InputError:
        return InputError([doc.diagnostic(("payload", "forests", key), "model-forests", message)])

    path = Path(doc.path).parent / ref.file
    try:
        raw = read_regular(path, MAX_FOREST_BYTES)
    except FileDoorError as exc:
        raise refuse("file", f"the model's forests {ref.file!r}: {exc.message}") from None
    digest = hashlib.sha256(raw).hexdigest()
    if digest != ref.sha256:
        raise refuse(
            "sha256",
            f"forests {ref.file!r} have sha256 {digest[:12]}…, the model pins "
            f"{ref.sha256[:12]}… (another file, or it changed)",
        )
    try:
        models, _ = forests_from_bytes(raw, ref.file)
        if sorted(models) != list(range(N_DEM)) or len(models) != ref.cells:
            raise ValueError(f"forests for {len(models)} cells; the model and the DEM need {N_DEM}")
        return forests_over_columns(models)
    except ValueError as exc:
        raise refuse("file", str(exc)) from None
