"""One builder of the model's inputs: the seed files and a freshly seeded database give the same
model inputs, and both agree with the taxonomy's own matrices."""

from __future__ import annotations

import numpy as np

from app.db.engine import session_scope
from app.db.repository import read_hyperparameters, read_object_classes
from app.model.taxonomy import PAPER_CLASS_PROBABILITIES, feasibility_matrix
from app.seed import load_seed
from app.services.lab.catalog import load_catalog
from app.services.lab.inputs import model_inputs, seed_inputs


def _off_diagonal(p: np.ndarray) -> np.ndarray:
    """p with its diagonal (holds: eq. 8 makes them certain, whatever the class) set to 0."""
    p = p.copy()
    p[:, np.arange(p.shape[1]), np.arange(p.shape[1])] = 0.0
    return p


def test_the_seed_and_the_seeded_database_give_the_same_inputs(database_url: str) -> None:
    seed = load_seed()
    from_seed = seed_inputs(seed)
    with session_scope(database_url) as session:
        catalog = load_catalog(session)
        classes = read_object_classes(session, catalog)
        from_database = model_inputs(grasps=catalog.grasps, objects=catalog.objects,
                                     class_codes=classes.codes,
                                     hyperparameters=read_hyperparameters(session))
    n = len(seed.grasps)
    expert = seed.object_classes.probabilities(PAPER_CLASS_PROBABILITIES)  # (M, N, N)
    assert expert.shape == (len(seed.objects), n, n)
    np.testing.assert_array_equal(_off_diagonal(from_seed.transition_p), expert)
    np.testing.assert_array_equal(_off_diagonal(from_database.transition_p), expert)
    np.testing.assert_array_equal(from_seed.feasible, feasibility_matrix(seed.objects, n))
    np.testing.assert_array_equal(from_database.feasible, from_seed.feasible)
    assert from_seed.horizon == from_database.horizon == 5
    assert from_seed.prior_strength == from_database.prior_strength == 30.0
    assert from_seed.counts is None
    np.testing.assert_array_equal(from_seed.build().success, from_database.build().success)
