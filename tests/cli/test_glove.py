"""`inhand glove recognise` and `inhand glove calibrate`: the API's answers, from a CSV file."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from fastapi.testclient import TestClient

from tests.cli.runner import run
from tests.glove_streams import csv_text, posture_stream


def _recording(tmp_path: Path, grasps: list[int], name: str = "take.csv", **stream) -> Path:
    path = tmp_path / name
    path.write_text(csv_text(posture_stream(grasps, **stream)))
    return path


def test_recognise_finds_the_three_grasps_of_a_recording(database_url: str, tmp_path: Path):
    path = _recording(tmp_path, [24, 14, 27], noise_deg=3.0, seed=1)
    result = run("glove", "recognise", str(path), "--object", "ball", "--json",
                 database_url=database_url)
    assert result.exit_code == 0, result.output
    answer = json.loads(result.output)
    assert answer["sequence"] == [24, 14, 27]
    assert answer["stream_id"] == "sha256:" + hashlib.sha256(path.read_bytes()).hexdigest()
    text = run("glove", "recognise", str(path), "--object", "ball", database_url=database_url)
    assert text.exit_code == 0
    assert "sequence: 24 -> 14 -> 27" in text.output and "Tripod" in text.output
    assert "not used: WRJ2, WRJ1" in text.output


def test_recognise_json_is_the_apis_answer(database_url: str, client: TestClient,
                                           tmp_path: Path) -> None:
    path = _recording(tmp_path, [24, 14, 27], noise_deg=3.0, seed=4)
    result = run("glove", "recognise", str(path), "--object", "ball", "--json",
                 database_url=database_url)
    answer = client.post("/api/v1/recognitions", params={"object": "ball"},
                         content=path.read_bytes(), headers={"Content-Type": "text/csv"})
    assert answer.status_code == 200, answer.text
    assert json.loads(result.output) == answer.json()


def test_calibrate_json_is_the_apis_answer(database_url: str, client: TestClient,
                                           tmp_path: Path) -> None:
    path = _recording(tmp_path, [24, 14], "calibration.csv", noise_deg=1.0, seed=2,
                      open_between=True)
    stored = json.loads(run("glove", "calibrate", str(path), "--subject", "S1", "--grasps", "24,14",
                            "--json", database_url=database_url).output)
    answer = client.post("/api/v1/subjects/S2/calibration", params={"grasps": "24,14"},
                         content=path.read_bytes(), headers={"Content-Type": "text/csv"})
    assert answer.status_code == 201, answer.text
    api = answer.json()
    assert stored.pop("calibrated_at").endswith("Z") and api.pop("calibrated_at").endswith("Z")
    assert stored == api | {"subject": "S1"}


def test_a_calibration_then_recognition_uses_the_subjects_postures(
    database_url: str, tmp_path: Path,
) -> None:
    calibration = _recording(tmp_path, [24, 14], "calibration.csv", noise_deg=1.0, seed=2,
                             open_between=True)
    stored = run("glove", "calibrate", str(calibration), "--subject", "S1", "--grasps", "24,14",
                 "--json", database_url=database_url)
    assert stored.exit_code == 0, stored.output
    assert [p["grasp"] for p in json.loads(stored.output)["postures"]] == [24, 14]
    take = _recording(tmp_path, [14, 24], noise_deg=1.0, seed=3)
    result = run("glove", "recognise", str(take), "--subject", "S1", database_url=database_url)
    assert result.exit_code == 0, result.output
    assert "the subject's calibrated postures" in result.output


def test_mistakes_are_named_with_exit_status_2(database_url: str, tmp_path: Path) -> None:
    path = _recording(tmp_path, [24], noise_deg=1.0)
    unknown = run("glove", "recognise", str(path), "--object", "spoon", database_url=database_url)
    assert unknown.exit_code == 2 and "unknown object 'spoon'" in unknown.output
    missing = run("glove", "recognise", str(tmp_path / "none.csv"), database_url=database_url)
    assert missing.exit_code == 2 and "cannot read" in missing.output
    bad = tmp_path / "bad.csv"
    bad.write_text("t,FFJ3\n0,0.1\n0.1,x\n")
    refused = run("glove", "recognise", str(bad), database_url=database_url)
    assert refused.exit_code == 2 and "'x' is not a number" in refused.output
    mapping = tmp_path / "glove.toml"
    mapping.write_text('[channels]\nindex = "FFJ9"\n')
    wrong = run("glove", "recognise", str(path), "--mapping", str(mapping),
                database_url=database_url)
    assert wrong.exit_code == 2 and "FFJ9" in wrong.output
    grasps = run("glove", "calibrate", str(path), "--subject", "S1", "--grasps", "24,x",
                 database_url=database_url)
    assert grasps.exit_code == 2 and "grasp numbers" in grasps.output
