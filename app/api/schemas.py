"""Request bodies of the REST API (XCreate in) and the path and query parameter types.

What the API answers is defined once, beside the service that builds it (XPublic); the CLI's
`--json` prints the same models."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import Path, Query
from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictInt

from app.model.planning import PlanOrder
from app.services.auth import Role
from app.services.claims import MAX_LEASE_SECONDS
from app.services.glove_streams import MAX_CHANNELS, MAX_FRAMES
from app.services.limits import (
    MAX_NAME_LENGTH,
    MAX_OBJECT_ID_LENGTH,
    MAX_PAGE_SIZE,
    MAX_SEQUENCE_LENGTH,
    MAX_TEXT_LENGTH,
)
from app.services.planning import ORDER_HELP

GraspId = Annotated[StrictInt, Field(description="Feix taxonomy grasp number (1-33)")]
OrderParam = Annotated[PlanOrder, Query(description=ORDER_HELP)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class SamplesPublic(BaseModel):
    start: int
    goal: int
    object: str
    policy: str
    order: PlanOrder | None = Field(
        default=None, description="the order the samples are sorted by; null: as drawn")
    seed: int
    sequences: list[list[int]]


class DemonstrationCreate(_Strict):
    object: str = Field(max_length=MAX_OBJECT_ID_LENGTH, examples=["ball"])
    sequence: list[GraspId] = Field(max_length=MAX_SEQUENCE_LENGTH, examples=[[22, 24, 29]])
    subject: str = Field(max_length=MAX_NAME_LENGTH, examples=["S1"])
    notes: str = Field(default="", max_length=MAX_TEXT_LENGTH)
    operator: str = Field(default="", max_length=MAX_NAME_LENGTH)
    stream_id: str | None = Field(default=None, max_length=MAX_NAME_LENGTH, description=(
        "the data-glove stream the sequence was recognised from (POST /recognitions)"))


#: Recordings one POST /demonstrations/batch takes (one transaction).
MAX_BATCH_RECORDINGS = 1000


class DemonstrationBatchCreate(_Strict):
    recordings: list[DemonstrationCreate] = Field(
        min_length=1, max_length=MAX_BATCH_RECORDINGS,
        description=f"1 to {MAX_BATCH_RECORDINGS} demonstrations, stored all or none")


class TransitionOverrideCreate(_Strict):
    transition_class: Literal["easy", "complex", "impossible"] = Field(
        validation_alias="class", serialization_alias="class")
    object: str | None = Field(default=None, max_length=MAX_OBJECT_ID_LENGTH,
                               description="one object id, or omitted for every object")
    reason: str = Field(default="", max_length=MAX_TEXT_LENGTH)


class HyperparametersUpdate(_Strict):
    horizon: StrictInt | None = Field(default=None, ge=1, le=8)
    p_easy: float | None = Field(default=None, ge=0, le=1)
    p_complex: float | None = Field(default=None, ge=0, le=1)
    p_impossible: float | None = Field(default=None, ge=0, le=1)
    prior_strength: float | None = Field(default=None, ge=0, le=1e6)
    robot_prior_strength: float | None = Field(default=None, ge=0, le=1e6)


class PriorStrengthCreate(_Strict):
    object: str = Field(max_length=MAX_OBJECT_ID_LENGTH)
    state: StrictInt | None = None
    goal: StrictInt | None = None
    prior_strength: float = Field(ge=0, le=1e6)


class Health(BaseModel):
    status: Literal["ok"]
    revision: int
    database: str


class ClaimCreate(_Strict):
    object: str | None = Field(default=None, max_length=MAX_OBJECT_ID_LENGTH,
                               description="only queries of this object; omitted: any object")
    station: str = Field(default="", max_length=MAX_NAME_LENGTH,
                         description="a name for the station; default: the token's")
    lease_seconds: StrictInt | None = Field(default=None, ge=1, le=MAX_LEASE_SECONDS)


class TokenCreate(_Strict):
    name: str = Field(min_length=1, max_length=MAX_NAME_LENGTH)
    role: Role


class ShowGrasp(_Strict):
    grasp: GraspId
    object: str | None = Field(default=None, max_length=MAX_OBJECT_ID_LENGTH)


class PlaySequence(_Strict):
    grasps: list[GraspId] = Field(max_length=MAX_SEQUENCE_LENGTH, examples=[[22, 24, 29]])
    object: str | None = Field(default=None, max_length=MAX_OBJECT_ID_LENGTH)
    loop: bool = False


class StepCommand(_Strict):
    direction: Literal[1, -1] = 1


class ExecutionCreate(_Strict):
    object: str = Field(max_length=MAX_OBJECT_ID_LENGTH, examples=["ball"])
    from_grasp: GraspId = Field(validation_alias="from", examples=[24])
    to_grasp: GraspId = Field(validation_alias="to", examples=[14])
    success: StrictBool
    notes: str = Field(default="", max_length=MAX_TEXT_LENGTH)


class GloveFrame(_Strict):
    t: float = Field(description="seconds, strictly increasing")
    q: list[float] = Field(max_length=MAX_CHANNELS, description="one value per name in joints")


class GloveStreamCreate(_Strict):
    """A data-glove stream as JSON (the same as CSV: app/services/glove_streams.py)."""

    joints: list[Annotated[str, Field(max_length=MAX_NAME_LENGTH)]] = Field(
        max_length=MAX_CHANNELS, examples=[["FFJ3", "FFJ2", "THJ5"]],
        description="model joints (GET /hand) or channels of the lab's glove mapping")
    frames: list[GloveFrame] = Field(description=f"at most {MAX_FRAMES}")


class RecognitionCreate(GloveStreamCreate):
    object: str | None = Field(default=None, max_length=MAX_OBJECT_ID_LENGTH, examples=["ball"],
                               description="weighs down the grasps the object rules out")
    subject: str | None = Field(default=None, max_length=MAX_NAME_LENGTH, examples=["S1"],
                                description="use the subject's calibrated postures, if any")


class CalibrationCreate(GloveStreamCreate):
    grasps: list[GraspId] = Field(max_length=33, examples=[[24, 14, 27]],
                                  description="the grasps held, in the order held, each once")


#: Ids the id columns hold (32-bit signed `integer`, as in PostgreSQL) and offsets (64-bit);
#: larger values are a 422 naming the parameter, not a database error.
RecordId = Annotated[int, Path(ge=1, le=2**31 - 1)]
GraspPath = Annotated[int, Path(ge=-(2**31), le=2**31 - 1, description="grasp number (1-33)")]
ObjectPath = Annotated[str, Path(max_length=MAX_OBJECT_ID_LENGTH)]
ObjectParam = Annotated[str, Query(max_length=MAX_OBJECT_ID_LENGTH, description="object id")]
ObjectFilter = Annotated[str | None, Query(max_length=MAX_OBJECT_ID_LENGTH,
                                           description="object id; omit for every object")]
SubjectFilter = Annotated[str | None, Query(max_length=MAX_NAME_LENGTH)]
SubjectPrefixFilter = Annotated[str | None, Query(
    max_length=MAX_NAME_LENGTH, description="only subjects starting with this text, in any case")]
SubjectPath = Annotated[str, Path(max_length=MAX_NAME_LENGTH, description="subject id")]
PageSize = Annotated[int, Query(ge=1, le=MAX_PAGE_SIZE)]
Offset = Annotated[int, Query(ge=0, le=2**63 - 1)]
