"""Hyperparameter changes keep the settings valid (the API schema is not the only caller):
finite, in range, p_easy > p_complex > p_impossible = 0, a horizon every standing demonstration
fits."""

from __future__ import annotations

import math

import pytest

from app.db.engine import session_scope
from app.db.repository import read_hyperparameters
from app.errors import Conflict, InvalidInput
from app.services.lab import hyperparameters
from app.services.lab.cache import lab_cache
from app.services.recording import demonstrations


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, -1.0])
def test_prior_strength_must_be_finite_and_non_negative(database_url: str, value: float) -> None:
    cache = lab_cache(database_url)
    with session_scope(database_url) as session:
        before = read_hyperparameters(session)
    with pytest.raises(InvalidInput, match="prior_strength"), \
            session_scope(database_url, write=True) as session:
        hyperparameters.update(session=session, prior_strength=value)
    with pytest.raises(InvalidInput, match="prior_strength"), \
            session_scope(database_url, write=True) as session:
        hyperparameters.set_prior_strength(session=session, cache=cache, object_id="ball",
                                           prior_strength=value)
    with session_scope(database_url) as session:
        assert read_hyperparameters(session) == before
    assert cache.current().model.prior_strength.min() == before.prior_strength


@pytest.mark.parametrize(("change", "field"), [
    ({"p_easy": 0.1}, "p_easy"),                       # below the stored p_complex 0.2
    ({"p_complex": 0.8}, "p_complex"),                 # equal to the stored p_easy
    ({"p_complex": 0.0}, "p_complex"),
    ({"p_impossible": 0.1}, "p_impossible"),
    ({"p_easy": 1.5}, "p_easy"),
    ({"p_easy": 0.3, "p_complex": 0.5}, "p_easy"),
    ({"horizon": 0}, "horizon"),
    ({"horizon": 9}, "horizon"),
    ({"robot_prior_strength": 2e6}, "robot_prior_strength"),
    # The example: horizon 1 with every class probability 0.
    ({"horizon": 1, "p_easy": 0.0, "p_complex": 0.0, "p_impossible": 0.0,
      "prior_strength": 0.0}, "p_complex"),
])
def test_invalid_settings_are_refused_naming_the_field(database_url: str, change: dict,
                                                       field: str) -> None:
    with session_scope(database_url) as session:
        before = read_hyperparameters(session)
    with pytest.raises(InvalidInput) as refused, \
            session_scope(database_url, write=True) as session:
        hyperparameters.update(session=session, **change)
    assert refused.value.location == ("body", field)
    assert "p_easy > p_complex > p_impossible = 0" in refused.value.message
    with session_scope(database_url) as session:
        assert read_hyperparameters(session) == before


@pytest.mark.parametrize("change", [
    {"p_easy": 1.0, "p_complex": 0.01}, {"p_easy": 0.5, "p_complex": 0.4}, {"horizon": 8},
    {"horizon": 1}, {"prior_strength": 0.0, "robot_prior_strength": 0.0}, {"p_impossible": 0.0},
])
def test_valid_settings_are_stored(database_url: str, change: dict) -> None:
    with session_scope(database_url, write=True) as session:
        stored = hyperparameters.update(session=session, **change)
    assert stored.model_dump() | change == stored.model_dump()


def test_the_horizon_stays_long_enough_for_every_standing_demonstration(
        database_url: str) -> None:
    cache = lab_cache(database_url)
    with session_scope(database_url, write=True) as session:
        recorded = demonstrations.record(session=session, cache=cache,
                                         recording=demonstrations.Recording(object_id="ball",
                                         sequence=[24, 24, 14, 33, 27], subject="S1"))
    with pytest.raises(Conflict, match="3 transitions") as refused, \
            session_scope(database_url, write=True) as session:
        hyperparameters.update(session=session, horizon=2)
    assert refused.value.location == ("body", "horizon")
    with session_scope(database_url, write=True) as session:
        assert hyperparameters.update(session=session, horizon=3).horizon == 3
        demonstrations.retract(session=session, cache=cache, demonstration_id=recorded.id)
    with session_scope(database_url, write=True) as session:
        assert hyperparameters.update(session=session, horizon=1).horizon == 1
