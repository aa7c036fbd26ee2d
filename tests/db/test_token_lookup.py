"""Token lookups on their held connection: a revocation committed by any connection shows at
the next lookup, and a connection the server dropped is replaced at once."""

from __future__ import annotations

from app.db import token_lookup
from app.db.engine import get_engine, session_scope
from app.services.auth import create_token, hash_token, revoke_token


def _token(database_url: str) -> tuple[int, str]:
    with session_scope(database_url, write=True) as session:
        created = create_token(session, name="lookup", role="operator")
    return created.id, hash_token(created.token)


def test_a_revocation_shows_at_the_next_lookup(database_url: str) -> None:
    engine = get_engine(database_url)
    token_id, digest = _token(database_url)
    found = token_lookup.find_token(engine, digest)
    assert found is not None and (found.id, found.role, found.revoked) == (
        token_id, "operator", False)
    with session_scope(database_url, write=True) as session:
        revoke_token(session, token_id)
    found = token_lookup.find_token(engine, digest)
    assert found is not None and found.revoked
    assert token_lookup.find_token(engine, hash_token("inh_unknown")) is None


def test_a_dropped_connection_is_replaced_at_once(database_url: str) -> None:
    engine = get_engine(database_url)
    token_id, digest = _token(database_url)
    assert token_lookup.find_token(engine, digest) is not None
    if database_url.startswith("postgresql"):
        from tests.postgres import terminate_connections

        assert terminate_connections(database_url) >= 1
    else:
        token_lookup._held(engine)._connection.close()  # noqa: SLF001 - a dropped connection
    found = token_lookup.find_token(engine, digest)
    assert found is not None and found.id == token_id
