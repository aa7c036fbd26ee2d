"""A client generated from the served schema (openapi-python-client, as a lab would make one)
plans, claims, records, retracts and exports against a real server: a type it gets wrong is a
defect of the contract. Runs on the suite's engine (SQLite, or PostgreSQL with
INHAND_TEST_DATABASE_URL)."""

from __future__ import annotations

import importlib
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from types import ModuleType

import httpx
import pytest

from tests.conftest import make_token
from tests.server import running_server

PACKAGE = "inhand_client"
#: What the generator cannot turn into a typed call (it says so and leaves them out): a PNG
#: answer, and the CSV form of a glove stream's body (the JSON form is generated).
EXPECTED_WARNINGS = {
    "GET /api/v1/grasps/{grasp_id}/thumbnail.png": "Unsupported content_type image/png",
    "POST /api/v1/recognitions": "Unsupported content type text/csv",
    "POST /api/v1/subjects/{subject}/calibration": "Unsupported content type text/csv",
}


def _warnings(output: str) -> dict[str, str]:
    """The generator's warnings: operation -> the first line of its reason."""
    found = {}
    blocks = output.split("WARNING parsing ")[1:]
    for block in blocks:
        operation, _, rest = block.partition(" within ")
        reason = next(line for line in rest.splitlines()[1:] if line.strip())
        found[operation] = reason
    return found


@pytest.fixture
def generated(tmp_path: Path, database_url: str) -> Iterator[tuple[ModuleType, str]]:
    """The generated client package, imported, and the base URL of the server it was made
    from."""
    with running_server(database_url, timeout=300) as server:
        schema = tmp_path / "openapi.json"
        schema.write_bytes(httpx.get(f"{server.base_url}/openapi.json", timeout=60).content)
        config = tmp_path / "config.yml"
        config.write_text(f"package_name_override: {PACKAGE}\npost_hooks: []\n")
        done = subprocess.run(
            [str(Path(sys.executable).parent / "openapi-python-client"), "generate", "--path",
             str(schema), "--config", str(config), "--meta", "none", "--output-path",
             str(tmp_path / PACKAGE)], capture_output=True, text=True, check=False)
        assert done.returncode == 0, done.stdout + done.stderr
        warnings = _warnings(done.stdout + done.stderr)
        for operation, reason in warnings.items():
            assert operation in EXPECTED_WARNINGS and EXPECTED_WARNINGS[operation] in reason, (
                operation, reason)
        sys.path.insert(0, str(tmp_path))
        try:
            yield importlib.import_module(PACKAGE), server.base_url
        finally:
            sys.path.remove(str(tmp_path))
            for name in [n for n in sys.modules if n.split(".")[0] == PACKAGE]:
                del sys.modules[name]


def _module(package: ModuleType, name: str) -> ModuleType:
    return importlib.import_module(f"{package.__name__}.{name}")


@pytest.fixture
def operator(generated: tuple[ModuleType, str], database_url: str) -> Iterator[object]:
    """The generated client with an operator's token (closed afterwards)."""
    package, base_url = generated
    with package.AuthenticatedClient(
            base_url=base_url, token=make_token(database_url, "operator", "generated-client"),
            raise_on_unexpected_status=True, timeout=httpx.Timeout(300)) as client:
        yield client


def test_a_generated_client_plans_claims_records_retracts_and_exports(
        generated: tuple[ModuleType, str], operator: object) -> None:
    package, client = generated[0], operator
    models = _module(package, "models")
    plan, claim_query, next_query, release_claim = (
        _module(package, f"api.{n}") for n in ("planning.plan", "active_learning.claim_query",
                                                "active_learning.next_query",
                                                "active_learning.release_claim"))
    demonstrations = {n: _module(package, f"api.demonstrations.{n}") for n in (
        "record_demonstration", "get_demonstration", "retract_demonstration",
        "export_demonstrations")}
    export_policy = _module(package, "api.policy.export_policy")

    # One enum per shared type: the object id, the policy, the plan order.
    ball = models.ObjectId.BALL
    best = next_query.sync(client=client, object_=ball)
    assert isinstance(best, models.QueryPublic) and isinstance(best.score, float)
    planned = plan.sync(client=client, start=best.start, goal=best.goal, object_=ball, k=2,
                        policy=models.PolicyName.LEARNED, order=models.PlanOrder.SUCCESS)
    assert isinstance(planned, models.PlanPublic) and planned.sequences, planned
    assert planned.sequences[0].grasps[0] == best.start
    assert planned.sequences[0].grasps[-1] == best.goal

    claimed = claim_query.sync(client=client, body=models.ClaimCreate(object_=ball,
                                                                      station="generated"))
    assert isinstance(claimed, models.ClaimPublic), claimed
    query = claimed.query
    route = plan.sync(client=client, start=query.start, goal=query.goal,
                      object_=models.ObjectId(query.object_))
    assert route.sequences, route.reason
    before = export_policy.sync(client=client)
    assert isinstance(before, models.PolicyExportPublic) and before.format_ == "inhand-policy"

    recorded = demonstrations["record_demonstration"].sync(
        client=client, body=models.DemonstrationCreate(
            object_=models.ObjectId(query.object_), sequence=route.sequences[0].grasps,
            subject="S1"))
    assert isinstance(recorded, models.DemonstrationRecorded), recorded
    assert (recorded.start, recorded.goal) == (query.start, query.goal)
    read = demonstrations["get_demonstration"].sync(client=client,
                                                    demonstration_id=recorded.id)
    assert isinstance(read, models.DemonstrationPublic) and read.sequence == list(
        route.sequences[0].grasps)

    after = export_policy.sync(client=client)
    assert after.revision > before.revision
    first_move = (query.object_, query.start, query.goal, route.sequences[0].grasps[1])
    counts = {(r.object_, r.state, r.goal, r.action): r.count for r in after.policy}
    assert counts[first_move] == 1
    csv = demonstrations["export_demonstrations"].sync(client=client, object_=ball)
    assert isinstance(csv, str) and csv.splitlines()[0].startswith("id,")

    retracted = demonstrations["retract_demonstration"].sync(client=client,
                                                              demonstration_id=recorded.id)
    assert isinstance(retracted, models.DemonstrationPublic) and retracted.retracted_at
    again = demonstrations["retract_demonstration"].sync(client=client,
                                                          demonstration_id=recorded.id)
    assert isinstance(again, models.ErrorBody) and again.detail[0].loc == ["path",
                                                                           "demonstration_id"]
    restored = {(r.object_, r.state, r.goal, r.action): r.count
                for r in export_policy.sync(client=client).policy}
    assert restored.get(first_move, 0) == 0

    # A second claim, given back before its lease ends.
    other = claim_query.sync(client=client, body=models.ClaimCreate(object_=ball))
    assert isinstance(other, models.ClaimPublic)
    response = release_claim.sync_detailed(
        client=client, object_id=models.ObjectId(other.query.object_),
        start=other.query.start, goal=other.query.goal)
    assert response.status_code == 204

    # Bad input comes back as the one error body, typed.
    refused = demonstrations["record_demonstration"].sync(
        client=client, body=models.DemonstrationCreate(object_=ball, sequence=[24, 24],
                                                       subject="S1"))
    assert isinstance(refused, models.ErrorBody) and refused.detail[0].msg
