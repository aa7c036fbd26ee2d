"""Data-glove recording: joint vocabulary, grasp sequences proposed from streams, calibration.

The hand's joint vocabulary, a demonstration's grasp sequence proposed from a stream, and each
subject's own calibration.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, TypeVar

from fastapi import APIRouter, Depends, Query, Request
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ValidationError
from starlette.convertors import Convertor, register_url_convertor

from app.api.contract import body_component, error_responses
from app.api.deps import (
    Operator,
    ReadSessionDep,
    SnapshotDep,
    TokenHolder,
    WriteSessionDep,
    require_reader,
)
from app.api.schemas import (
    CalibrationCreate,
    GloveStreamCreate,
    ObjectFilter,
    RecognitionCreate,
    SubjectPath,
)
from app.api.strict_json import StrictJsonRoute
from app.errors import InvalidInput, UnsupportedMediaType
from app.services.glove import recognition
from app.services.glove import streams as glove_streams
from app.services.glove.mapping import GloveMapping
from app.services.glove.recognition import HandPublic, RecognitionPublic, SubjectCalibrationPublic
from app.services.glove.streams import RawStream
from app.services.limits import MAX_NAME_LENGTH

router = APIRouter(tags=["glove"], route_class=StrictJsonRoute)


class TextConvertor(Convertor[str]):
    """A path segment of free text, "/" and line breaks included, checked by its parameter's rules.

    Subject names are free text; Starlette's str stops at "/" and its path at a line break, so this
    routes such a subject here and its name is checked by the parameter's own rules.
    """

    regex = "(?s:.+)"

    def convert(self, value: str) -> str:
        return value

    def to_string(self, value: str) -> str:
        return value


register_url_convertor("text", TextConvertor())
CSV_TYPES = ("text/csv", "application/csv")
#: Paths whose bodies are streams, with the larger body limit (settings.max_stream_bytes).
STREAM_PATHS = ("/recognitions", "/subjects/")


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


def stream_request_body(model: type[BaseModel], csv_query: str) -> dict[str, Any]:
    """OpenAPI of an operation that reads a stream as JSON (`model`) or as CSV with query fields.

    As CSV, its other fields come from the query (`csv_query` says which): the routes read the body
    themselves, so FastAPI cannot describe it.
    """
    return {"requestBody": {"required": True, "content": {
        "application/json": {"schema": body_component(model)},
        "text/csv": {"schema": {"type": "string", "description":
                                f"header t,<channel>,... then one line per frame; {csv_query}"},
                     "example": "t,FFJ3,FFJ2\n0.000,0.61,0.70\n0.008,0.61,0.71\n"},
    }}}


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


@router.get("/hand", response_model=HandPublic, dependencies=[Depends(require_reader)])
def get_hand(mapping: MappingDep) -> HandPublic:
    """The hand model's joints (radians, in this order) and each grasp's posture.

    The vocabulary a glove stream is given in, and the lab's glove mapping into it.
    """
    return recognition.hand(mapping)


@router.post("/recognitions", response_model=RecognitionPublic,
             dependencies=[Depends(require_reader)], responses=error_responses(415),
             openapi_extra=stream_request_body(RecognitionCreate,
                                               "object and subject in the query"))
def recognise_stream(
    upload: UploadDep, session: ReadSessionDep, snapshot: SnapshotDep, mapping: MappingDep,
    object: ObjectFilter = None,
    subject: Annotated[str | None, Query(max_length=MAX_NAME_LENGTH,
                                         description="subject id")] = None,
) -> RecognitionPublic:
    """Propose the grasp sequence of a glove stream.

    Its holds, each classified with confidence and alternatives, repeats collapsed. Stores
    nothing. Beyond the schema, 422 unless the frames' t strictly increase, each q has a value
    per joint, the joints are the hand's (GET /hand) or the glove mapping's, each joint named
    once, its angles within +-2 pi rad, and object and subject are given once (body or query).
    """
    raw, fields = _parse(upload, RecognitionCreate)
    object_id, where = _one_of(fields.object if fields else None, object, "object")
    subject_id, _ = _one_of(fields.subject if fields else None, subject, "subject")
    return recognition.recognise_stream(session=session, snapshot=snapshot, raw=raw,
                                        mapping=mapping, object_id=object_id,
                                        subject=subject_id, where=where)


@router.post("/subjects/{subject:text}/calibration", response_model=SubjectCalibrationPublic,
             status_code=201, responses=error_responses(415),
             openapi_extra=stream_request_body(CalibrationCreate, "grasps=24,14,27 in the query"))
def calibrate_subject(
    identity: Operator, subject: SubjectPath, upload: UploadDep, session: WriteSessionDep,
    mapping: MappingDep,
    grasps: Annotated[str | None, Query(max_length=400, description="CSV only: the grasps "
                                        "held, in order, e.g. 24,14,27")] = None,
) -> SubjectCalibrationPublic:
    """Store the subject's own postures from a stream in which they held the named grasps in order.

    Open-hand rests between them are allowed; this replaces any earlier calibration. Beyond the
    schema, 422 unless the stream is as POST /recognitions takes it and holds as many postures as
    grasps are named.
    """
    raw, fields = _parse(upload, CalibrationCreate)
    if fields is not None and grasps is not None:
        raise InvalidInput("grasps is given in both the body and the query; give it once",
                           ("query", "grasps"))
    held, where = ((fields.grasps, "body") if fields else
                   (recognition.parse_grasps(grasps or "", ("query", "grasps")), "query"))
    return recognition.calibrate(session=session, raw=raw, mapping=mapping, subject=subject,
                                 grasps=held, identity=identity, where=where)


@router.get("/subjects/{subject:text}/calibration", response_model=SubjectCalibrationPublic,
            responses=error_responses(404))
def get_calibration(subject: SubjectPath, session: ReadSessionDep,
                    _reader: TokenHolder) -> SubjectCalibrationPublic:
    """The subject's stored glove calibration."""
    return recognition.calibration(session, subject)


@router.delete("/subjects/{subject:text}/calibration", response_model=SubjectCalibrationPublic,
               responses=error_responses(404))
def forget_calibration(identity: Operator, subject: SubjectPath,
                       session: WriteSessionDep) -> SubjectCalibrationPublic:
    """Delete the subject's calibration (recognition falls back to the stored postures)."""
    return recognition.forget_calibration(session=session, subject=subject, identity=identity)
