"""Changing the lab settings: the policy's hyperparameters and the Record queue's strategy.

Class probabilities, prior strengths, horizon (the policy's hyperparameters) and the strategy
ranking the Record queue.
"""

from __future__ import annotations

import math
from itertools import groupby

from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.repository import Hyperparameters, bump_revision, read_hyperparameters
from app.db.tables import DemonstrationRow, HyperparametersRow, PriorStrengthOverrideRow
from app.errors import Conflict, InvalidInput
from app.model.active.strategies import QUEUE_STRATEGIES
from app.services.auth import Identity, log_write
from app.services.lab.cache import LabCache

#: The horizons D the service plans with (the paper's is 5; each step costs an (N, N, N) table).
MIN_HORIZON, MAX_HORIZON = 1, 8
#: The largest prior strength h_i: a million imaginary demonstrations already outweighs any lab.
MAX_PRIOR_STRENGTH = 1e6
#: Which settings are valid, as the schema and docs/api.md state them.
VALIDITY_RULE = (f"{MIN_HORIZON} <= horizon <= {MAX_HORIZON}; 1 >= p_easy > p_complex > "
                 f"p_impossible = 0 (III-A.1: impossible means p = 0); 0 <= prior_strength, "
                 f"robot_prior_strength <= {MAX_PRIOR_STRENGTH:g} (0: the counts alone where "
                 "there are any)")


def _check_prior_strength(prior_strength: float, name: str = "prior_strength", *,
                          rule: str = "") -> None:
    """A prior strength is a finite pseudo-count in [0, MAX_PRIOR_STRENGTH]; `rule` ends the error.

    NaN would pass a plain `< 0` test.
    """
    if not (math.isfinite(prior_strength) and 0 <= prior_strength <= MAX_PRIOR_STRENGTH):
        raise InvalidInput(f"{name} must be a finite number from 0 to "
                           f"{MAX_PRIOR_STRENGTH:g}{rule}", ("body", name))


def _check_valid(settings: Hyperparameters, given: set[str]) -> None:
    """InvalidInput naming a field unless `settings` satisfy VALIDITY_RULE.

    The field is one of those `given`, where the rule involves one.
    """
    def refuse(names: tuple[str, ...], message: str) -> None:
        field = next((name for name in names if name in given), names[0])
        raise InvalidInput(f"{message} ({VALIDITY_RULE})", ("body", field))

    if not MIN_HORIZON <= settings.horizon <= MAX_HORIZON:
        refuse(("horizon",), f"horizon must be between {MIN_HORIZON} and {MAX_HORIZON}")
    if settings.p_impossible != 0:
        refuse(("p_impossible",), "p_impossible must be 0")
    if not (math.isfinite(settings.p_easy) and settings.p_easy <= 1):
        refuse(("p_easy",), "p_easy must be at most 1")
    if not (math.isfinite(settings.p_complex) and settings.p_complex > 0):
        refuse(("p_complex",), "p_complex must be greater than 0")
    if not settings.p_easy > settings.p_complex:
        refuse(("p_easy", "p_complex"), f"p_easy ({settings.p_easy:g}) must be greater than "
               f"p_complex ({settings.p_complex:g})")
    for name in ("prior_strength", "robot_prior_strength"):
        _check_prior_strength(getattr(settings, name), name, rule=f" ({VALIDITY_RULE})")


def _longest_standing_demonstration(session: Session) -> int:
    """The most transitions of a standing demonstration (consecutive repeats collapsed)."""
    sequences = session.scalars(select(DemonstrationRow.sequence).where(
        DemonstrationRow.retracted_at.is_(None)))
    return max((len(list(groupby(text.split("-")))) - 1 for text in sequences), default=0)


def update(
    *, session: Session, horizon: int | None = None, p_easy: float | None = None,
    p_complex: float | None = None, p_impossible: float | None = None,
    prior_strength: float | None = None, robot_prior_strength: float | None = None,
    query_strategy: str | None = None, identity: Identity | None = None,
) -> Hyperparameters:
    """Change any of the settings; the model is rebuilt on the next read.

    The settings that result must satisfy VALIDITY_RULE and name a queue strategy (else
    InvalidInput naming the field), and the horizon must leave every standing demonstration
    valid (else Conflict: they would be refused, and could not be retracted). Nothing changes on
    a refusal.
    """
    given = {name: value for name, value in (
        ("horizon", horizon), ("p_easy", p_easy), ("p_complex", p_complex),
        ("p_impossible", p_impossible), ("prior_strength", prior_strength),
        ("robot_prior_strength", robot_prior_strength)) if value is not None}
    _check_valid(read_hyperparameters(session).model_copy(update=given), set(given))
    if query_strategy is not None:
        if query_strategy not in QUEUE_STRATEGIES:
            raise InvalidInput(f"query_strategy must be one of {', '.join(QUEUE_STRATEGIES)}",
                               ("body", "query_strategy"))
        given["query_strategy"] = query_strategy
    if horizon is not None and horizon < (longest := _longest_standing_demonstration(session)):
        raise Conflict(f"a standing demonstration has {longest} transitions, more than horizon "
                       f"{horizon} allows: retract it first, or keep horizon >= {longest}",
                       ("body", "horizon"))
    bump_revision(session)
    row = session.get_one(HyperparametersRow, 1)
    for name, value in given.items():
        setattr(row, name, value)
    log_write(session, identity, "settings.update")
    session.flush()
    return read_hyperparameters(session)


def set_prior_strength(
    *, session: Session, cache: LabCache, object_id: str, prior_strength: float,
    state: int | None = None, goal: int | None = None, identity: Identity | None = None,
) -> None:
    """Override h_i for a whole object, or for one parent set (state and goal given)."""
    catalog = cache.current().catalog
    catalog.index_of_object(object_id, ("body", "object"))
    if (state is None) != (goal is None):
        raise InvalidInput("give both state and goal, or neither", ("body", "goal"))
    if state is not None:
        catalog.index_of_grasp(state, ("body", "state"))
        catalog.index_of_grasp(goal, ("body", "goal"))
    _check_prior_strength(prior_strength)
    bump_revision(session)
    key = (object_id, state or 0, goal or 0)
    row = session.get(PriorStrengthOverrideRow, key)
    if row is None:
        session.add(PriorStrengthOverrideRow(object_id=object_id, state=key[1], goal=key[2],
                                             prior_strength=prior_strength))
    else:
        row.prior_strength = prior_strength
    log_write(session, identity, "settings.prior_strength", f"{object_id} {key[1]} {key[2]}")
