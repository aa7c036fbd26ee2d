"""The served OpenAPI document as a contract a generated client can trust.

FastAPI describes the types; this module adds what it cannot know:
- the error statuses each operation really answers, with the one error body (app/api/errors.py),
  derived from the operation's dependencies (a token: 401; a role: 403; the database: 503; a
  body: 413; any input: 422) plus those its route declares with `error_responses` (404, 409...);
- the lab's grasps and objects, read from the catalog when the schema is first served, as
  ranges and enums of every field marked with `schemas.catalog_field`;
- which operations take a token only optionally (open reads), so a client knows which need one.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Any

from fastapi import FastAPI
from fastapi.dependencies.models import Dependant
from fastapi.routing import APIRoute, RouteContext, iter_route_contexts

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
from app.api.middleware import CONTROL_CHARACTERS
from app.api.schemas import CATALOG_KEY
from app.services.catalog import Catalog

_DATABASE = {get_cache, get_read_session, get_write_session, get_operator_write,
             get_identity_or_none}
#: Those that check a token (get_operator_write in its transaction's hop), and its role.
_TOKEN_CHECKS = {get_identity_or_none, get_operator_write}
_ROLE_CHECKS = {require_operator, require_executor, require_admin, get_operator_write}
_ERROR_REF = {"$ref": "#/components/schemas/ErrorBody"}


def error_responses(*statuses: int) -> dict[int | str, dict[str, Any]]:
    """`responses=` of a route that answers these error statuses beyond those its
    dependencies imply (e.g. 404 for an unknown id, 409 for a clash with the stored state)."""
    return {status: {"description": STATUS_MEANINGS[status]} for status in statuses}


def link(operation_id: str, **parameters: str) -> dict[str, Any]:
    """An OpenAPI link to the operation `operation_id`, each parameter taken from the answer's
    body by JSON pointer (how a client, and schemathesis' stateful phase, chains calls)."""
    return {"operationId": operation_id, "parameters": {
        name: f"$response.body#{pointer}" for name, pointer in parameters.items()}}


def dependency_calls(dependant: Dependant) -> Iterator[Callable[..., Any]]:
    """Every dependency the operation resolves, in the order FastAPI resolves them
    (sub-dependencies first)."""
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
    """The app's operations as served (prefixes and router dependencies included), those in
    the schema."""
    return [route for route in iter_route_contexts(app.routes)
            if isinstance(route.original_route, APIRoute)
            and route.original_route.include_in_schema]


def _constrain_catalog_fields(node: Any, catalog: Catalog) -> None:
    """Replace every catalog marker below `node` by the catalog's ids (in place)."""
    if isinstance(node, list):
        for item in node:
            _constrain_catalog_fields(item, catalog)
        return
    if not isinstance(node, dict):
        return
    kind = node.pop(CATALOG_KEY, None)
    if kind is not None:
        targets = [branch for branch in node.get("anyOf", [node]) if branch.get("type") != "null"]
        for target in targets:
            if kind == "object":
                target["enum"] = [o.id for o in catalog.objects]
            else:
                ids = sorted(g.id for g in catalog.grasps)
                if ids == list(range(ids[0], ids[-1] + 1)):
                    target["minimum"], target["maximum"] = ids[0], ids[-1]
                else:
                    target["enum"] = ids
    for value in node.values():
        _constrain_catalog_fields(value, catalog)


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
    for name in ("HTTPValidationError", "ValidationError"):
        components.pop(name, None)
    _constrain_catalog_fields(schema, catalog)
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


def serve_contract(app: FastAPI, *, read_access: str, catalog: Callable[[], Catalog]) -> None:
    """Make `app` serve its schema with `document`'s additions (built on first request, when
    the database is migrated and seeded)."""
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            schema = generate()
            document(schema, api_routes(app), read_access=read_access, catalog=catalog())
        return app.openapi_schema or {}

    app.openapi = openapi  # type: ignore[method-assign]
