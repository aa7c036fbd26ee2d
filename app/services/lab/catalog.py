"""The lab's grasps and objects as stored, with the id <-> array index translation."""

from __future__ import annotations

from dataclasses import dataclass

from pydantic import BaseModel, Field
from sqlalchemy import select
from sqlalchemy.orm import Session

from app.db.tables import GraspRow, InfeasibleGraspRow, ObjectPartRow, ObjectRow, PartAdjacencyRow
from app.errors import InvalidInput
from app.model.taxonomy import Grasp, GraspObject, ObjectPart


class ObjectPartPublic(BaseModel):
    """A part of an object, the grasps that hold it (ascending), and the parts it slides to.

    The parts the hand slides to from it.
    """

    name: str
    grasps: list[int] = Field(description="the grasps that hold this part")
    adjacent: list[str] = Field(
        description="the parts the hand reaches from this one by sliding along the object")


class ObjectPublic(BaseModel):
    """One of the lab's objects, the grasps impossible on it and its parts.

    Grasps in ascending order.
    """

    id: str
    name: str
    shape: str
    size: str
    rationale: str
    infeasible_grasps: list[int]
    parts: list[ObjectPartPublic] = Field(
        description="every possible grasp holds one part; a transition between grasps on "
                    "parts that are not adjacent is impossible (the hand must let go)")

    @classmethod
    def from_object(cls, item: GraspObject) -> ObjectPublic:
        """The public form of a catalog object."""
        return cls(id=item.id, name=item.name, shape=item.shape, size=item.size,
                   rationale=item.rationale, infeasible_grasps=sorted(item.infeasible_grasps),
                   parts=[ObjectPartPublic(name=p.name, grasps=sorted(p.grasps),
                                           adjacent=sorted(p.adjacent)) for p in item.parts])


@dataclass(frozen=True, slots=True)
class Catalog:
    """Grasps ordered by id and objects ordered by position: array index = position in these."""

    grasps: tuple[Grasp, ...]
    objects: tuple[GraspObject, ...]

    def index_of_grasp(self, grasp_id: object, location: tuple[str | int, ...]) -> int:
        """The array index of a grasp id; InvalidInput naming `location` if there is none."""
        if isinstance(grasp_id, int) and not isinstance(grasp_id, bool):
            for index, grasp in enumerate(self.grasps):
                if grasp.id == grasp_id:
                    return index
        raise InvalidInput(
            f"unknown grasp {grasp_id!r}; allowed: integers "
            f"{self.grasps[0].id}-{self.grasps[-1].id} (the Feix taxonomy numbers)",
            location,
        )

    def index_of_object(self, object_id: object, location: tuple[str | int, ...]) -> int:
        """The array index of an object id; InvalidInput naming `location` if there is none."""
        for index, item in enumerate(self.objects):
            if item.id == object_id:
                return index
        allowed = ", ".join(o.id for o in self.objects)
        raise InvalidInput(f"unknown object {object_id!r}; allowed: {allowed}", location)

    def grasp_ids(self, indices: tuple[int, ...] | list[int]) -> list[int]:
        """Grasp ids of array indices."""
        return [self.grasps[i].id for i in indices]


def load_catalog(session: Session) -> Catalog:
    """Read the grasps, objects, their infeasible grasps and their parts."""
    grasps = tuple(
        Grasp(id=r.id, name=r.name, category=r.category, opposition=r.opposition, thumb=r.thumb,
              virtual_fingers=r.virtual_fingers, object_shape=r.object_shape,
              aperture=r.aperture, palm_contact=r.palm_contact,
              finger_posture=r.finger_posture, thumb_contact=r.thumb_contact)
        for r in session.scalars(select(GraspRow).order_by(GraspRow.id))
    )
    infeasible: dict[str, set[int]] = {}
    for row in session.scalars(select(InfeasibleGraspRow)):
        infeasible.setdefault(row.object_id, set()).add(row.grasp_id)
    parts: dict[str, dict[str, set[int]]] = {}
    for part in session.scalars(select(ObjectPartRow)):
        parts.setdefault(part.object_id, {}).setdefault(part.part, set()).add(part.grasp_id)
    adjacent: dict[tuple[str, str], set[str]] = {}
    for link in session.scalars(select(PartAdjacencyRow)):
        adjacent.setdefault((link.object_id, link.part), set()).add(link.adjacent_part)
    objects = tuple(
        GraspObject(id=r.id, name=r.name, shape=r.shape, size=r.size,
                    infeasible_grasps=frozenset(infeasible.get(r.id, ())), rationale=r.rationale,
                    parts=tuple(ObjectPart(name, frozenset(held),
                                           frozenset(adjacent.get((r.id, name), ())))
                                for name, held in sorted(parts.get(r.id, {}).items())))
        for r in session.scalars(select(ObjectRow).order_by(ObjectRow.position))
    )
    return Catalog(grasps=grasps, objects=objects)
