"""Changing the lab settings: class probabilities, prior strengths, horizon (the policy's
hyperparameters) and the strategy ranking the Record queue."""

from __future__ import annotations

import math

from sqlalchemy.orm import Session

from app.db.repository import Hyperparameters, bump_revision, read_hyperparameters
from app.db.tables import HyperparametersRow, PriorStrengthOverrideRow
from app.model.strategies import QUEUE_STRATEGIES
from app.services.auth import Identity, log_write
from app.services.errors import InvalidInput
from app.services.lab_cache import LabCache

MAX_HORIZON = 8


def _check_prior_strength(prior_strength: float, name: str = "prior_strength") -> None:
    """A prior strength is a finite pseudo-count >= 0 (NaN would pass a plain `< 0` test)."""
    if not (math.isfinite(prior_strength) and prior_strength >= 0):
        raise InvalidInput(f"{name} must be a finite number >= 0", ("body", name))


def update(
    *, session: Session, horizon: int | None = None, p_easy: float | None = None,
    p_complex: float | None = None, p_impossible: float | None = None,
    prior_strength: float | None = None, robot_prior_strength: float | None = None,
    query_strategy: str | None = None, identity: Identity | None = None,
) -> Hyperparameters:
    """Change any of the settings; the model is rebuilt on the next read."""
    bump_revision(session)
    row = session.get_one(HyperparametersRow, 1)
    for name, value in (("p_easy", p_easy), ("p_complex", p_complex),
                        ("p_impossible", p_impossible)):
        if value is not None:
            if not 0.0 <= value <= 1.0:
                raise InvalidInput(f"{name} must lie in [0, 1]", ("body", name))
            setattr(row, name, value)
    if prior_strength is not None:
        _check_prior_strength(prior_strength)
        row.prior_strength = prior_strength
    if robot_prior_strength is not None:
        _check_prior_strength(robot_prior_strength, "robot_prior_strength")
        row.robot_prior_strength = robot_prior_strength
    if horizon is not None:
        if not 1 <= horizon <= MAX_HORIZON:
            raise InvalidInput(f"horizon must be between 1 and {MAX_HORIZON}", ("body", "horizon"))
        row.horizon = horizon
    if query_strategy is not None:
        if query_strategy not in QUEUE_STRATEGIES:
            raise InvalidInput(f"query_strategy must be one of {', '.join(QUEUE_STRATEGIES)}",
                               ("body", "query_strategy"))
        row.query_strategy = query_strategy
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
