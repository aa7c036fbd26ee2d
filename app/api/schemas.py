"""Request bodies of the REST API (XCreate in) and the path and query parameter types.

What the API answers is defined once, beside the service that builds it (XPublic); the CLI's
`--json` prints the same models."""

from __future__ import annotations

import re
from datetime import UTC, datetime
from typing import Annotated, Any, Literal, TypeVar

from fastapi import Path, Query
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictBool,
    StrictFloat,
)

from app.model.active.strategies import QueryStrategy
from app.model.planning.table import PlanOrder
from app.services.active.claims import MAX_LEASE_SECONDS
from app.services.auth import Role
from app.services.glove.streams import MAX_CHANNELS, MAX_FRAMES
from app.services.idempotency import KEY_PATTERN, MAX_KEY_LENGTH
from app.services.lab.hyperparameters import (
    MAX_HORIZON,
    MAX_PRIOR_STRENGTH,
    MIN_HORIZON,
    VALIDITY_RULE,
)
from app.services.limits import (
    MAX_NAME_LENGTH,
    MAX_OBJECT_ID_LENGTH,
    MAX_PAGE_SIZE,
    MAX_SEQUENCE_LENGTH,
    MAX_TEXT_LENGTH,
    REQUIRED_TEXT_PATTERN,
    TEXT_PATTERN,
)
from app.services.planning import ORDER_HELP
from app.services.recording.skips import SkipReason
from app.viewer.framing import CameraView
from app.viewer.playback import SPEEDS

#: The schema key marking a field whose values are the catalog's grasp or object ids.
CATALOG_KEY = "x-inhand-catalog"


def catalog_field(kind: Literal["grasp", "object"]) -> dict[str, str]:
    """json_schema_extra of a field holding a grasp or object id.

    app/api/contract.py lists the catalog's ids there when the schema is served.
    """
    return {CATALOG_KEY: kind}


def _json_integer(value: object) -> object:
    """A JSON integer, as JSON Schema defines it (22 or 22.0), never a boolean or a string."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError("allowed: an integer")
    return int(value) if isinstance(value, float) and value.is_integer() else value


#: An integer in a JSON body: strict about type (true and "22" are refused), not about
#: spelling (22.0 is JSON Schema's integer too).
Integer = Annotated[int, BeforeValidator(_json_integer)]


def integer_from(low: int, high: int) -> object:
    """Integer from low to high (the bounds come first so that the schema states them)."""
    return Annotated[int, Field(ge=low, le=high), BeforeValidator(_json_integer)]


# Grasp and object ids are typed here and checked by the services (which the CLI calls too, and
# which name what is allowed); the served schema lists the catalog's ids (app/api/contract.py).
GraspId = Annotated[Integer, Field(description="Feix taxonomy grasp number",
                                     json_schema_extra=catalog_field("grasp"))]
ObjectId = Annotated[str, Field(max_length=MAX_OBJECT_ID_LENGTH, description="object id",
                                json_schema_extra=catalog_field("object"))]
# Text is checked by services.limits.clean_text; the schema states the same patterns.
_TEXT = {"pattern": TEXT_PATTERN}
Text = Annotated[str, Field(max_length=MAX_TEXT_LENGTH, json_schema_extra=_TEXT)]
Name = Annotated[str, Field(max_length=MAX_NAME_LENGTH, json_schema_extra=_TEXT)]
RequiredName = Annotated[str, Field(max_length=MAX_NAME_LENGTH,
                                    json_schema_extra={"pattern": REQUIRED_TEXT_PATTERN})]
Probability = Annotated[StrictFloat, Field(allow_inf_nan=False)]
PriorStrength = Annotated[StrictFloat, Field(ge=0, le=MAX_PRIOR_STRENGTH, allow_inf_nan=False)]
OrderParam = Annotated[PlanOrder, Query(description=ORDER_HELP)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


Value = TypeVar("Value")


def _given(value: object) -> object:
    """An omittable field's value: null is refused (it would read as the field left out)."""
    if value is None:
        raise ValueError("allowed: a value, or leave the field out")
    return value


def _not_null(schema: dict[str, Any]) -> None:
    """The schema of an omittable field: its type without null, and no default."""
    schema.update(next(b for b in schema.pop("anyOf") if b.get("type") != "null"))
    schema.pop("default", None)


#: A body field that is given a value or left out (None in Python), never null: so that a rule
#: on which fields are given (`dependentRequired`) is one a schema states.
Omittable = Annotated[Value | None, BeforeValidator(_given), Field(json_schema_extra=_not_null)]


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
    """A demonstration: 2 to D + 1 grasps, start != goal, the goal reached only at the end.

    Counted after consecutive repeats collapse; 422 otherwise.
    """

    object: ObjectId = Field(examples=["ball"])
    sequence: list[GraspId] = Field(min_length=2, max_length=MAX_SEQUENCE_LENGTH,
                                    examples=[[22, 24, 29]])
    subject: RequiredName = Field(examples=["S1"])
    notes: Text = ""
    operator: Name = ""
    stream_id: RequiredName | None = Field(default=None, description=(
        "the data-glove stream the sequence was recognised from (POST /recognitions)"))


#: Recordings one POST /demonstrations/batch takes (one transaction).
MAX_BATCH_RECORDINGS = 1000


class DemonstrationBatchCreate(_Strict):
    recordings: list[DemonstrationCreate] = Field(
        min_length=1, max_length=MAX_BATCH_RECORDINGS,
        description=f"1 to {MAX_BATCH_RECORDINGS} demonstrations, stored all or none")


#: An expert's class of a transition (III-A.1).
TransitionClass = Literal["easy", "complex", "impossible"]


class TransitionOverrideCreate(_Strict):
    transition_class: TransitionClass = Field(
        validation_alias="class", serialization_alias="class")
    object: ObjectId | None = Field(default=None,
                                    description="one object id, or omitted for every object")
    reason: Text = ""


class HyperparametersUpdate(_Strict):
    __doc__ = f"""The settings to change (the others stay). Valid settings: {VALIDITY_RULE};
    422 naming the field otherwise, and 409 for a horizon shorter than a standing
    demonstration."""

    horizon: integer_from(MIN_HORIZON, MAX_HORIZON) | None = None  # type: ignore[valid-type]
    p_easy: Probability | None = Field(default=None, gt=0, le=1)
    p_complex: Probability | None = Field(default=None, gt=0, lt=1)
    p_impossible: Probability | None = Field(default=None, ge=0, le=0,
                                             description="an impossible transition has p = 0")
    prior_strength: PriorStrength | None = None
    robot_prior_strength: PriorStrength | None = None
    query_strategy: QueryStrategy | None = Field(
        default=None, description="the strategy ranking the Record queue and the advice")


class PriorStrengthCreate(_Strict):
    """h_i of one object (state and goal left out) or of one parent set (both given)."""

    model_config = ConfigDict(json_schema_extra={
        "dependentRequired": {"state": ["goal"], "goal": ["state"]}})

    object: ObjectId
    state: Omittable[GraspId] = None
    goal: Omittable[GraspId] = None
    prior_strength: PriorStrength


class Health(BaseModel):
    status: Literal["ok"]
    revision: int
    database: str


class ClaimCreate(_Strict):
    object: ObjectId | None = Field(default=None,
                                    description="only queries of this object; omitted: any object")
    station: Name = Field(default="", description="a name for the station; default: the token's")
    lease_seconds: integer_from(1, MAX_LEASE_SECONDS) | None = None  # type: ignore[valid-type]


class SkipCreate(_Strict):
    """Why a query was not recorded: start != goal (422 otherwise).

    A subject unless the reason is other, and then notes saying what.
    """

    model_config = ConfigDict(json_schema_extra={
        "if": {"properties": {"reason": {"const": "other"}}},
        "then": {"required": ["notes"], "properties": {"notes": {
            "pattern": REQUIRED_TEXT_PATTERN}}},
        "else": {"required": ["subject"], "properties": {"subject": {
            "pattern": REQUIRED_TEXT_PATTERN}}}})

    object: ObjectId = Field(examples=["ball"])
    start: GraspId = Field(examples=[24])
    goal: GraspId = Field(examples=[27])
    reason: SkipReason = Field(description=(
        "could_not_do_it: the subject tried and could not; dropped_object: the object fell; "
        "other: say what in notes"))
    subject: Name = Field(default="", examples=["S1"],
                          description="required unless the reason is other")
    notes: Text = ""


class TokenCreate(_Strict):
    name: RequiredName = Field(min_length=1)
    role: Role


class ShowGrasp(_Strict):
    grasp: GraspId
    object: ObjectId | None = None


class PlaySequence(_Strict):
    grasps: list[GraspId] = Field(min_length=1, max_length=MAX_SEQUENCE_LENGTH,
                                  examples=[[22, 24, 29]])
    object: ObjectId | None = None
    loop: StrictBool = False


class StepCommand(_Strict):
    direction: Annotated[Literal[1, -1], BeforeValidator(_json_integer)] = 1


class CameraCommand(_Strict):
    view: CameraView = "reset"


class SpeedCommand(_Strict):
    speed: StrictFloat = Field(ge=SPEEDS[0], le=SPEEDS[1], allow_inf_nan=False, examples=[0.5],
                         description="playback speed factor (1: grasps held 0.8 s, moves 1 s)")


class ExecutionCreate(_Strict):
    """One attempt of the robot at a transition.

    From != to (422 otherwise: a hold never fails).
    """

    object: ObjectId = Field(examples=["ball"])
    from_grasp: GraspId = Field(validation_alias="from", examples=[24])
    to_grasp: GraspId = Field(validation_alias="to", examples=[14])
    success: StrictBool
    notes: Text = ""


class GloveFrame(_Strict):
    t: StrictFloat = Field(description="seconds, strictly increasing")
    q: list[StrictFloat] = Field(max_length=MAX_CHANNELS,
                                 description="one value per name in joints")


class GloveStreamCreate(_Strict):
    """A data-glove stream as JSON (the same as CSV: app/services/glove/streams.py)."""

    joints: list[Annotated[str, Field(max_length=MAX_NAME_LENGTH)]] = Field(
        max_length=MAX_CHANNELS, json_schema_extra={"minItems": 1},
        examples=[["FFJ3", "FFJ2", "THJ5"]],
        description="model joints (GET /hand) or channels of the lab's glove mapping")
    frames: list[GloveFrame] = Field(json_schema_extra={"minItems": 2}, description=(
        f"2 to {MAX_FRAMES} frames (more: 413), t strictly increasing, as many values in q as "
        "names in joints (422 otherwise)"))


class RecognitionCreate(GloveStreamCreate):
    object: ObjectId | None = Field(default=None, examples=["ball"],
                                    description="weighs down the grasps the object rules out")
    subject: RequiredName | None = Field(default=None, examples=["S1"], description=(
        "use the subject's calibrated postures, if any"))


class CalibrationCreate(GloveStreamCreate):
    grasps: list[GraspId] = Field(max_length=33, examples=[[24, 14, 27]],
                                  json_schema_extra={"minItems": 1, "uniqueItems": True},
                                  description="the grasps held, in the order held, each once")


#: Ids the id columns hold (32-bit signed `integer`, as in PostgreSQL) and offsets (64-bit);
#: larger values are a 422 naming the parameter, not a database error.
RecordId = Annotated[int, Path(ge=1, le=2**31 - 1)]
_GRASP = {"ge": -(2**31), "le": 2**31 - 1, "json_schema_extra": catalog_field("grasp")}
GraspPath = Annotated[int, Path(description="grasp number", **_GRASP)]
GraspParam = Annotated[int, Query(description="grasp number", **_GRASP)]
_OBJECT = {"max_length": MAX_OBJECT_ID_LENGTH, "json_schema_extra": catalog_field("object")}
ObjectPath = Annotated[str, Path(description="object id", **_OBJECT)]
ObjectParam = Annotated[str, Query(description="object id", **_OBJECT)]
ObjectFilter = Annotated[str | None, Query(description="object id; omit for every object",
                                           **_OBJECT)]
SubjectFilter = Annotated[str | None, Query(max_length=MAX_NAME_LENGTH)]
SubjectPrefixFilter = Annotated[str | None, Query(
    max_length=MAX_NAME_LENGTH, description="only subjects starting with this text, in any case")]
SubjectPath = Annotated[str, Path(max_length=MAX_NAME_LENGTH, description="subject id",
                                  json_schema_extra={"pattern": REQUIRED_TEXT_PATTERN})]
#: An Idempotency-Key header's value (services.idempotency.reserve checks the pattern).
IdempotencyKey = Annotated[str, Field(min_length=1, max_length=MAX_KEY_LENGTH,
                                      json_schema_extra={"pattern": KEY_PATTERN})]
PageSize = Annotated[int, Query(ge=1, le=MAX_PAGE_SIZE)]
Offset = Annotated[int, Query(ge=0, le=2**63 - 1)]
_BOOLEANS = {"true": True, "false": False}


def _true_or_false(value: object) -> object:
    """A query's boolean is spelled true or false: 1, yes or on are refused, not guessed."""
    if isinstance(value, str) and value not in _BOOLEANS:
        raise ValueError("allowed: true or false")
    return _BOOLEANS.get(value, value) if isinstance(value, str) else value


_ISO_DATE = re.compile(r"\d{4}-\d{2}-\d{2}")


def _iso_8601(value: object) -> object:
    """A query's date-time is ISO 8601: pydantic would also read a number as Unix time."""
    if isinstance(value, str) and not _ISO_DATE.match(value):
        raise ValueError("allowed: an ISO 8601 date-time such as 2026-05-01T12:00:00Z")
    return value


def _in_utc(moment: datetime) -> datetime:
    """The moment in UTC (naive = UTC): 0001-01-01T00:00+00:01 has no UTC date-time."""
    try:
        return moment.replace(tzinfo=UTC) if moment.tzinfo is None else moment.astimezone(UTC)
    except OverflowError:
        raise ValueError("allowed: a date-time from 0001-01-01 to 9999-12-31 in UTC") from None


QueryBool = Annotated[bool, BeforeValidator(_true_or_false)]
Moment = Annotated[datetime, BeforeValidator(_iso_8601), AfterValidator(_in_utc)]
