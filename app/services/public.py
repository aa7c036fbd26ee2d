"""Shapes shared by the services' public answers: a page of a listing, a transition's grasps."""

from __future__ import annotations

from typing import Annotated, Generic, TypeVar

from pydantic import BaseModel, Field

Item = TypeVar("Item", bound=BaseModel)

#: The grasp id a transition starts from, `from` in JSON (a Python keyword, so not the name).
FromGrasp = Annotated[int, Field(serialization_alias="from")]
#: The grasp id a transition ends in, `to` in JSON.
ToGrasp = Annotated[int, Field(serialization_alias="to")]


class Page(BaseModel, Generic[Item]):
    """A page of a listing, newest first, and how many match in all.

    Subclassed per item (`SkipPage(Page[SkipPublic])`), so each page keeps its name in the schema.
    """

    items: list[Item]
    total: int
    offset: int
    limit: int

