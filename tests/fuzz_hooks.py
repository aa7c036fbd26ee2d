"""Schemathesis hooks of tests/contract_fuzz.py: the run never revokes its own tokens (it would
lock itself out: every later call a 401). Tokens the run makes itself may be revoked."""

from __future__ import annotations

import os

import schemathesis
from schemathesis import Case, HookContext

_OWN = set(filter(None, os.environ.get("INHAND_FUZZ_OWN_TOKEN_IDS", "").split(",")))


@schemathesis.hook
def filter_case(_context: HookContext, case: Case) -> bool:
    """Drop a revocation of one of the run's own tokens."""
    revokes = case.method.upper() == "DELETE" and case.path.endswith("/tokens/{token_id}")
    return not (revokes and str((case.path_parameters or {}).get("token_id")) in _OWN)
