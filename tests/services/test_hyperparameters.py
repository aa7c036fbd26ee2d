"""Hyperparameter changes refuse non-finite values (the API schema is not the only caller)."""

from __future__ import annotations

import math

import pytest

from app.db.engine import session_scope
from app.db.repository import read_hyperparameters
from app.services import hyperparameters
from app.services.errors import InvalidInput
from app.services.lab_cache import lab_cache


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
