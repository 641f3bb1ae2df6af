"""The model product's format: pydantic models of its payloads and its JSON Schema.

Two learners write model products, told apart by the payload's ``learner``:
``seed000-pwc-fqi`` (:class:`ModelPayload`, the piecewise-constant tables below) and
``seed001-gp-fqi`` (:class:`GpPayload`: per mode a GP Q's hyperparameters, training
inputs and the last FQI iteration's targets, from which the loader refactors the kernel).

A model file is one JSON object, an envelope around the payload (as the on-board state
is)::

    {"format": "rstar-exec-model", "version": 1, "sha256": "<hex>", "payload": {...}}

``sha256`` is over the payload's canonical JSON (sorted keys, no spaces). The payload
holds everything a prediction needs and nothing else has to be at hand: the input
feature names and order, the selected features and their standardisation, and per mode
the piecewise-constant tables (per selected feature its own bin grid and its ``U`` bin
constants); plus what it was trained against (the dictionary's and the graph's sha256,
the modes in order), the reward weights, the fit's tunables and the training summary.

What a schema cannot say (names that must refer to each other, list lengths that must
agree, the pins against the dictionary in use) is checked by
:func:`rstar_exec.learn.product.load_model`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from rstar_exec.dictionary.schema import SCHEMA_DRAFT
from rstar_exec.learn.reward import RewardConfig

FORMAT = "rstar-exec-model"
VERSION = 1
LEARNER = "seed000-pwc-fqi"
GP_LEARNER = "seed001-gp-fqi"
LEARNERS = (LEARNER, GP_LEARNER)
SCHEMA_ID = "urn:rstar-exec:schema:model"

Hex64 = Annotated[str, Field(pattern=r"^[0-9a-f]{64}$")]
ModeName = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Z][A-Z0-9_]*$")]
FeatureName = Annotated[str, Field(min_length=1, max_length=128)]
Real = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
Count = Annotated[int, Field(ge=0)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class FeatureTable(_Strict):
    """One selected feature's piecewise-constant function in one mode (seed 000 eq. 3)."""

    feature: FeatureName = Field(description="Selected feature this function reads.")
    mean: Real = Field(description="Mean of the feature (standardised) over the mode's rows.")
    std: Positive = Field(description="Its standard deviation over the mode's rows.")
    low: Real = Field(description="Left edge of the first bin, in the mode's own units.")
    width: Positive = Field(description="Width of one bin; first and last bins are open.")
    constants: list[Real] = Field(description="The U bin constants, first bin first.")


class ModeTables(_Strict):
    """Q of one mode: ``intercept + Σ_k constants_k[Ω(s_k)]``."""

    mode: ModeName = Field(description="The mode, in the dictionary's order.")
    fitted: bool = Field(description="False: no row took this mode; its Q is -inf (never chosen).")
    intercept: Real = Field(description="Added to the sum (nonzero only without features).")
    features: list[FeatureTable] = Field(
        description="One function per selected feature varying in this mode's rows."
    )


class Normalisation(_Strict):
    """Standardisation of the selected features with the dataset's mean and std."""

    mean: list[Real]
    std: list[Positive]


class StageRecord(_Strict):
    """One stage of feature selection (seed 000 Alg. 2)."""

    feature: FeatureName
    train_mse: Real
    validation_mse: Real


class SelectionRecord(_Strict):
    """How the features were selected."""

    rows: Count = Field(description="Rows (with perturbed copies) selection used.")
    stages: list[StageRecord] = Field(description="Every stage, in order.")
    baseline_validation_mse: Real
    stopped: Literal["validation", "max_features", "pool"]
    validation_episodes: list[int]


class TrainingRecord(_Strict):
    """How the model was fitted."""

    rows: Count = Field(description="Dataset rows.")
    rows_trained: Count = Field(description="Rows with the perturbed copies.")
    episodes_by_kind: dict[str, Count]
    dropped_features: list[FeatureName] = Field(description="Zero-variance features dropped.")
    unseen_modes: list[ModeName] = Field(description="Modes no row took (no Q learned).")
    iterations_run: Count
    converged: bool = Field(description="True: stopped on tol; False: on the iteration count.")
    max_change: list[Real] = Field(description="Per FQI iteration, the largest change.")
    selection: SelectionRecord


class FitRecord(_Strict):
    """The fit's tunables (``FitConfig``)."""

    bins: Annotated[int, Field(ge=1)]
    gamma: Annotated[float, Field(ge=0.0, lt=1.0)]
    iterations: Annotated[int, Field(ge=1)]
    tol: Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
    perturb_sigma: Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
    perturb_copies: Count
    max_features: Annotated[int, Field(ge=1)]
    validation_fraction: Annotated[float, Field(gt=0.0, lt=1.0)]
    seed: Count


class _Pinned(_Strict):
    """What every payload says of what it was trained against and reads."""

    dictionary_sha256: Hex64 = Field(description="Dictionary the data was collected against.")
    graph_sha256: Hex64 = Field(description="Feasibility graph the data was collected against.")
    modes: list[ModeName] = Field(min_length=1, description="Modes in the dictionary's order.")
    features: list[FeatureName] = Field(description="The input feature vector, in order.")


class ModelPayload(_Pinned):
    """Everything a learned model is (hashed as a whole)."""

    learner: Literal["seed000-pwc-fqi"] = Field(description="Which learner wrote it.")
    selected: list[FeatureName] = Field(min_length=1, description="Selected, in stage order.")
    normalisation: Normalisation
    bins: Annotated[int, Field(ge=1)] = Field(description="U, bins per feature.")
    tables: list[ModeTables] = Field(description="One entry per mode, in mode order.")
    reward: RewardConfig
    fit: FitRecord
    training: TrainingRecord


class GpMode(_Strict):
    """One mode's GP Q (seed 001 §III-B): RQ-ARD hyperparameters and its training set.

    ``inputs`` are the standardised columns of the rows the GP was fitted on and
    ``targets`` the last FQI iteration's targets there; the loader factors the kernel
    matrix of ``inputs`` again, so the Q is exactly the fitted one's.
    """

    mode: ModeName = Field(description="The mode, in the dictionary's order.")
    fitted: bool = Field(description="False: no row took this mode; its Q is -inf (never chosen).")
    sigma_f: Positive | None = Field(description="Signal standard deviation σ_f (null: unfitted).")
    alpha: Positive | None = Field(description="Rational-quadratic shape α (null: unfitted).")
    sigma_n: Positive | None = Field(description="Noise standard deviation σ_n (null: unfitted).")
    lengthscales: list[Positive] = Field(description="ℓ, one per column (empty: unfitted).")
    inputs: list[list[Real]] = Field(description="Training inputs, one row per sample.")
    targets: list[Real] = Field(description="The last FQI iteration's targets, one per row.")


class GpFitRecord(_Strict):
    """The GP fit's tunables (``gp_model.GpFitConfig``)."""

    gamma: Annotated[float, Field(ge=0.0, lt=1.0)]
    iterations: Annotated[int, Field(ge=1)]
    sigma_n_floor: Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
    min_lengthscale: Annotated[float, Field(ge=1e-4, lt=1e4, allow_inf_nan=False)] = Field(
        description="The likelihood search's lower bound on each ℓ (standardised units)."
    )
    seed: Count


class GpTrainingRecord(_Strict):
    """How the GP model was fitted."""

    rows: Count = Field(description="Dataset rows.")
    episodes_by_kind: dict[str, Count]
    unseen_modes: list[ModeName] = Field(description="Modes no row took (no Q learned).")
    dropped_columns: list[FeatureName] = Field(description="GP inputs constant in the data.")
    iterations_run: Count
    converged: bool = Field(description="True: stopped on tol; False: on the iteration count.")


class ForestRef(_Strict):
    """The forests a GP model reconstructs occluded cells with: a file beside the model.

    The file (``occlusion.save_forests``: one conditional forest per DEM cell) is uplinked
    in the products folder with the model; its sha256 is pinned here, so the model's own
    pin covers it.
    """

    file: Annotated[str, Field(min_length=1, max_length=255, pattern=r"^[^/\\.][^/\\]*$")] = Field(
        description="File name in the products folder (no path)."
    )
    sha256: Hex64 = Field(description="sha256 of the file's bytes.")
    cells: Annotated[int, Field(ge=1)] = Field(description="DEM cells it has a forest for.")


class GpPayload(_Pinned):
    """A seed 001 GP Q-function model (hashed as a whole)."""

    learner: Literal["seed001-gp-fqi"] = Field(description="Which learner wrote it.")
    columns: list[FeatureName] = Field(min_length=1, description="The GP's inputs, in order.")
    normalisation: Normalisation
    gps: list[GpMode] = Field(description="One entry per mode, in mode order.")
    forests: ForestRef | None = Field(
        description="Forests for the QPDF over Gibbs samples (null: the LSq plane fills)."
    )
    reward: RewardConfig
    fit: GpFitRecord
    training: GpTrainingRecord


class ModelFile(_Strict):
    """The envelope: format, version, checksum, payload."""

    format: Literal["rstar-exec-model"]
    version: Literal[1]
    sha256: Hex64 = Field(description="sha256 of the payload's canonical JSON.")
    payload: Annotated[ModelPayload | GpPayload, Field(discriminator="learner")]


def model_schema() -> dict[str, Any]:
    """Return the JSON Schema (draft 2020-12) of a model file."""
    schema = ModelFile.model_json_schema()
    # pydantic writes the learner union as oneOf + OpenAPI's "discriminator", which JSON
    # Schema validators ignore: a bad PWC payload would then fail "oneOf" as a whole. An
    # if/then/else on the learner validates each payload against its own schema, with
    # that schema's own messages.
    schema["properties"]["payload"] = {
        "title": "Payload",
        "if": {
            "properties": {"learner": {"const": GP_LEARNER}},
            "required": ["learner"],
        },
        "then": {"$ref": "#/$defs/GpPayload"},
        "else": {"$ref": "#/$defs/ModelPayload"},
    }
    return {
        "$schema": SCHEMA_DRAFT,
        "$id": SCHEMA_ID,
        "title": "rstar-exec learned model (seed 000 piecewise-constant or seed 001 GP fitted Q)",
        **{k: v for k, v in schema.items() if k != "title"},
    }
