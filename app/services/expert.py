"""The expert's page (III-A.1): one object's transition classes, what an override would change.

One object's 33 x 33 transition classes with the movements and the rule behind each cell, what an
override of a cell would change in the policy and its plans, and the audit of the overrides.
"""

from __future__ import annotations

import inspect
from datetime import datetime

from pydantic import BaseModel, Field
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.repository import read_derived_rules, read_object_classes
from app.db.tables import (
    ALL_OBJECTS,
    ApiTokenRow,
    TransitionOverrideEventRow,
    TransitionOverrideRow,
)
from app.model.active.progress import changed_best_plans, changed_parent_sets, ranked_by_shift
from app.model.taxonomy import CLASS_OF_CODE
from app.model.transition_rules import (
    INFEASIBLE_GRASP,
    INTERMEDIATE_GRASP,
    OBJECT_OVERRIDE,
    OVERRIDE,
    PART_SLIDE,
    PARTS_APART,
    RULES,
    SLIDE_AND_REGRASP,
)
from app.services.lab.inputs import model_inputs
from app.services.lab.state import LabSnapshot
from app.services.planning import PlannedSequencePublic, public_sequence
from app.services.public import FromGrasp, ToGrasp
from app.services.transitions import checked_cell, checked_class

#: Changed parent sets and plans listed in an impact (all are counted).
IMPACT_LIMIT = 20

#: What each deciding rule means, in the words of app/model/transition_rules.py.
RULE_HELP: dict[str, str] = {
    **{rule.__name__: " ".join((inspect.getdoc(rule) or "").split()) for rule in RULES},
    INTERMEDIATE_GRASP: "Impossible: in every order of doing its movements one after another, "
                        "the hand stops at another listed grasp (the cell's intermediates), and "
                        "every object holding both grasps on one part holds those too: any "
                        "tentative of the transition uses an intermediate grasp (III-A.1).",
    OVERRIDE: "An expert override for every object.",
    PART_SLIDE: "Complex: the two grasps hold adjacent parts; the hand slides along the object "
                "with a loosened grip while it changes grasp by one movement, two movements "
                "with the object unstable in between (III-A.1).",
    SLIDE_AND_REGRASP: "Impossible: the two grasps hold adjacent parts and differ by two "
                       "movements or more besides the slide; the hand slides in one grasp and "
                       "re-forms the other on the new part: no direct move combines a slide "
                       "with two more movements while the grip is loose.",
    PARTS_APART: "Impossible: the two grasps hold parts of the object the hand cannot slide "
                 "between; it must let go of one to take the other, contact is stopped "
                 "(III-A.1).",
    OBJECT_OVERRIDE: "An expert override for this object.",
    INFEASIBLE_GRASP: "Impossible: one of the two grasps is impossible on this object "
                      "(III-A.1, the object's binary influence).",
}


class OverridePublic(BaseModel):
    """An override in force: its cell and scope, class, reason, when and by whom."""

    scope: str
    from_grasp: FromGrasp
    to_grasp: ToGrasp
    transition_class: str = Field(serialization_alias="class")
    reason: str
    created_at: datetime
    by: str = Field(description="the name of the token that set it ('' if unknown)")


class OverrideEventPublic(BaseModel):
    """One change of an override: set (class_before None: none before) or undone."""

    id: int
    created_at: datetime
    by: str
    scope: str
    from_grasp: FromGrasp
    to_grasp: ToGrasp
    change: str
    class_before: str | None
    class_after: str | None
    reason: str


class ExpertMatrixPublic(BaseModel):
    """One object's classes as rows `from` x columns `to`, with rules, movements and overrides.

    In the order of `grasps` (None on the diagonal: a hold), each cell's deciding rule and direct
    movements, and the overrides that apply to the object.
    """

    object: str
    grasps: list[int]
    classes: list[list[str | None]]
    rules: list[list[str | None]]
    movements: list[list[list[str]]] = Field(
        description="the in-hand movements of the direct transition (Elliott and Connolly, "
                    "plus finger gaiting), object independent")
    changes: list[list[list[str]]] = Field(
        description="what each movement does, in words, in the order of `movements`")
    intermediates: list[list[list[int]]] = Field(
        description="the listed grasps the hand passes through on the direct move")
    rule_help: dict[str, str]
    overrides: list[OverridePublic]


class PolicyChangePublic(BaseModel):
    """A parent set whose distribution over moves would change.

    The largest change of any q and the most probable move before and after (None: no move).
    """

    state: int
    goal: int
    shift: float
    action_before: int | None
    action_after: int | None


class PlanDifferencePublic(BaseModel):
    """A (start, goal) whose generated plan would change (None: no feasible plan)."""

    start: int
    goal: int
    before: PlannedSequencePublic | None
    after: PlannedSequencePublic | None


class OverrideImpactPublic(BaseModel):
    """What setting (or undoing) an override would do to one object, before it is stored.

    The cell's class, rule and p before and after, and the learned policy's parent sets and
    generated plans that change (the first IMPACT_LIMIT of each, largest change first).
    """

    object: str
    from_grasp: FromGrasp
    to_grasp: ToGrasp
    class_before: str
    class_after: str
    rule_before: str
    rule_after: str
    p_before: float
    p_after: float
    parent_sets_changed: int
    policy_changes: list[PolicyChangePublic]
    plans_changed: int
    plans: list[PlanDifferencePublic]


def _token_names(session: Session, ids: set[int | None]) -> dict[int | None, str]:
    known = {i for i in ids if i is not None}
    rows = session.execute(select(ApiTokenRow.id, ApiTokenRow.name)
                           .where(ApiTokenRow.id.in_(known))) if known else []
    return {None: "", **{token_id: name for token_id, name in rows}}


def matrix(session: Session, snapshot: LabSnapshot, *, object_id: str) -> ExpertMatrixPublic:
    """Given an object, return its 33 x 33 classes with rules, movements and overrides."""
    catalog = snapshot.catalog
    m = catalog.index_of_object(object_id, ("query", "object"))
    ids = [g.id for g in catalog.grasps]
    derived = read_derived_rules(session)
    codes, rules = snapshot.class_codes[m], snapshot.classes.rule[m]
    names = snapshot.classes.rule_names

    def cell(i: int, j: int) -> tuple[str | None, str | None]:
        if i == j:
            return None, None
        return CLASS_OF_CODE[int(codes[i, j])].value, names[rules[i, j]]

    cells = [[cell(i, j) for j in range(len(ids))] for i in range(len(ids))]
    direct = [[derived.get((a, b)) for b in ids] for a in ids]
    rows = list(session.scalars(select(TransitionOverrideRow).where(
        TransitionOverrideRow.scope.in_((ALL_OBJECTS, object_id)))
        .order_by(TransitionOverrideRow.from_grasp, TransitionOverrideRow.to_grasp)))
    events = session.scalars(select(TransitionOverrideEventRow).where(
        TransitionOverrideEventRow.change == "set",
        TransitionOverrideEventRow.scope.in_((ALL_OBJECTS, object_id)))
        .order_by(TransitionOverrideEventRow.id))
    setters = {(e.scope, e.from_grasp, e.to_grasp): e.token_id for e in events}
    names_of = _token_names(session, set(setters.values()))
    return ExpertMatrixPublic(
        object=object_id, grasps=ids,
        classes=[[c for c, _ in row] for row in cells],
        rules=[[r for _, r in row] for row in cells],
        movements=[[[mv.value for mv in d.movements] if d else [] for d in row] for row in direct],
        changes=[[list(d.changes) if d else [] for d in row] for row in direct],
        intermediates=[[list(d.intermediates) if d else [] for d in row] for row in direct],
        rule_help={name: RULE_HELP.get(name, name) for name in names},
        overrides=[OverridePublic(
            scope=r.scope, from_grasp=r.from_grasp, to_grasp=r.to_grasp,
            transition_class=r.transition_class, reason=r.reason, created_at=r.created_at,
            by=names_of.get(setters.get((r.scope, r.from_grasp, r.to_grasp)), ""))
            for r in rows])


def override_events(
    session: Session, *, object_id: str | None = None, limit: int = 100
) -> list[OverrideEventPublic]:
    """The override changes (of this object and of every object), newest first."""
    query = select(TransitionOverrideEventRow).order_by(TransitionOverrideEventRow.id.desc())
    if object_id is not None:
        query = query.where(TransitionOverrideEventRow.scope.in_((ALL_OBJECTS, object_id)))
    events = list(session.scalars(query.limit(limit)))
    names_of = _token_names(session, {e.token_id for e in events})
    return [OverrideEventPublic(
        id=e.id, created_at=e.created_at, by=names_of.get(e.token_id, ""), scope=e.scope,
        from_grasp=e.from_grasp, to_grasp=e.to_grasp, change=e.change,
        class_before=e.class_before, class_after=e.class_after, reason=e.reason)
        for e in events]


def override_impact(
    session: Session, snapshot: LabSnapshot, *, object_id: str, from_grasp: int, to_grasp: int,
    transition_class: str | None,
) -> OverrideImpactPublic:
    """What overriding the object's cell would change in the learned policy and its plans.

    With `transition_class` (None: undoing its override), in the learned policy (eqs. 15-17) and its
    generated plans (II-D). The object's model is rebuilt through the same model-input builder as
    the lab's.
    """
    catalog = snapshot.catalog
    checked_cell(catalog, from_grasp, to_grasp, object_id, ("query", "object"))
    proposed = None if transition_class is None else checked_class(
        transition_class, ("query", "class"))
    m = catalog.index_of_object(object_id, ("query", "object"))
    i, j = catalog.index_of_grasp(from_grasp, ()), catalog.index_of_grasp(to_grasp, ())
    classes = read_object_classes(session, catalog,
                                  change=(object_id, from_grasp, to_grasp, proposed))
    block = slice(m, m + 1)
    after = model_inputs(
        grasps=catalog.grasps, objects=catalog.objects[block], class_codes=classes.codes[block],
        hyperparameters=snapshot.hyperparameters,
        prior_strength=snapshot.model.prior_strength[block],
        counts=snapshot.model.counts[block],
    ).build()
    before_q = snapshot.model.object_policy("learned", m).q
    after_q = after.object_policy("learned", 0).q
    changed = changed_parent_sets(before_q, after_q)
    plans = ranked_by_shift(changed_best_plans(
        before_q, after_q, snapshot.model.success[m], snapshot.model.horizon,
        learned_success=after.success[0]))
    ids = catalog.grasp_ids

    def grasp_or_none(index: int) -> int | None:
        return None if index < 0 else catalog.grasps[index].id

    names = snapshot.classes.rule_names
    return OverrideImpactPublic(
        object=object_id, from_grasp=from_grasp, to_grasp=to_grasp,
        class_before=CLASS_OF_CODE[int(snapshot.class_codes[m, i, j])].value,
        class_after=CLASS_OF_CODE[int(classes.codes[m, i, j])].value,
        rule_before=names[snapshot.classes.rule[m, i, j]],
        rule_after=classes.rule_names[classes.rule[m, i, j]],
        p_before=float(snapshot.model.success[m, i, j]), p_after=float(after.success[0, i, j]),
        parent_sets_changed=len(changed.state),
        policy_changes=[PolicyChangePublic(
            state=catalog.grasps[s].id, goal=catalog.grasps[g].id, shift=float(d),
            action_before=grasp_or_none(int(a)), action_after=grasp_or_none(int(b)))
            for s, g, d, a, b in list(zip(changed.state, changed.goal, changed.shift,
                                          changed.action_before, changed.action_after,
                                          strict=True))[:IMPACT_LIMIT]],
        plans_changed=len(plans),
        plans=[PlanDifferencePublic(
            start=ids([p.start])[0], goal=ids([p.goal])[0],
            before=None if p.initial is None else public_sequence(catalog, p.initial, m),
            after=None if p.learned is None else public_sequence(catalog, p.learned, m))
            for p in plans[:IMPACT_LIMIT]],
    )
