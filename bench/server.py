"""`python -m bench.server --database-url URL --port P`: the app, plus the baselines' endpoints.

The benchmarks compare each endpoint with a trivial one of the same app on the same server, so
this adds two to the app from `app.main.create_app`:
  GET  /bench/trivial  an async route returning a constant JSON document: the stack's own limit
                       (the baseline of the read routes);
  POST /bench/row      a sync route inserting one row in one transaction through the app's own
                       write session (same engine, journal mode and synchronous level): the
                       baseline of POST /demonstrations.
Loopback only; the viewer is off.
"""

from __future__ import annotations

import argparse
from datetime import UTC, datetime

import uvicorn
from fastapi import FastAPI
from pydantic import BaseModel
from sqlalchemy import Column, DateTime, Integer, MetaData, String, Table, insert

from app.config import Settings
from app.db.engine import get_engine, session_scope
from app.main import create_app

_METADATA = MetaData()
#: The one-row insert's table: as small as a write can be.
BENCH_ROWS = Table(
    "bench_rows", _METADATA,
    Column("id", Integer, primary_key=True),
    Column("payload", String(256)),
    Column("created_at", DateTime(timezone=True)),
)


class RowCreate(BaseModel):
    """The one-row insert's body."""

    payload: str


def bench_app(database_url: str) -> FastAPI:
    """The lab's app with the two baseline endpoints."""
    app = create_app(Settings(database_url=database_url, viewer_port=0))
    _METADATA.create_all(get_engine(database_url))

    @app.get("/bench/trivial")
    async def trivial() -> dict[str, object]:
        return {"ok": True, "sequences": []}

    @app.post("/bench/row", status_code=201)
    def row(body: RowCreate) -> dict[str, int]:
        with session_scope(database_url, write=True) as session:
            result = session.execute(insert(BENCH_ROWS).values(
                payload=body.payload, created_at=datetime.now(UTC)))
            return {"id": int(result.inserted_primary_key[0])}

    # Ahead of the app's own routes: its static pages are mounted at "/" and would answer.
    added = app.router.routes[-2:]
    del app.router.routes[-2:]
    app.router.routes[:0] = added
    return app


def main() -> None:
    """Serve the benchmark app on 127.0.0.1 until killed."""
    parser = argparse.ArgumentParser(prog="python -m bench.server")
    parser.add_argument("--database-url", required=True)
    parser.add_argument("--port", type=int, required=True)
    args = parser.parse_args()
    uvicorn.run(bench_app(args.database_url), host="127.0.0.1", port=args.port,
                log_level="info", access_log=False)  # info: its start line says it is ready


if __name__ == "__main__":
    main()
