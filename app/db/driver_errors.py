"""Errors of statements sent straight to the DB-API driver, raised as SQLAlchemy's own.

The API answers SQLAlchemy's OperationalError and InterfaceError with a 503 (nothing stored, retry
is safe), and a lost connection leaves the pool, as SQLAlchemy's own execution would do.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

from sqlalchemy import Dialect
from sqlalchemy.exc import DBAPIError


@contextmanager
def driver_errors(dialect: Dialect, invalidate: Callable[[BaseException], None]) -> Iterator[None]:
    """Re-raise the driver's errors inside as SQLAlchemy's.

    By the driver's class name, e.g. psycopg's OperationalError as
    sqlalchemy.exc.OperationalError. on a lost connection call `invalidate` first so that no one
    is handed the dead connection again.
    """
    base = dialect.loaded_dbapi.Error
    try:
        yield
    except base as error:
        lost = dialect.is_disconnect(error, None, None)
        if lost:
            invalidate(error)
        raise DBAPIError.instance(None, None, error, base, connection_invalidated=lost,
                                  dialect=dialect) from error
