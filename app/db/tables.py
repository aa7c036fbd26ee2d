"""SQLAlchemy tables of a lab: taxonomy seed, hyperparameters, demonstrations and counts.

Also the robot's executions.
"""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import (
    BigInteger,
    Boolean,
    CheckConstraint,
    Float,
    ForeignKey,
    Integer,
    MetaData,
    String,
    Text,
    UniqueConstraint,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

from app.db.types import UtcDateTime
from app.model.active.strategies import DEFAULT_QUEUE_STRATEGY
from app.model.robot import DEFAULT_EXECUTION_PRIOR_STRENGTH

NAMING_CONVENTION = {
    "ix": "ix_%(column_0_label)s",
    "uq": "uq_%(table_name)s_%(column_0_N_name)s",
    "ck": "ck_%(table_name)s_%(constraint_name)s",
    "fk": "fk_%(table_name)s_%(column_0_name)s_%(referred_table_name)s",
    "pk": "pk_%(table_name)s",
}


class Base(DeclarativeBase):
    """Declarative base with a naming convention (stable names for Alembic batch mode)."""

    metadata = MetaData(naming_convention=NAMING_CONVENTION)


class GraspRow(Base):
    """A Feix grasp type (seed_data/grasps.csv)."""

    __tablename__ = "grasps"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    name: Mapped[str] = mapped_column(String(64))
    category: Mapped[str] = mapped_column(String(16))
    opposition: Mapped[str] = mapped_column(String(16))
    thumb: Mapped[str] = mapped_column(String(16))
    virtual_fingers: Mapped[str] = mapped_column(String(32))
    object_shape: Mapped[str] = mapped_column(String(16))
    #: The part's extent in mm the grasp closes on, "low-high" (taxonomy.aperture_range).
    aperture: Mapped[str] = mapped_column(String(16))
    palm_contact: Mapped[bool] = mapped_column(Boolean)
    finger_posture: Mapped[str] = mapped_column(String(16))
    thumb_contact: Mapped[bool] = mapped_column(Boolean)


class ObjectRow(Base):
    """One of the lab's object types (seed_data/objects.toml)."""

    __tablename__ = "objects"

    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    position: Mapped[int] = mapped_column(Integer, unique=True)
    name: Mapped[str] = mapped_column(String(64))
    shape: Mapped[str] = mapped_column(String(16))
    size: Mapped[str] = mapped_column(String(16))
    rationale: Mapped[str] = mapped_column(Text, default="")


class InfeasibleGraspRow(Base):
    """A grasp impossible for an object (III-A.1, the binary object influence)."""

    __tablename__ = "infeasible_grasps"

    object_id: Mapped[str] = mapped_column(ForeignKey("objects.id"), primary_key=True)
    grasp_id: Mapped[int] = mapped_column(ForeignKey("grasps.id"), primary_key=True)


class ObjectPartRow(Base):
    """A grasp that holds a part of an object (seed_data/objects.toml).

    A transition between grasps that hold no part in common is impossible for the object.
    """

    __tablename__ = "object_parts"

    object_id: Mapped[str] = mapped_column(ForeignKey("objects.id"), primary_key=True)
    part: Mapped[str] = mapped_column(String(32), primary_key=True)
    grasp_id: Mapped[int] = mapped_column(ForeignKey("grasps.id"), primary_key=True)


class PartAdjacencyRow(Base):
    """Two parts of an object the hand slides between without letting go, stored both ways.

    Such as the bottle's body and neck.
    """

    __tablename__ = "part_adjacency"

    object_id: Mapped[str] = mapped_column(ForeignKey("objects.id"), primary_key=True)
    part: Mapped[str] = mapped_column(String(32), primary_key=True)
    adjacent_part: Mapped[str] = mapped_column(String(32), primary_key=True)


class TransitionClassRow(Base):
    """The class of a direct transition as the rules derive it, and the grasps it passes through.

    The listed grasps the hand passes through on it (transition_classes.csv).
    """

    __tablename__ = "transition_classes"

    from_grasp: Mapped[int] = mapped_column(ForeignKey("grasps.id"), primary_key=True)
    to_grasp: Mapped[int] = mapped_column(ForeignKey("grasps.id"), primary_key=True)
    transition_class: Mapped[str] = mapped_column(String(16))
    movements: Mapped[str] = mapped_column(Text, default="")
    #: What each movement does, in words, separated by app.seed.CHANGE_SEPARATOR.
    changes: Mapped[str] = mapped_column(Text, default="")
    rule: Mapped[str] = mapped_column(Text, default="")
    #: Grasp ids separated by spaces (app.seed.GRASP_SEPARATOR).
    intermediates: Mapped[str] = mapped_column(Text, default="")


#: The scope of a transition override that holds for every object.
ALL_OBJECTS = "*"


class TransitionOverrideRow(Base):
    """An expert override of a transition class; scope is an object id or ALL_OBJECTS."""

    __tablename__ = "transition_overrides"
    __table_args__ = (UniqueConstraint("scope", "from_grasp", "to_grasp"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    scope: Mapped[str] = mapped_column(String(32))
    from_grasp: Mapped[int] = mapped_column(ForeignKey("grasps.id"))
    to_grasp: Mapped[int] = mapped_column(ForeignKey("grasps.id"))
    transition_class: Mapped[str] = mapped_column(String(16))
    reason: Mapped[str] = mapped_column(Text, default="")
    created_at: Mapped[datetime] = mapped_column(UtcDateTime())


class TransitionOverrideEventRow(Base):
    """One change of an expert override (set, or undone back to the rule), with reason and token.

    The audit of the expert's page, kept when the override itself is undone.
    """

    __tablename__ = "transition_override_events"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), index=True)
    token_id: Mapped[int | None] = mapped_column(ForeignKey("api_tokens.id"), nullable=True)
    scope: Mapped[str] = mapped_column(String(32))
    from_grasp: Mapped[int] = mapped_column(ForeignKey("grasps.id"))
    to_grasp: Mapped[int] = mapped_column(ForeignKey("grasps.id"))
    #: "set" or "undo".
    change: Mapped[str] = mapped_column(String(8))
    #: The override's class before and after; None: no override (the rule decides).
    class_before: Mapped[str | None] = mapped_column(String(16), nullable=True)
    class_after: Mapped[str | None] = mapped_column(String(16), nullable=True)
    reason: Mapped[str] = mapped_column(Text, default="")


class HyperparametersRow(Base):
    """The single row of policy hyperparameters and the lab's model revision."""

    __tablename__ = "hyperparameters"
    __table_args__ = (CheckConstraint("id = 1", name="single_row"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    horizon: Mapped[int] = mapped_column(Integer)
    p_easy: Mapped[float] = mapped_column(Float)
    p_complex: Mapped[float] = mapped_column(Float)
    p_impossible: Mapped[float] = mapped_column(Float)
    prior_strength: Mapped[float] = mapped_column(Float)
    #: Imaginary trials behind the expert's guess of each p_ijm (the Beta prior of paper V).
    robot_prior_strength: Mapped[float] = mapped_column(
        Float, default=DEFAULT_EXECUTION_PRIOR_STRENGTH)
    #: Which strategy ranks the Record queue's queries
    #: (app.model.active.strategies.QUEUE_STRATEGIES).
    query_strategy: Mapped[str] = mapped_column(String(32), default=DEFAULT_QUEUE_STRATEGY)
    #: Bumped by every write that changes the model; caches compare it (one row, so writers
    #: serialise on it and counts can never be lost between concurrent submissions).
    revision: Mapped[int] = mapped_column(BigInteger, default=0)


class PriorStrengthOverrideRow(Base):
    """h_i for one object (state = goal = 0) or one parent set (state, goal, object)."""

    __tablename__ = "prior_strength_overrides"

    object_id: Mapped[str] = mapped_column(ForeignKey("objects.id"), primary_key=True)
    state: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    goal: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    prior_strength: Mapped[float] = mapped_column(Float)


class DemonstrationRow(Base):
    """One recorded human grasp sequence; retracted records stay, marked."""

    __tablename__ = "demonstrations"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    object_id: Mapped[str] = mapped_column(ForeignKey("objects.id"), index=True)
    sequence: Mapped[str] = mapped_column(String(256))
    start: Mapped[int] = mapped_column(Integer)
    goal: Mapped[int] = mapped_column(Integer)
    subject: Mapped[str] = mapped_column(String(128), index=True)
    operator: Mapped[str] = mapped_column(String(128), default="")
    notes: Mapped[str] = mapped_column(Text, default="")
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), index=True)
    retracted_at: Mapped[datetime | None] = mapped_column(UtcDateTime(), nullable=True)
    token_id: Mapped[int | None] = mapped_column(ForeignKey("api_tokens.id"), nullable=True)
    #: The data-glove stream the sequence was recognised from (POST /recognitions), if any.
    stream_id: Mapped[str | None] = mapped_column(String(128), nullable=True)


class QuerySkipRow(Base):
    """A query (parent set) the operator skipped for a subject, and why.

    A skip "could not do it" by several subjects is evidence that the transition is hard.
    """

    __tablename__ = "query_skips"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    object_id: Mapped[str] = mapped_column(ForeignKey("objects.id"), index=True)
    start: Mapped[int] = mapped_column(ForeignKey("grasps.id"))
    goal: Mapped[int] = mapped_column(ForeignKey("grasps.id"))
    subject: Mapped[str] = mapped_column(String(128), default="", index=True)
    #: One of services.skips.SKIP_REASONS.
    reason: Mapped[str] = mapped_column(String(32))
    notes: Mapped[str] = mapped_column(Text, default="")
    operator: Mapped[str] = mapped_column(String(128), default="")
    created_at: Mapped[datetime] = mapped_column(UtcDateTime(), index=True)
    token_id: Mapped[int | None] = mapped_column(ForeignKey("api_tokens.id"), nullable=True)


class CountRow(Base):
    """N_ij(S_t, T, O): how often `action` was observed in parent set (state, goal, object)."""

    __tablename__ = "counts"
    __table_args__ = (CheckConstraint("count >= 0", name="non_negative"),)

    object_id: Mapped[str] = mapped_column(ForeignKey("objects.id"), primary_key=True)
    state: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    goal: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    action: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    count: Mapped[int] = mapped_column(Integer, default=0)


class ExecutionRow(Base):
    """One attempt of the robot at the transition from_grasp -> to_grasp with an object."""

    __tablename__ = "executions"
    __table_args__ = (CheckConstraint("from_grasp <> to_grasp", name="moves"),)

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    object_id: Mapped[str] = mapped_column(ForeignKey("objects.id"), index=True)
    from_grasp: Mapped[int] = mapped_column(ForeignKey("grasps.id"))
    to_grasp: Mapped[int] = mapped_column(ForeignKey("grasps.id"))
    success: Mapped[bool] = mapped_column(Boolean)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime())
    token_id: Mapped[int | None] = mapped_column(ForeignKey("api_tokens.id"), nullable=True)
    notes: Mapped[str] = mapped_column(Text, default="")


class ApiTokenRow(Base):
    """An API token: only its SHA-256 is stored; the token itself is shown once at creation."""

    __tablename__ = "api_tokens"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    name: Mapped[str] = mapped_column(String(128))
    role: Mapped[str] = mapped_column(String(16))
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime())
    revoked_at: Mapped[datetime | None] = mapped_column(UtcDateTime(), nullable=True)


class WriteLogRow(Base):
    """Who changed what: one row per accepted write, in the write's own transaction."""

    __tablename__ = "write_log"

    id: Mapped[int] = mapped_column(Integer, primary_key=True)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime())
    token_id: Mapped[int | None] = mapped_column(ForeignKey("api_tokens.id"), nullable=True)
    action: Mapped[str] = mapped_column(String(64))
    target: Mapped[str] = mapped_column(String(256), default="")


class QueryClaimRow(Base):
    """A station's lease on a query (parent set) so no two stations record it at once."""

    __tablename__ = "query_claims"

    object_id: Mapped[str] = mapped_column(ForeignKey("objects.id"), primary_key=True)
    state: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    goal: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=False)
    token_id: Mapped[int | None] = mapped_column(ForeignKey("api_tokens.id"), nullable=True)
    station: Mapped[str] = mapped_column(String(128), default="")
    claimed_at: Mapped[datetime] = mapped_column(UtcDateTime())
    expires_at: Mapped[datetime] = mapped_column(UtcDateTime())


class IdempotencyKeyRow(Base):
    """The first answer to a POST carrying an Idempotency-Key, replayed on a retry."""

    __tablename__ = "idempotency_keys"

    key: Mapped[str] = mapped_column(String(128), primary_key=True)
    request_hash: Mapped[str] = mapped_column(String(64))
    status_code: Mapped[int] = mapped_column(Integer)
    response: Mapped[str] = mapped_column(Text)
    created_at: Mapped[datetime] = mapped_column(UtcDateTime())


class SubjectPostureRow(Base):
    """A grasp as one subject held it in their glove calibration: mean joint angles (rad)."""

    __tablename__ = "subject_postures"

    subject: Mapped[str] = mapped_column(String(128), primary_key=True)
    grasp_id: Mapped[int] = mapped_column(ForeignKey("grasps.id"), primary_key=True)
    #: JSON object {model joint name: angle in radians} over the joints the glove gave.
    angles: Mapped[str] = mapped_column(Text)
    frames: Mapped[int] = mapped_column(Integer)
    stream_id: Mapped[str] = mapped_column(String(128))
    calibrated_at: Mapped[datetime] = mapped_column(UtcDateTime())
    token_id: Mapped[int | None] = mapped_column(ForeignKey("api_tokens.id"), nullable=True)
