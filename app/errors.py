"""Errors a caller can fix, raised below the API, which answers each with a 4xx naming the field."""

from __future__ import annotations


class ServiceError(Exception):
    """Base of the errors a caller can fix; `location` names the field (as in FastAPI's 422)."""

    status_code = 400

    def __init__(self, message: str, location: tuple[str | int, ...] = ()) -> None:
        super().__init__(message)
        self.message = message
        self.location = location


class InvalidInput(ServiceError):
    """A value outside what is allowed."""

    status_code = 422


class NotFound(ServiceError):
    """No such record."""

    status_code = 404


class Conflict(ServiceError):
    """The request is valid but clashes with the stored state."""

    status_code = 409


class Unauthorized(ServiceError):
    """No token, or one that is unknown or revoked."""

    status_code = 401


class Forbidden(ServiceError):
    """A valid token whose role may not do this."""

    status_code = 403


class TooLarge(ServiceError):
    """More than the service takes in one request (e.g. frames of a glove stream)."""

    status_code = 413


class UnsupportedMediaType(ServiceError):
    """A body in a format the operation does not read."""

    status_code = 415
