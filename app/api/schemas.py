"""Request and response bodies of the REST API (XCreate in, XPublic out)."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated, Literal

from fastapi import Path, Query
from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictInt

from app.model.planning import PlanOrder

GraspId = Annotated[StrictInt, Field(description="Feix taxonomy grasp number (1-33)")]
PolicyParam = Literal["initial", "learned", "robot"]
OrderParam = Annotated[PlanOrder, Query(
    description="policy (default): the policy's generation first (II-D), then the sequences "
                "that stray least from its choices; success: by success probability (product "
                "of p); likelihood: by policy probability (product of q)")]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class GraspPublic(BaseModel):
    id: int
    name: str
    category: str
    opposition: str
    thumb: str
    virtual_fingers: str
    object_shape: str
    aperture: str
    palm_contact: bool


class ObjectPartPublic(BaseModel):
    name: str
    grasps: list[int] = Field(description="the grasps that hold this part")


class ObjectPublic(BaseModel):
    id: str
    name: str
    shape: str
    size: str
    rationale: str
    infeasible_grasps: list[int]
    parts: list[ObjectPartPublic] = Field(
        description="a transition between grasps that hold no part in common is impossible")


class TransitionPublic(BaseModel):
    object: str
    from_grasp: int = Field(serialization_alias="from")
    to_grasp: int = Field(serialization_alias="to")
    transition_class: str = Field(serialization_alias="class")
    p: float
    overridden: bool
    rule: str = Field(description="the rule or override that decided the class "
                                  "(app/model/taxonomy.py)")


class PlannedSequencePublic(BaseModel):
    grasps: list[int]
    policy_probability: float = Field(
        description="product of q along the sequence: how probable a human performs it")
    success_probability: float = Field(
        description="product of p along the sequence (eq. 13): the chance the hand succeeds")
    choice_score: float = Field(
        description="product over its steps of q(step) / max q at that step: 1 when every step "
                    "is the policy's most probable action")


class PlanPublic(BaseModel):
    start: int
    goal: int
    object: str
    policy: str
    order: PlanOrder = Field(
        description="policy: the policy's own generation first, then the sequences of highest "
                    "choice score; success: by success probability; likelihood: by policy "
                    "probability")
    sequences: list[PlannedSequencePublic]
    reason: str | None = Field(default=None, description="why there is no sequence, if none")


class SamplesPublic(BaseModel):
    start: int
    goal: int
    object: str
    policy: str
    order: PlanOrder | None = Field(
        default=None, description="the order the samples are sorted by; null: as drawn")
    seed: int
    sequences: list[list[int]]


class QueryPublic(BaseModel):
    object: str
    start: int
    goal: int
    normalized_entropy: float
    entropy: float
    actions: int
    demonstrations: int


class ParentSetEntropyPublic(BaseModel):
    object: str
    start: int
    goal: int
    initial: float
    learned: float
    demonstrations: int


class DemonstrationCreate(_Strict):
    object: str = Field(max_length=64, examples=["ball"])
    sequence: list[GraspId] = Field(max_length=64, examples=[[22, 24, 29]])
    subject: str = Field(max_length=1000, examples=["S1"])
    notes: str = Field(default="", max_length=10000)
    operator: str = Field(default="", max_length=1000)
    stream_id: str | None = Field(default=None, max_length=128, description=(
        "the data-glove stream the sequence was recognised from (POST /recognitions)"))


class ParentSetKey(BaseModel):
    state: int
    goal: int
    action: int


class DemonstrationRecorded(BaseModel):
    id: int
    start: int
    goal: int
    updated: list[ParentSetKey]
    novel: list[ParentSetKey]


class DemonstrationPublic(BaseModel):
    id: int
    object: str
    sequence: list[int]
    start: int
    goal: int
    subject: str
    operator: str
    notes: str
    created_at: datetime
    retracted_at: datetime | None
    stream_id: str | None = None


class DemonstrationPage(BaseModel):
    items: list[DemonstrationPublic]
    total: int
    offset: int
    limit: int


class TransitionOverrideCreate(_Strict):
    transition_class: Literal["easy", "complex", "impossible"] = Field(
        validation_alias="class", serialization_alias="class")
    object: str | None = Field(default=None, max_length=64,
                               description="one object id, or omitted for every object")
    reason: str = Field(default="", max_length=4000)


class TransitionOverridePublic(BaseModel):
    scope: str
    from_grasp: int = Field(serialization_alias="from")
    to_grasp: int = Field(serialization_alias="to")
    transition_class: str = Field(serialization_alias="class")
    reason: str


class HyperparametersPublic(BaseModel):
    horizon: int
    p_easy: float
    p_complex: float
    p_impossible: float
    prior_strength: float
    robot_prior_strength: float = Field(
        description="imaginary trials behind the expert's guess of each p_ijm (Beta prior)")


class HyperparametersUpdate(_Strict):
    horizon: StrictInt | None = Field(default=None, ge=1, le=8)
    p_easy: float | None = Field(default=None, ge=0, le=1)
    p_complex: float | None = Field(default=None, ge=0, le=1)
    p_impossible: float | None = Field(default=None, ge=0, le=1)
    prior_strength: float | None = Field(default=None, ge=0, le=1e6)
    robot_prior_strength: float | None = Field(default=None, ge=0, le=1e6)


class PriorStrengthCreate(_Strict):
    object: str = Field(max_length=64)
    state: StrictInt | None = None
    goal: StrictInt | None = None
    prior_strength: float = Field(ge=0, le=1e6)


class Health(BaseModel):
    status: Literal["ok"]
    revision: int
    database: str


class ClaimCreate(_Strict):
    object: str | None = Field(default=None, max_length=64,
                               description="only queries of this object; omitted: any object")
    station: str = Field(default="", max_length=128, description="a name for the station")
    lease_seconds: StrictInt | None = Field(default=None, ge=1, le=24 * 3600)


class ClaimPublic(BaseModel):
    query: QueryPublic
    station: str
    expires_at: datetime


class TokenCreate(_Strict):
    name: str = Field(min_length=1, max_length=128)
    role: Literal["operator", "admin", "robot"]


class TokenPublic(BaseModel):
    id: int
    name: str
    role: str
    created_at: datetime
    revoked_at: datetime | None


class TokenCreated(TokenPublic):
    token: str = Field(description="shown once; only its hash is stored")


class ViewerInfo(BaseModel):
    enabled: bool
    port: int | None = Field(description="port of viser's websocket on this host; None if off")
    sessions: int


class ViewerSessionCreated(BaseModel):
    session: str
    port: int


class ViewCommandPublic(BaseModel):
    kind: Literal["idle", "grasp", "sequence"]
    grasps: list[int]
    object: str | None
    loop: bool


class ViewStatusPublic(BaseModel):
    session: str
    clients: int = Field(description="browser views connected to this session")
    command: ViewCommandPublic
    playing: bool
    paused: bool
    frame: int
    frames: int
    grasp_position: float = Field(description="grasps passed since the first (1.5: half way "
                                              "from the second to the third)")


class ShowGrasp(_Strict):
    grasp: GraspId
    object: str | None = Field(default=None, max_length=64)


class PlaySequence(_Strict):
    grasps: list[GraspId] = Field(max_length=64, examples=[[22, 24, 29]])
    object: str | None = Field(default=None, max_length=64)
    loop: bool = False


class StepCommand(_Strict):
    direction: Literal[1, -1] = 1


class HistogramPublic(BaseModel):
    edges: list[float]
    counts: list[int]


class EntropyReportPublic(BaseModel):
    object: str
    parent_sets: int
    changed: int
    increased: int = Field(description="parent sets whose H' rose through learning")
    initial: HistogramPublic
    learned: HistogramPublic
    difference: HistogramPublic = Field(
        description="Delta = H'_initial - H'_learned over the changed parent sets")


class PlanChangePublic(BaseModel):
    start: int
    goal: int
    initial: PlannedSequencePublic | None
    learned: PlannedSequencePublic | None


class SubjectCountPublic(BaseModel):
    subject: str
    demonstrations: int
    retracted: int


class GraphNodePublic(BaseModel):
    id: int
    name: str
    category: str
    group: str
    x: float
    y: float


class GraphEdgePublic(BaseModel):
    first: int
    second: int
    forward: str
    backward: str


class TransitionGraphPublic(BaseModel):
    object: str | None
    hubs: list[int] = Field(description="groupA of the paper: grasps linked to every group")
    groups: dict[str, list[int]] = Field(description="'A' (the hubs, if any), 'B', 'C', ...")
    nodes: list[GraphNodePublic]
    edges: list[GraphEdgePublic]


class ExecutionCreate(_Strict):
    object: str = Field(max_length=64, examples=["ball"])
    from_grasp: GraspId = Field(validation_alias="from", examples=[24])
    to_grasp: GraspId = Field(validation_alias="to", examples=[14])
    success: StrictBool
    notes: str = Field(default="", max_length=10000)


class ExecutionPublic(BaseModel):
    id: int
    object: str
    from_grasp: int = Field(serialization_alias="from")
    to_grasp: int = Field(serialization_alias="to")
    success: bool
    notes: str
    created_at: datetime


class ExecutionPage(BaseModel):
    items: list[ExecutionPublic]
    total: int
    offset: int
    limit: int


class TransitionEstimatePublic(BaseModel):
    object: str
    from_grasp: int = Field(serialization_alias="from")
    to_grasp: int = Field(serialization_alias="to")
    successes: int
    failures: int
    p_expert: float = Field(description="the expert class's p (0 if ruled out for the object)")
    alpha: float
    beta: float
    p: float = Field(description="posterior mean of p_ijm, Beta(alpha, beta)")
    sd: float = Field(description="posterior standard deviation of p_ijm")


class QueryKeyPublic(BaseModel):
    start: int
    goal: int


class StoppingPublic(BaseModel):
    best_query: QueryKeyPublic | None
    best_gain: float = Field(description="expected KL reduction (nats) of the best next query")
    batch: list[QueryKeyPublic]
    batch_size: int
    batch_gain: float = Field(description="expected gain (nats) of the next batch")
    threshold: float
    stop: bool = Field(description="best_gain < threshold, or nothing left to ask")


class ParentSetAgreementPublic(BaseModel):
    start: int
    goal: int
    subjects: int
    observations: int
    divergence: float = Field(description="weighted Jensen-Shannon divergence of the subjects' "
                                          "posteriors (nats; 0 when they agree)")


class AgreementSummaryPublic(BaseModel):
    compared_parent_sets: int = Field(description="parent sets demonstrated by >= 2 subjects")
    mean_divergence: float
    max_divergence: float
    most_disputed: ParentSetAgreementPublic | None


class ObjectProgressPublic(BaseModel):
    object: str
    demonstrations: int = Field(description="standing (not retracted) demonstrations")
    subjects: int
    stopping: StoppingPublic
    agreement: AgreementSummaryPublic


class AgreementPublic(BaseModel):
    object: str
    subjects: int
    parent_sets: list[ParentSetAgreementPublic]

#: Ids the id columns hold (32-bit signed `integer`, as in PostgreSQL) and offsets (64-bit);
#: larger values are a 422 naming the parameter, not a database error.
RecordId = Annotated[int, Path(ge=1, le=2**31 - 1)]
GraspPath = Annotated[int, Path(ge=-(2**31), le=2**31 - 1, description="grasp number (1-33)")]
ObjectPath = Annotated[str, Path(max_length=64)]
Offset = Annotated[int, Query(ge=0, le=2**63 - 1)]
