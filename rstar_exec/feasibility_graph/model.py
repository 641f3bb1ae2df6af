"""Pydantic models of the feasibility graph (seed 002, section 4, Fig. 4).

Nodes are postures the robot is known to hold safely; edges are primitives: a unit
mobility step in one mode (starts and ends in that mode's posture) or a posture
transition needed to switch modes. Every figure is ground-verified and nominal.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

N_JOINTS = 32  # four limbs x (7 joints + wheel), limb by limb FR, RR, RL, FL

Name = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Z][A-Z0-9_]*$")]
PositiveFloat = Annotated[float, Field(gt=0.0, le=1e9, allow_inf_nan=False)]
JointTarget = Annotated[float, Field(ge=-7.0, le=7.0, allow_inf_nan=False)]
# No primitive of a real robot completes in under a millisecond.
Duration = Annotated[float, Field(ge=1e-3, le=1e9, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class Posture(_Strict):
    """A verified configuration of the robot."""

    name: Name
    description: str = Field(default="", max_length=500)
    mode: Name | None = None
    joints: tuple[JointTarget, ...] = Field(min_length=N_JOINTS, max_length=N_JOINTS)
    safe: bool = False


class Primitive(_Strict):
    """A verified edge: one unit mobility step or one posture transition."""

    name: Name
    kind: Literal["mobility", "transition"]
    from_posture: Name
    to_posture: Name
    mode: Name | None = None
    distance_m: Annotated[float, Field(ge=0.0, le=100.0, allow_inf_nan=False)] = 0.0
    duration_s: Duration
    energy_j: PositiveFloat
    lower_bound_j_per_m: PositiveFloat | None = None
    description: str = Field(default="", max_length=500)


class GraphHeader(_Strict):
    """The top level of a graph file; postures and primitives are checked one by one."""

    graph: Annotated[str, Field(pattern=r"^[a-z][a-z0-9_-]{0,63}$")]
    version: Annotated[int, Field(ge=1, le=1_000_000)]
    description: str = Field(default="", max_length=2000)
    modes: tuple[Name, ...] = Field(min_length=1, max_length=1024)
    postures: Annotated[list[Any], Field(min_length=1, max_length=100_000)]
    primitives: Annotated[list[Any], Field(min_length=1, max_length=1_000_000)]
