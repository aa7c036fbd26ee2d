"""Request bodies of the data-glove operations (the answers are the service's dataclasses)."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field

from app.api.schemas import GraspId
from app.services.glove_streams import MAX_CHANNELS

ChannelName = Annotated[str, Field(max_length=64)]


class GloveFrame(BaseModel):
    model_config = ConfigDict(extra="forbid")

    t: float = Field(description="seconds, strictly increasing")
    q: list[float] = Field(max_length=MAX_CHANNELS, description="one value per name in joints")


class GloveStreamCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")

    joints: list[ChannelName] = Field(
        max_length=MAX_CHANNELS, examples=[["FFJ3", "FFJ2", "THJ5"]],
        description="model joints (GET /hand) or channels of the lab's glove mapping")
    frames: list[GloveFrame] = Field(description="at most 100000")


class RecognitionCreate(GloveStreamCreate):
    object: str | None = Field(default=None, max_length=64, examples=["ball"],
                               description="weighs down the grasps the object rules out")
    subject: str | None = Field(default=None, max_length=1000, examples=["S1"],
                                description="use the subject's calibrated postures, if any")


class CalibrationCreate(GloveStreamCreate):
    grasps: list[GraspId] = Field(max_length=33, examples=[[24, 14, 27]],
                                  description="the grasps held, in the order held, each once")


def _inline(schema: dict[str, Any], definitions: dict[str, Any]) -> Any:
    """The schema with every local $ref replaced by its definition (the models nest, never
    recursively)."""
    if isinstance(schema, dict):
        if "$ref" in schema:
            return _inline(definitions[schema["$ref"].rsplit("/", 1)[-1]], definitions)
        return {key: _inline(value, definitions) for key, value in schema.items()}
    if isinstance(schema, list):
        return [_inline(item, definitions) for item in schema]
    return schema


def stream_request_body(model: type[BaseModel], csv_query: str) -> dict[str, Any]:
    """OpenAPI of an operation that reads a stream as JSON (`model`) or as CSV, whose other
    fields then come from the query (`csv_query` says which)."""
    schema = model.model_json_schema()
    definitions = schema.pop("$defs", {})
    return {"requestBody": {"required": True, "content": {
        "application/json": {"schema": _inline(schema, definitions)},
        "text/csv": {"schema": {"type": "string", "description":
                                f"header t,<channel>,... then one line per frame; {csv_query}"},
                     "example": "t,FFJ3,FFJ2\n0.000,0.61,0.70\n0.008,0.61,0.71\n"},
    }}}
