"""The served OpenAPI document as a contract a generated client can trust.

FastAPI describes the types; this module adds what it cannot know:
- each operation's id: its endpoint's name (`record_demonstration`), short and stable, the name
  of a generated client's function;
- the error statuses each operation really answers, with the one error body (app/api/errors.py),
  derived from the operation's dependencies (a token: 401; a role: 403; the database: 503; a
  body: 413; any input: 422) plus those its route declares with `error_responses` (404, 409...);
- the lab's grasps and objects, read from the catalog when the schema is first served, as the
  shared components GraspId (a range) and ObjectId (an enum) that every field marked with
  `schemas.catalog_field` refers to, and one component per enum used in several places
  (SHARED_ENUMS), so that a generated client has one type for each;
- which operations take a token only optionally (open reads), so a client knows which need one;
- which methods each path takes (`path_methods`), for the 405s of `middleware.AllowedMethods`.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from typing import Any, get_args

from fastapi import FastAPI
from fastapi.dependencies.models import Dependant
from fastapi.routing import APIRoute, RouteContext, iter_route_contexts
from pydantic import BaseModel

from app.api.deps import (
    get_cache,
    get_identity,
    get_identity_or_none,
    get_operator_write,
    get_read_session,
    get_write_session,
    require_admin,
    require_executor,
    require_operator,
    require_reader,
)
from app.api.errors import STATUS_MEANINGS, ErrorBody
from app.api.middleware import CONTROL_CHARACTERS, PathMethods
from app.api.schemas import CATALOG_KEY, TransitionClass
from app.model.active.strategies import QueryStrategy
from app.model.planning.table import PlanOrder
from app.services.auth import Role
from app.services.export import ExportFormat
from app.services.lab.catalog import Catalog
from app.services.planning import PolicyChoice
from app.services.recording.skips import SkipReason
from app.viewer.framing import CameraView

_DATABASE = {get_cache, get_read_session, get_write_session, get_operator_write,
             get_identity_or_none}
#: Those that check a token (get_operator_write in its transaction's hop), and its role.
_TOKEN_CHECKS = {get_identity_or_none, get_operator_write}
_ROLE_CHECKS = {require_operator, require_executor, require_admin, get_operator_write}
_COMPONENTS = "#/components/schemas/"
_ERROR_REF = {"$ref": f"{_COMPONENTS}ErrorBody"}
#: The components of the catalog's ids, by `schemas.catalog_field` kind.
CATALOG_TYPES = {"grasp": "GraspId", "object": "ObjectId"}
#: Enums used by several operations or models: component name -> values.
SHARED_ENUMS: dict[str, tuple[object, ...]] = {
    name: get_args(kind) for name, kind in (
        ("PolicyName", PolicyChoice), ("PlanOrder", PlanOrder), ("QueryStrategy", QueryStrategy),
        ("SkipReason", SkipReason), ("TransitionClass", TransitionClass), ("Role", Role),
        ("ExportFormat", ExportFormat), ("CameraView", CameraView))}
#: What a field's schema may say beside a $ref to its type (the type itself is the component's).
_ANNOTATIONS = frozenset({"title", "description", "default", "examples", "deprecated"})


#: Request bodies the routes read themselves (FastAPI does not see them): name -> model.
_BODY_MODELS: dict[str, type[BaseModel]] = {}


def body_component(model: type[BaseModel]) -> dict[str, str]:
    """A $ref to the component of `model`, a body FastAPI does not read.

    The schema then serves the component.
    """
    _BODY_MODELS[model.__name__] = model
    return {"$ref": f"{_COMPONENTS}{model.__name__}"}


def operation_id(route: APIRoute) -> str:
    """The operation's id (FastAPI's generate_unique_id_function): its endpoint's name."""
    return route.name


def error_responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """`responses=` of a route that answers these error statuses beyond its dependencies' ones.

    E.g. 404 for an unknown id, 409 for a clash with the stored state.
    """
    return {status: {"description": STATUS_MEANINGS[status]} for status in statuses}


def link(operation_id: str, **parameters: str) -> dict[str, Any]:
    """An OpenAPI link to the operation `operation_id`, its parameters read from the answer.

    Each parameter is taken from the answer's body by JSON pointer: how a client, and
    schemathesis' stateful phase, chains calls.
    """
    return {"operationId": operation_id, "parameters": {
        name: f"$response.body#{pointer}" for name, pointer in parameters.items()}}


def dependency_calls(dependant: Dependant) -> Iterator[Callable[..., Any]]:
    """Every dependency the operation resolves, in FastAPI's order (sub-dependencies first)."""
    for sub in dependant.dependencies:
        yield from dependency_calls(sub)
        if sub.call is not None:
            yield sub.call


def error_statuses(route: RouteContext) -> set[int]:
    """The error statuses an operation can answer, from what it depends on and declares."""
    calls = set(dependency_calls(route.dependant))
    statuses = {422} | {int(status) for status in route.responses if int(status) >= 400}
    if calls & _DATABASE:
        statuses.add(503)
    if calls & _TOKEN_CHECKS:
        statuses.add(401)
    if calls & _ROLE_CHECKS:
        statuses.add(403)
    if route.body_field is not None or "requestBody" in (route.openapi_extra or {}):
        statuses.add(413)
    return statuses


def token_required(route: RouteContext, *, read_access: str) -> bool:
    """Whether the operation refuses a request without a token."""
    calls = set(dependency_calls(route.dependant))
    return bool(calls & {get_identity, get_operator_write}) or (
        read_access == "token" and require_reader in calls)


def api_routes(app: FastAPI) -> list[RouteContext]:
    """The app's operations in the schema, as served (prefixes and router dependencies included)."""
    return [route for route in iter_route_contexts(app.routes)
            if isinstance(route.original_route, APIRoute)
            and route.original_route.include_in_schema]


def _refer(node: dict[str, Any], component: str) -> None:
    """Make the field schema `node` (or its non-null branches) a $ref to `component`, in place.

    Its annotations are kept.
    """
    targets = [b for b in node.get("anyOf", []) if b.get("type") != "null"] or [node]
    for target in targets:
        for key in set(target) - _ANNOTATIONS:
            del target[key]
        target["$ref"] = f"{_COMPONENTS}{component}"


def _refer_to_shared_types(node: Any) -> None:
    """Replace the catalog markers and SHARED_ENUMS enums below `node` by $refs, in place.

    Each becomes a $ref to its component.
    """
    if isinstance(node, list):
        for item in node:
            _refer_to_shared_types(item)
        return
    if not isinstance(node, dict):
        return
    kind = node.pop(CATALOG_KEY, None)
    if kind is not None:
        _refer(node, CATALOG_TYPES[kind])
    elif "enum" in node:
        shared = next((name for name, values in SHARED_ENUMS.items()
                       if tuple(node["enum"]) == values), None)
        if shared is not None:
            _refer(node, shared)
    for value in node.values():
        _refer_to_shared_types(value)


def shared_components(catalog: Catalog) -> dict[str, dict[str, Any]]:
    """The schema components of the shared types.

    The catalog's grasp and object ids and SHARED_ENUMS.
    """
    ids = sorted(g.id for g in catalog.grasps)
    grasp: dict[str, Any] = (
        {"minimum": ids[0], "maximum": ids[-1]} if ids == list(range(ids[0], ids[-1] + 1))
        else {"enum": ids})
    components = {
        "GraspId": {"type": "integer", **grasp, "description": "a grasp of the lab's taxonomy "
                    "by its Feix number (GET /grasps)"},
        "ObjectId": {"type": "string", "enum": [o.id for o in catalog.objects],
                     "description": "one of the lab's objects (GET /objects)"},
    }
    for name, values in SHARED_ENUMS.items():
        components[name] = {"type": "string", "enum": list(values)}
    return components


def _refuse_control_characters(operation: dict[str, Any]) -> None:
    """Document QueryTextGuard on every free-text query parameter."""
    for parameter in operation.get("parameters", []):
        if parameter["in"] != "query":
            continue
        schema = parameter["schema"]
        for target in schema.get("anyOf", [schema]):
            if target.get("type") == "string" and "enum" not in target:
                target.setdefault("pattern", f"^[^{CONTROL_CHARACTERS}]*$")


def document(schema: dict[str, Any], routes: list[RouteContext], *, read_access: str,
             catalog: Catalog) -> None:
    """Add the error statuses, catalog constraints and token requirements to `schema`."""
    components = schema.setdefault("components", {}).setdefault("schemas", {})
    error_body = ErrorBody.model_json_schema(ref_template="#/components/schemas/{model}")
    components.update(error_body.pop("$defs"))
    components["ErrorBody"] = error_body
    for name, model in _BODY_MODELS.items():
        body = model.model_json_schema(ref_template=f"{_COMPONENTS}{{model}}")
        components.update(body.pop("$defs", {}))
        components[name] = body
    for name in ("HTTPValidationError", "ValidationError"):
        components.pop(name, None)
    _refer_to_shared_types(schema)
    components.update(shared_components(catalog))
    for route in routes:
        for method in route.methods:
            operation = schema["paths"][route.path_format][method.lower()]
            responses = operation.setdefault("responses", {})
            for status in sorted(error_statuses(route)):
                declared = route.responses.get(status, route.responses.get(str(status), {}))
                responses[str(status)] = {
                    "description": declared.get("description", STATUS_MEANINGS[status]),
                    "content": {"application/json": {"schema": _ERROR_REF}}}
            if operation.get("security") and not token_required(route, read_access=read_access):
                operation["security"].append({})  # the token is optional here
            _refuse_control_characters(operation)


def path_methods(app: FastAPI) -> list[PathMethods]:
    """Each path of the schema with the methods its operations take, in the order paths match.

    Concrete before templated (OpenAPI's rule; `/demonstrations/export.csv` before
    `/demonstrations/{demonstration_id}`), then as routed.
    """
    methods: dict[str, set[str]] = {}
    patterns: dict[str, re.Pattern[str]] = {}
    for route in api_routes(app):
        methods.setdefault(route.path_format, set()).update(route.methods)
        patterns.setdefault(route.path_format, route.path_regex)
    order = sorted(methods, key=lambda path: path.count("{"))
    return [PathMethods(path, patterns[path], frozenset(methods[path])) for path in order]


def serve_contract(app: FastAPI, *, read_access: str, catalog: Callable[[], Catalog]) -> None:
    """Make `app` serve its schema with `document`'s additions.

    Built on first request, when the database is migrated and seeded.
    """
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            schema = generate()
            document(schema, api_routes(app), read_access=read_access, catalog=catalog())
        return app.openapi_schema or {}

    app.openapi = openapi  # type: ignore[method-assign]
