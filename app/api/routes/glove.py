"""Data-glove recording: the hand's joint vocabulary, proposing a demonstration's grasp
sequence from a stream, and per-subject calibration."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, TypeVar

from fastapi import APIRouter, Depends, Path, Query, Request
from fastapi.exceptions import RequestValidationError
from pydantic import ValidationError

from app.api.deps import (
    Operator,
    ReadSessionDep,
    SnapshotDep,
    TokenHolder,
    WriteSessionDep,
    require_reader,
)
from app.api.glove_schemas import (
    CalibrationCreate,
    GloveStreamCreate,
    RecognitionCreate,
    stream_request_body,
)
from app.api.strict_json import StrictJsonRoute
from app.services import glove_streams, recognition
from app.services.errors import InvalidInput, UnsupportedMediaType
from app.services.glove_mapping import GloveMapping
from app.services.glove_streams import RawStream

router = APIRouter(tags=["glove"], route_class=StrictJsonRoute)
CSV_TYPES = ("text/csv", "application/csv")
#: Paths whose bodies are streams, with the larger body limit (settings.max_stream_bytes).
STREAM_PATHS = ("/recognitions", "/subjects/")
SubjectPath = Annotated[str, Path(max_length=128, description="subject id")]


@dataclass(frozen=True, slots=True)
class Upload:
    """A request body and its media type."""

    media_type: str
    body: bytes


async def read_upload(request: Request) -> Upload:
    """The request's body as sent."""
    media_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
    return Upload(media_type=media_type, body=await request.body())


def get_mapping(request: Request) -> GloveMapping:
    """The lab's glove mapping (read when the app was created)."""
    return request.app.state.glove_mapping


UploadDep = Annotated[Upload, Depends(read_upload)]
MappingDep = Annotated[GloveMapping, Depends(get_mapping)]


Body = TypeVar("Body", bound=GloveStreamCreate)


def _parse(upload: Upload, model: type[Body]) -> tuple[RawStream, Body | None]:
    """The stream of a CSV or JSON body, and the JSON body's other fields."""
    if upload.media_type in CSV_TYPES:
        return glove_streams.parse_csv(upload.body), None
    if upload.media_type != "application/json":
        raise UnsupportedMediaType(f"content type {upload.media_type or 'missing'!r}; allowed: "
                                   "application/json, text/csv", ("header", "content-type"))
    try:
        fields = model.model_validate_json(upload.body)
    except ValidationError as error:
        raise RequestValidationError(
            [{**e, "loc": ("body", *e["loc"])} for e in error.errors()]) from None
    frames = [(frame.t, frame.q) for frame in fields.frames]
    return glove_streams.from_frames(fields.joints, frames, upload.body), fields


def _one_of(body_value: str | None, query_value: str | None, name: str) -> tuple[str | None, str]:
    """A field given in the JSON body or the query (not both), and where it was given."""
    if body_value is not None and query_value is not None:
        raise InvalidInput(f"{name} is given in both the body and the query; give it once",
                           ("query", name))
    return (body_value, "body") if body_value is not None else (query_value, "query")


@router.get("/hand", response_model=recognition.Hand, dependencies=[Depends(require_reader)])
def hand(mapping: MappingDep) -> recognition.Hand:
    """The hand model's joints (radians, in this order) and each grasp's posture: the
    vocabulary a glove stream is given in, and the lab's glove mapping into it."""
    return recognition.hand(mapping)


@router.post("/recognitions", response_model=recognition.Recognition,
             dependencies=[Depends(require_reader)],
             openapi_extra=stream_request_body(RecognitionCreate,
                                               "object and subject in the query"))
def recognise(
    upload: UploadDep, session: ReadSessionDep, snapshot: SnapshotDep, mapping: MappingDep,
    object: Annotated[str | None, Query(max_length=64, description="object id")] = None,
    subject: Annotated[str | None, Query(max_length=1000, description="subject id")] = None,
) -> recognition.Recognition:
    """Propose the grasp sequence of a glove stream: its holds, each classified with
    confidence and alternatives, repeats collapsed. Stores nothing."""
    raw, fields = _parse(upload, RecognitionCreate)
    object_id, where = _one_of(fields.object if fields else None, object, "object")
    subject_id, _ = _one_of(fields.subject if fields else None, subject, "subject")
    return recognition.recognise_stream(session=session, snapshot=snapshot, raw=raw,
                                        mapping=mapping, object_id=object_id,
                                        subject=subject_id, where=where)


def _query_grasps(text: str | None) -> list[int]:
    """Grasp ids of a query `grasps=24,14,27`."""
    try:
        return [int(part) for part in (text or "").split(",") if part.strip()]
    except ValueError:
        raise InvalidInput(f"grasps {text!r} is not grasp numbers joined by ',' (e.g. 24,14,27)",
                           ("query", "grasps")) from None


@router.post("/subjects/{subject}/calibration", response_model=recognition.SubjectCalibration,
             status_code=201,
             openapi_extra=stream_request_body(CalibrationCreate, "grasps=24,14,27 in the query"))
def calibrate(
    subject: SubjectPath, upload: UploadDep, session: WriteSessionDep, mapping: MappingDep,
    identity: Operator,
    grasps: Annotated[str | None, Query(max_length=400, description="CSV only: the grasps "
                                        "held, in order, e.g. 24,14,27")] = None,
) -> recognition.SubjectCalibration:
    """Store the subject's own postures from a stream in which they held the named grasps in
    order (open-hand rests between them allowed), replacing any earlier calibration."""
    raw, fields = _parse(upload, CalibrationCreate)
    if fields is not None and grasps is not None:
        raise InvalidInput("grasps is given in both the body and the query; give it once",
                           ("query", "grasps"))
    held, where = (fields.grasps, "body") if fields else (_query_grasps(grasps), "query")
    return recognition.calibrate(session=session, raw=raw, mapping=mapping, subject=subject,
                                 grasps=held, identity=identity, where=where)


@router.get("/subjects/{subject}/calibration", response_model=recognition.SubjectCalibration)
def get_calibration(subject: SubjectPath, session: ReadSessionDep,
                    _reader: TokenHolder) -> recognition.SubjectCalibration:
    """The subject's stored glove calibration."""
    return recognition.calibration(session, subject)


@router.delete("/subjects/{subject}/calibration", response_model=recognition.SubjectCalibration)
def forget_calibration(subject: SubjectPath, session: WriteSessionDep,
                       identity: Operator) -> recognition.SubjectCalibration:
    """Delete the subject's calibration (recognition falls back to the stored postures)."""
    return recognition.forget_calibration(session=session, subject=subject, identity=identity)
