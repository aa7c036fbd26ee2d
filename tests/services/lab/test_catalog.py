"""The catalog translates ids to array positions, naming what is allowed when it cannot."""

from __future__ import annotations

import pytest

from app.db.engine import session_scope
from app.errors import InvalidInput
from app.services.lab.catalog import Catalog, ObjectPublic, load_catalog


@pytest.fixture
def catalog(database_url: str) -> Catalog:
    with session_scope(database_url) as session:
        return load_catalog(session)


def test_ids_and_positions(catalog: Catalog) -> None:
    assert [g.id for g in catalog.grasps] == list(range(1, 34))
    assert catalog.index_of_grasp(24, ("query", "start")) == 23
    assert catalog.grasp_ids([0, 23, 32]) == [1, 24, 33]
    assert catalog.objects[catalog.index_of_object("ball", ("query", "object"))].id == "ball"


@pytest.mark.parametrize("grasp", [0, 34, True, "24", 24.0, None])
def test_an_unknown_grasp_names_the_range(catalog: Catalog, grasp: object) -> None:
    with pytest.raises(InvalidInput, match="allowed: integers 1-33") as refused:
        catalog.index_of_grasp(grasp, ("body", "sequence", 2))
    assert refused.value.location == ("body", "sequence", 2)


def test_an_unknown_object_names_the_objects(catalog: Catalog) -> None:
    with pytest.raises(InvalidInput, match="allowed: key, mug_handle, mug_body, pen"):
        catalog.index_of_object("spoon", ("query", "object"))


def test_the_public_object_lists_its_impossible_grasps_in_order(catalog: Catalog) -> None:
    ball = catalog.objects[catalog.index_of_object("ball", ())]
    public = ObjectPublic.from_object(ball)
    assert public.infeasible_grasps == sorted(ball.infeasible_grasps)
    assert (public.id, public.name, public.rationale) == (ball.id, ball.name, ball.rationale)
