"""policy=inferred (paper V, `model.inference`): success probabilities inferred from the
demonstrations plan a move the expert calls impossible once subjects keep making it, and the
Expert page's matrix, the novel transitions and the exports carry the inferred p."""

from __future__ import annotations

import io

import numpy as np
from fastapi.testclient import TestClient

from tests.api.lab import record

API = "/api/v1"
#: Medium Wrap on the bottle's body -> Palmar Pinch on its neck and cap: impossible for the
#: expert (slide_and_regrasp), tests/api/test_novel_transitions.py.
NOVEL = (3, 9)
OBJECT = "bottle"


def _plan(client: TestClient, policy: str, start: int = NOVEL[0], goal: int = NOVEL[1]) -> dict:
    response = client.get(f"{API}/plan", params={"start": start, "goal": goal, "object": OBJECT,
                                                 "policy": policy})
    assert response.status_code == 200, response.text
    assert response.json()["policy"] == policy
    return response.json()


def test_without_demonstrations_the_inferred_policy_is_the_experts(client: TestClient) -> None:
    for start, goal in ((3, 9), (9, 3), (2, 28)):
        inferred, initial = _plan(client, "inferred", start, goal), _plan(client, "initial",
                                                                         start, goal)
        assert inferred["sequences"] == initial["sequences"]
    matrix = client.get(f"{API}/transitions/inferred", params={"object": OBJECT}).json()
    assert matrix["demonstrations"] == 0
    assert matrix["p"] == matrix["p_expert"]
    assert not any(any(row) for row in matrix["disagrees"])


def test_a_novel_move_subjects_keep_making_gets_its_p_from_them(client: TestClient) -> None:
    before = _plan(client, "inferred")["sequences"][0]["grasps"]
    assert NOVEL not in zip(before, before[1:])
    for k in range(13):
        record(client, list(NOVEL), f"S{k % 3}", object_id=OBJECT)
    record(client, [3, 2, 9], "S3", object_id=OBJECT)
    [novel] = client.get(f"{API}/transitions/novel", params={"object": OBJECT}).json()
    assert (novel["from"], novel["to"], novel["class"]) == (*NOVEL, "impossible")
    assert 0 < novel["p_low"] < novel["p_inferred"] < novel["p_high"] <= 1
    matrix = client.get(f"{API}/transitions/inferred", params={"object": OBJECT}).json()
    i, j = (matrix["grasps"].index(g) for g in NOVEL)
    assert matrix["p"][i][j] == novel["p_inferred"] and matrix["p_expert"][i][j] == 0.0
    assert matrix["inferred"][i][j] and matrix["disagrees"][i][j]
    assert matrix["p"][i][i] is None  # a hold
    # Thirteen of fourteen went straight where a detour was possible: the inferred plan does too,
    # the expert's and the learned policy's never take the move.
    assert _plan(client, "inferred")["sequences"][0]["grasps"] == list(NOVEL)
    for policy in ("initial", "learned"):
        grasps = _plan(client, policy)["sequences"][0]["grasps"]
        assert NOVEL not in zip(grasps, grasps[1:])
    document = client.get(f"{API}/policy/export", params={"policy": "inferred"}).json()
    assert document["selected_policy"] == "inferred"
    row = next(t for t in document["transitions"]
               if (t["object"], t["from"], t["to"]) == (OBJECT, *NOVEL))
    assert row["p"] == novel["p_inferred"] and row["p_expert"] == 0.0 and row["disagrees"]
    assert all(r["q"] == r["q_inferred"] for r in document["policy"])
    csv = client.get(f"{API}/policy/export", params={"policy": "inferred", "format": "csv"})
    assert csv.text.splitlines()[0].endswith(",q_learned,q_inferred")
    npz = np.load(io.BytesIO(client.get(f"{API}/policy/export",
                                        params={"policy": "inferred", "format": "npz"}).content))
    assert npz["success_inferred"].shape == npz["success"].shape
    assert npz["success_inferred_logit_sd"].shape == npz["success"].shape


def test_an_unknown_policy_is_refused_naming_the_allowed_ones(client: TestClient) -> None:
    response = client.get(f"{API}/plan", params={"start": 3, "goal": 9, "object": OBJECT,
                                                 "policy": "guessed"})
    assert response.status_code == 422
    assert "inferred" in response.text and "policy" in response.text
    assert client.get(f"{API}/transitions/inferred",
                      params={"object": "teapot"}).status_code == 422
