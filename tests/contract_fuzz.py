"""Schemathesis from outside: `inhand serve` on a free port with a temporary SQLite lab, tokens of
each role, every check on, all four phases (the stateful one follows the schema's links).

Used by tests/api/test_contract.py (a bounded run) and by `make fuzz`
(`python -m tests.contract_fuzz --max-examples 200`: >= 10,000 cases).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path

import httpx

from app.db.engine import session_scope
from app.services.auth import create_token
from app.services.setup import prepare_database
from tests.server import running_server

#: The checks the issue asks for, all of them on.
CHECKS = ("not_a_server_error", "status_code_conformance", "content_type_conformance",
          "response_schema_conformance", "negative_data_rejection", "positive_data_acceptance",
          "ignored_auth", "use_after_free", "ensure_resource_availability")
#: Environment variable naming the run's own token ids (tests/fuzz_hooks.py never revokes them).
OWN_TOKEN_IDS = "INHAND_FUZZ_OWN_TOKEN_IDS"
#: Operations that refuse some schema-valid requests by rules across fields or stored state a
#: JSON schema cannot state (each named in its operation's description): 422 is an answer
#: there, as it is for a client that breaks those rules.
CROSS_FIELD_RULES = (
    "POST /api/v1/demonstrations",  # holds collapse; start != goal; at most D + 1 grasps
    "POST /api/v1/demonstrations/batch",  # the same for each recording
    "PUT /api/v1/settings",  # 1 >= p_easy > p_complex > p_impossible = 0
    "POST /api/v1/executions",  # from != to
    "POST /api/v1/recognitions",  # frames: t increasing, one q per joint
    "POST /api/v1/subjects/{subject}/calibration",  # the same, and a posture per grasp
    "PUT /api/v1/transitions/{from_grasp}/{to_grasp}",  # from != to
    "DELETE /api/v1/transitions/{from_grasp}/{to_grasp}",  # from != to
    "GET /api/v1/transitions/{from_grasp}/{to_grasp}/impact",  # from != to
    "POST /api/v1/queries/skips",  # start != goal
)
_ACCEPTED_WITH_RULES = '["2xx", "401", "403", "404", "409", "422"]'
#: Seconds schemathesis waits for an answer (its default, 10, fails a run on a loaded machine;
#: speed is measured in bench/, not asserted here). Bounded, so a hung server still ends a run.
REQUEST_TIMEOUT_SECONDS = 300
#: uvicorn's access log line: `INFO:     127.0.0.1:48972 - "GET /api/v1/healthz HTTP/1.1" 200 OK`.
_ACCESS_LINE = re.compile(r'^INFO: +[0-9.]+:\d+ - "')


#: phase -> check -> status ("success", "failure", ...) -> test cases.
CheckTotals = dict[str, dict[str, Counter[str]]]


@dataclass(frozen=True)
class FuzzRun:
    """What a run printed, its exit code, and how often each check ran in each phase."""

    returncode: int
    output: str
    checks: CheckTotals = field(default_factory=dict)

    @property
    def cases(self) -> int:
        """Test cases generated (from schemathesis' summary)."""
        found = re.search(r"(\d+) generated", self.output)
        return int(found.group(1)) if found else 0


def check_totals(events: Path) -> CheckTotals:
    """Given schemathesis' NDJSON events, the test cases each check judged, by phase and
    status (each case once, though a scenario is reported again as it grows)."""
    judged: dict[tuple[str, str, str], str] = {}
    with events.open() as lines:
        for line in lines:
            finished = json.loads(line).get("ScenarioFinished")
            if finished is None:
                continue
            for case_id, checks in finished["recorder"].get("checks", {}).items():
                for check in checks:
                    judged[(finished["phase"], check["name"], case_id)] = check["status"]
    totals: CheckTotals = {}
    for (phase, check, _), status in judged.items():
        totals.setdefault(phase, {}).setdefault(check, Counter())[status] += 1
    return totals


def format_totals(totals: CheckTotals) -> str:
    """A table of `check_totals`: one line per phase and check."""
    return "\n".join(f"{phase:<10} {check:<30} " + ", ".join(
        f"{count} {status}" for status, count in sorted(statuses.items()))
        for phase, checks in totals.items() for check, statuses in sorted(checks.items()))


def _config(*, max_examples: int) -> str:
    """schemathesis.toml of a run: the admin token by default, the operator's on the
    operator's operations, the robot's on recording executions. (Each [[operations]] has one
    filter: two would select the operations either one matches.)"""
    lines = [
        'headers = { Authorization = "Bearer ${INHAND_FUZZ_ADMIN}" }',
        f"generation.max-examples = {max_examples}",
        f"request-timeout = {REQUEST_TIMEOUT_SECONDS}",
        "",
        "[[operations]]",
        'include-path-regex = "^/api/v1/(demonstrations|queries/claim|subjects/)"',
        'headers = { Authorization = "Bearer ${INHAND_FUZZ_OPERATOR}" }',
        "",
        "[[operations]]",
        'include-name = "POST /api/v1/executions"',
        'headers = { Authorization = "Bearer ${INHAND_FUZZ_ROBOT}" }',
    ]
    for name in CROSS_FIELD_RULES:
        lines += ["", "[[operations]]", f'include-name = "{name}"',
                  f"checks.positive_data_acceptance.expected-statuses = {_ACCEPTED_WITH_RULES}"]
    return "\n".join(lines) + "\n"


def run_schemathesis(base_url: str, tokens: dict[str, tuple[int, str]], *, max_examples: int,
                     workdir: Path, seed: int | None = None) -> FuzzRun:
    """Run schemathesis' CLI against `base_url` with `tokens` (role -> (id, token))."""
    config, events = workdir / "schemathesis.toml", workdir / "events.ndjson"
    config.write_text(_config(max_examples=max_examples))
    env = dict(os.environ, INHAND_FUZZ_ADMIN=tokens["admin"][1],
               INHAND_FUZZ_OPERATOR=tokens["operator"][1], INHAND_FUZZ_ROBOT=tokens["robot"][1],
               SCHEMATHESIS_HOOKS="tests.fuzz_hooks",
               PYTHONPATH=str(Path(__file__).resolve().parent.parent))
    env[OWN_TOKEN_IDS] = ",".join(str(token_id) for token_id, _ in tokens.values())
    # One worker: hypothesis describes its filters with ast.parse, and on CPython 3.11 two
    # threads parsing at once can fail with "AST constructor recursion depth mismatch" (seen
    # here under load; the error of python/cpython#106905), which no check of ours caused.
    command = [str(Path(sys.executable).parent / "schemathesis"), "--config-file", str(config),
               "run", f"{base_url}/openapi.json", "--checks", ",".join(CHECKS),
               "--phases", "examples,coverage,fuzzing,stateful", "--workers", "1",
               "--suppress-health-check", "all", "--no-color", "--report", "ndjson",
               "--report-ndjson-path", str(events)]
    if seed is not None:
        command += ["--seed", str(seed)]
    done = subprocess.run(command, env=env, cwd=workdir, capture_output=True, text=True,
                          check=False)
    return FuzzRun(done.returncode, done.stdout + done.stderr,
                   check_totals(events) if events.exists() else {})


def make_tokens(database_url: str) -> dict[str, tuple[int, str]]:
    """One token of each role in the lab: role -> (id, token)."""
    tokens = {}
    with session_scope(database_url, write=True) as session:
        for role in ("admin", "operator", "robot"):
            made = create_token(session, name=f"fuzz-{role}", role=role)
            tokens[role] = (made.id, made.token)
    return tokens


def own_tokens_live(base_url: str, tokens: dict[str, tuple[int, str]]) -> bool:
    """Whether the run's tokens are all still valid afterwards."""
    listed = httpx.get(f"{base_url}/api/v1/tokens",
                       headers={"Authorization": f"Bearer {tokens['admin'][1]}"},
                       timeout=REQUEST_TIMEOUT_SECONDS).json()
    ids = {token_id for token_id, _ in tokens.values()}
    return all(row["revoked_at"] is None for row in listed if row["id"] in ids)


def fuzz_lab(workdir: Path, *, max_examples: int, seed: int | None = None) -> FuzzRun:
    """A fresh lab in `workdir`, served by `inhand serve`, fuzzed."""
    database_url = f"sqlite:///{workdir / 'lab.db'}"
    prepare_database(database_url)
    tokens = make_tokens(database_url)
    # A loaded CI machine may need minutes to import, migrate and seed.
    with running_server(database_url, inhand_serve=True, timeout=300) as server:
        run = run_schemathesis(server.base_url, tokens, max_examples=max_examples,
                               workdir=workdir, seed=seed)
        if not own_tokens_live(server.base_url, tokens):
            run = replace(run, returncode=1,
                          output=run.output + "\nthe run's own tokens were revoked\n")
        if run.returncode != 0:
            run = replace(run, output=run.output + "\nthe server's log, requests left out:\n"
                          + server_messages(server.log.read_text(errors="replace")))
    return run


def server_messages(log: str) -> str:
    """The lines of a server's log that are not access lines (start-up, warnings, tracebacks)."""
    return "".join(line for line in log.splitlines(keepends=True)
                   if not _ACCESS_LINE.match(line))


def main() -> None:
    """`make fuzz`: a long run; prints schemathesis' report, exits with its code."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--max-examples", type=int, default=200)
    parser.add_argument("--seed", type=int, default=None)
    arguments = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="inhand-fuzz-") as directory:
        run = fuzz_lab(Path(directory), max_examples=arguments.max_examples,
                       seed=arguments.seed)
    print(run.output)
    print(format_totals(run.checks))
    print(f"inhand fuzz: {run.cases} test cases, exit code {run.returncode}")
    sys.exit(run.returncode)


if __name__ == "__main__":
    main()
