"""Data-glove recording over HTTP: the hand's vocabulary, recognition of streams made from the
postures (JSON and CSV), the glove mapping, per-subject calibration, the stream id on a
demonstration, and bad input refused with the field named and nothing stored."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from urllib.parse import quote

import numpy as np
import pytest
from fastapi.testclient import TestClient

from app.config import Settings
from app.main import create_app
from app.services.glove.streams import MAX_FRAMES
from app.viewer.postures import JOINT_NAMES, default_postures
from tests.glove_streams import csv_text, json_body, posture_stream

API = "/api/v1"
THREE = [13, 14, 27]  # precision sphere, tripod, quadpod: a ball sequence


def _recognise(client: TestClient, body: dict, **query: str):
    return client.post(f"{API}/recognitions", json=body, params=query)


def _refused(response, status: int, location: tuple) -> str:
    """The message of a refusal with `status` whose detail names `location`."""
    assert response.status_code == status, response.text[:500]
    detail = response.json()["detail"]
    assert any(tuple(d["loc"][: len(location)]) == location for d in detail), detail
    return detail[0]["msg"]


def test_the_hand_lists_the_joints_and_every_posture_as_stored(client: TestClient) -> None:
    hand = client.get(f"{API}/hand").json()
    assert hand["joints"] == list(JOINT_NAMES) and hand["units"] == "radians"
    assert "WRJ1" not in hand["recognised_joints"] and "THJ5" in hand["recognised_joints"]
    stored = default_postures()
    assert [p["grasp"] for p in hand["postures"]] == list(range(1, 34))
    for posture in hand["postures"]:
        assert posture["q"] == [stored.grasps[posture["grasp"]].joints[j] for j in JOINT_NAMES]
    assert hand["channels"] == [] and hand["mapping_units"] == "radians"


def test_three_postures_with_moderate_noise_come_back_as_those_three_grasps(
    client: TestClient,
) -> None:
    stream = posture_stream(THREE, noise_deg=3.0, seed=1)
    response = _recognise(client, json_body(stream, object="ball"))
    assert response.status_code == 200, response.text
    result = response.json()
    assert result["sequence"] == THREE
    assert [s["grasp"] for s in result["segments"]] == THREE
    for segment, (start, end) in zip(result["segments"], stream.dwells[1:4], strict=True):
        assert segment["start_s"] < end and start < segment["end_s"]
        assert 0.5 < segment["confidence"] <= 1.0
        assert len(segment["alternatives"]) == 4
        assert all(a["grasp"] != segment["grasp"] and 0 <= a["score"] <= segment["confidence"]
                   for a in segment["alternatives"])
        assert segment["ruled_out"] is False
    assert len(result["rests"]) == 2  # the open hand before and after
    assert result["joints"] == {"used": [j for j in JOINT_NAMES if not j.startswith("WR")],
                                "missing": [], "ignored": ["WRJ2", "WRJ1"]}
    assert result["templates"] == "postures" and result["object"] == "ball"
    assert 2.0 < result["noise_deg"] < 4.0


def test_csv_gives_the_same_and_the_stream_id_is_the_files_sha256(client: TestClient) -> None:
    text = csv_text(posture_stream(THREE, noise_deg=3.0, seed=2))
    response = client.post(f"{API}/recognitions", params={"object": "ball"}, content=text,
                           headers={"Content-Type": "text/csv; charset=utf-8"})
    assert response.status_code == 200, response.text
    assert response.json()["sequence"] == THREE
    assert response.json()["stream_id"] == "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def test_a_grasp_the_object_rules_out_is_still_proposed_and_marked(client: TestClient) -> None:
    # 22 Parallel Extension is impossible for the ball; clear evidence still wins.
    result = _recognise(client, json_body(posture_stream([22, 13], noise_deg=1.0, seed=3),
                                          object="ball")).json()
    assert result["sequence"] == [22, 13]
    assert [s["ruled_out"] for s in result["segments"]] == [True, False]


def test_a_stream_that_never_holds_still_proposes_nothing_and_says_why(
    client: TestClient,
) -> None:
    times = np.arange(120) / 60.0
    frames = [{"t": float(t), "q": [float(t)] * len(JOINT_NAMES)} for t in times]
    result = _recognise(client, {"joints": list(JOINT_NAMES), "frames": frames}).json()
    assert result["sequence"] == [] and result["segments"] == []
    assert "never stayed still" in result["reason"]


def test_missing_joints_are_allowed_and_reported(client: TestClient) -> None:
    body = json_body(posture_stream(THREE, noise_deg=1.0, seed=4))
    keep = [k for k, j in enumerate(JOINT_NAMES) if not j.startswith(("LF", "WR"))]
    body["joints"] = [body["joints"][k] for k in keep]
    for frame in body["frames"]:
        frame["q"] = [frame["q"][k] for k in keep]
    result = _recognise(client, body).json()
    assert result["sequence"] == THREE
    assert result["joints"]["missing"] == ["LFJ5", "LFJ4", "LFJ3", "LFJ2", "LFJ1"]
    assert result["joints"]["ignored"] == []


def _body_with(**change) -> dict:
    body = json_body(posture_stream([24], noise_deg=1.0, seed=5, rests=False))
    body.update(change)
    return body


def _frames_with(k: int, **change) -> dict:
    body = _body_with()
    body["frames"][k].update(change)
    return body


@pytest.mark.parametrize(("body", "location", "says"), [
    pytest.param(_frames_with(3, q=[0.1] * 5), ("body", "frames", 3, "q"), "expected 24",
                 id="wrong-joint-count"),
    pytest.param(_frames_with(7, t=0.01), ("body", "frames", 7, "t"), "strictly increasing",
                 id="time-goes-back"),
    pytest.param(_frames_with(8, t=_body_with()["frames"][7]["t"]), ("body", "frames", 8, "t"),
                 "strictly increasing", id="time-repeats"),
    pytest.param(_body_with(frames=[]), ("body", "frames"), "at least 2", id="empty-stream"),
    pytest.param(_body_with(frames=[{"t": 0.0, "q": [0.0] * 24}]), ("body", "frames"),
                 "at least 2", id="one-frame"),
    pytest.param(_body_with(joints=["FFJ3", "thumb_roll"], frames=[
        {"t": 0.0, "q": [0.1, 0.2]}, {"t": 0.1, "q": [0.1, 0.2]}]), ("body", "joints", 1),
        "unknown channel 'thumb_roll'", id="unknown-joint"),
    pytest.param(_body_with(joints=["FFJ3", "FFJ3"], frames=[
        {"t": 0.0, "q": [0.1, 0.2]}, {"t": 0.1, "q": [0.1, 0.2]}]), ("body", "joints", 1),
        "both give FFJ3", id="joint-twice"),
    pytest.param(_body_with(joints=["WRJ1"], frames=[
        {"t": 0.0, "q": [0.1]}, {"t": 0.1, "q": [0.1]}]), ("body", "joints"),
        "no finger or thumb joint", id="wrist-only"),
    pytest.param(_frames_with(2, q=[45.0] * 24), ("body", "frames", 2, "q", 0), "degrees",
                 id="degrees-as-radians"),
    pytest.param(_body_with(object="spoon"), ("body", "object"), "unknown object",
                 id="unknown-object"),
    pytest.param(_body_with(subject="S\u0001"), ("body", "subject"), "control characters",
                 id="control-character-subject"),
    pytest.param(_body_with(colour="red"), ("body", "colour"), "Extra inputs",
                 id="unknown-field"),
])
def test_bad_streams_are_refused_naming_the_field(client, body, location, says) -> None:
    assert says in _refused(_recognise(client, body), 422, location)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_an_angle_that_is_not_finite_is_refused(client: TestClient, value: float) -> None:
    body = _body_with()
    body["frames"][4]["q"][2] = value
    response = client.post(f"{API}/recognitions", headers={"Content-Type": "application/json"},
                           content=json.dumps(body))  # Python's json writes NaN and Infinity
    assert "finite" in _refused(response, 422, ("body", "frames", 4, "q", 2))


def test_object_given_in_body_and_query_is_refused(client: TestClient) -> None:
    response = _recognise(client, _body_with(object="ball"), object="pen")
    assert "both" in _refused(response, 422, ("query", "object"))


@pytest.mark.parametrize(("text", "location", "says"), [
    ("time,FFJ3\n0,0.1\n", ("body", "line", 1), "header"),
    ("t,FFJ3\n0,0.1\n0.1,abc\n", ("body", "line", 3, "FFJ3"), "not a number"),
    ("t,FFJ3\n0,0.1\n0.1\n", ("body", "line", 3), "the header names 2"),
    ("t,FFJ3\n0,0.1\n0.1,nan\n", ("body", "line", 3, "FFJ3"), "finite"),
    ("t,FFJ3\n0.2,0.1\n0.1,0.1\n", ("body", "line", 3, "t"), "strictly increasing"),
    ("# only a comment\n\n", ("body",), "empty"),
    ("t,FFJ3\n", ("body",), "at least 2"),
    ("t\r\x0b,", ("body", "line", 1), "no channels"),  # found by schemathesis: was a 500
    ("t,FFJ3\n0," + "1" * 200_000 + "\n", ("body", "line", 2), "not CSV"),  # field too long
])
def test_bad_csv_is_refused_naming_the_line(client, text, location, says) -> None:
    response = client.post(f"{API}/recognitions", content=text,
                           headers={"Content-Type": "text/csv"})
    assert says in _refused(response, 422, location)


def test_a_body_in_another_format_is_refused(client: TestClient) -> None:
    response = client.post(f"{API}/recognitions", content=b"\x00\x01",
                           headers={"Content-Type": "application/octet-stream"})
    assert "text/csv" in _refused(response, 415, ("header", "content-type"))


def test_more_frames_than_the_limit_is_413_naming_frames(client: TestClient) -> None:
    text = "t,FFJ3\n" + "".join(f"{k},0\n" for k in range(MAX_FRAMES + 1))
    response = client.post(f"{API}/recognitions", content=text,
                           headers={"Content-Type": "text/csv"})
    assert str(MAX_FRAMES) in _refused(response, 413, ("body", "frames"))


def test_a_million_frames_are_refused_before_they_are_read(client: TestClient) -> None:
    line = "0.000000," + ",".join(["0.000000"] * 24) + "\n"
    response = client.post(f"{API}/recognitions", content="t," + ",".join(JOINT_NAMES) + "\n"
                           + line * 1_000_000, headers={"Content-Type": "text/csv"})
    assert "larger than" in _refused(response, 413, ("body",))


def test_streams_may_be_larger_than_other_bodies(client: TestClient) -> None:
    stream = posture_stream(THREE * 4, noise_deg=3.0, rate_hz=120.0, seed=6)
    text = json.dumps(json_body(stream))
    assert len(text) > 1_000_000  # the limit of every other body
    assert client.post(f"{API}/recognitions", content=text,
                       headers={"Content-Type": "application/json"}).status_code == 200
    assert client.post(f"{API}/demonstrations", content=text,
                       headers={"Content-Type": "application/json"}).status_code == 413


def test_a_glove_mapping_names_channels_in_degrees_and_ignores_some(
    database_url: str, tmp_path: Path, admin_token: str,
) -> None:
    mapping = tmp_path / "glove.toml"
    mapping.write_text('units = "degrees"\nignore = ["palm_arch"]\n[channels]\n'
                       'index_mcp = "FFJ3"\n'
                       'thumb_rotation = { joint = "THJ5", scale = -1.0, offset = 0.0 }\n')
    app = create_app(Settings(database_url=database_url, viewer_port=0, glove_mapping=mapping))
    body = json_body(posture_stream(THREE, noise_deg=1.0, seed=7))
    columns = {j: k for k, j in enumerate(JOINT_NAMES)}
    names = {"FFJ3": "index_mcp", "THJ5": "thumb_rotation"}
    sign = {"THJ5": -1.0}
    body["joints"] = [names.get(j, j) for j in JOINT_NAMES] + ["palm_arch"]
    for frame in body["frames"]:
        frame["q"] = [math.degrees(frame["q"][columns[j]]) * sign.get(j, 1.0)
                      for j in JOINT_NAMES] + [12.5]
    with TestClient(app) as client:
        client.headers["Authorization"] = f"Bearer {admin_token}"
        result = _recognise(client, body).json()
        hand = client.get(f"{API}/hand").json()
    assert result["sequence"] == THREE
    assert result["joints"]["ignored"] == ["palm_arch", "WRJ2", "WRJ1"]
    assert {c["channel"]: c["joint"] for c in hand["channels"]} == {
        "index_mcp": "FFJ3", "thumb_rotation": "THJ5"}
    assert hand["mapping"] == str(mapping) and hand["mapping_units"] == "degrees"


# A glove that sits so that each grasp reads 70 % of the way towards its look-alike: without
# calibration 24 reads as 31; the subject's own postures put it right.
POSTURES = default_postures()
_TIP, _RING = (np.array([POSTURES.grasps[g].joints[j] for j in JOINT_NAMES]) for g in (24, 31))
OFFSET = 0.7 * (_RING - _TIP)


def _calibration(grasps: list[int], seed: int = 8) -> dict:
    return json_body(posture_stream(grasps, noise_deg=1.0, seed=seed, offset=OFFSET,
                                    open_between=True), grasps=grasps)


def test_a_calibration_corrects_a_glove_that_sits_askew(client: TestClient) -> None:
    askew = json_body(posture_stream([24, 14], noise_deg=1.0, seed=9, offset=OFFSET))
    assert _recognise(client, askew, subject="S7").json()["sequence"][0] == 31
    stored = client.post(f"{API}/subjects/S7/calibration", json=_calibration([24, 31, 14]))
    assert stored.status_code == 201, stored.text
    assert [p["grasp"] for p in stored.json()["postures"]] == [24, 31, 14]
    assert stored.json()["postures"][0]["angles"]["FFJ3"] == pytest.approx(
        POSTURES.grasps[24].joints["FFJ3"] + OFFSET[JOINT_NAMES.index("FFJ3")], abs=0.01)
    result = _recognise(client, askew, subject="S7").json()
    assert result["templates"] == "subject" and result["sequence"] == [24, 14]
    other = _recognise(client, askew, subject="S8").json()
    assert other["templates"] == "postures"
    shown = client.get(f"{API}/subjects/S7/calibration").json()
    assert [p["grasp"] for p in shown["postures"]] == [14, 24, 31]
    assert client.delete(f"{API}/subjects/S7/calibration").status_code == 200
    assert client.get(f"{API}/subjects/S7/calibration").status_code == 404


def test_a_new_calibration_replaces_the_old_one(client: TestClient) -> None:
    client.post(f"{API}/subjects/S1/calibration", json=_calibration([24, 31]))
    client.post(f"{API}/subjects/S1/calibration", json=_calibration([14], seed=10))
    shown = client.get(f"{API}/subjects/S1/calibration").json()
    assert [p["grasp"] for p in shown["postures"]] == [14]


def test_a_calibration_as_csv_names_its_grasps_in_the_query(client: TestClient) -> None:
    text = csv_text(posture_stream([24, 14], noise_deg=1.0, seed=11))
    response = client.post(f"{API}/subjects/S2/calibration", params={"grasps": "24,14"},
                           content=text, headers={"Content-Type": "text/csv"})
    assert response.status_code == 201, response.text
    assert response.json()["stream_id"] == "sha256:" + hashlib.sha256(text.encode()).hexdigest()


@pytest.mark.parametrize(("grasps", "location", "says"), [
    ([24, 14], ("body", "grasps"), "holds 3 grasp(s)"),
    ([24, 14, 24], ("body", "grasps", 2), "named twice"),
    ([24, 14, 99], ("body", "grasps", 2), "unknown grasp 99"),
    ([], ("body", "grasps"), "name the grasps"),
])
def test_a_calibration_that_does_not_fit_its_stream_stores_nothing(
    client: TestClient, grasps, location, says,
) -> None:
    body = _calibration([24, 31, 14])
    body["grasps"] = grasps
    response = client.post(f"{API}/subjects/S3/calibration", json=body)
    assert says in _refused(response, 422, location)
    assert client.get(f"{API}/subjects/S3/calibration").status_code == 404


def test_a_subject_whose_name_holds_a_slash_has_its_own_calibration(client: TestClient) -> None:
    # Subject names are free text; "/" or a line break in one, sent percent-encoded, is still
    # that subject (they were routed past the API to the static pages: 405, 404).
    calibration = f"{API}/subjects/{quote('lab/S9', safe='')}/calibration"
    assert client.get(calibration).status_code == 404
    assert client.delete(calibration).status_code == 404
    assert client.post(calibration, json=_calibration([24, 31])).status_code == 201
    assert client.get(calibration).json()["subject"] == "lab/S9"
    assert client.get(f"{API}/subjects/S9/calibration").status_code == 404
    assert client.delete(calibration).status_code == 200
    two_lines = f"{API}/subjects/{quote(chr(10).join(['S9', 'S10']), safe='')}/calibration"
    assert client.post(two_lines, json=_calibration([24, 31])).status_code == 201
    assert client.get(two_lines).json()["subject"] == "S9\nS10"


def test_calibrations_need_a_token(anonymous_client: TestClient) -> None:
    calibration = f"{API}/subjects/S1/calibration"
    assert anonymous_client.post(calibration, json=_calibration([24])).status_code == 401
    assert anonymous_client.get(calibration).status_code == 401
    assert anonymous_client.delete(calibration).status_code == 401


def test_a_demonstration_keeps_the_stream_it_was_recognised_from(client: TestClient) -> None:
    result = _recognise(client, json_body(posture_stream(THREE, seed=12), object="ball")).json()
    recorded = client.post(f"{API}/demonstrations", json={
        "object": "ball", "sequence": result["sequence"], "subject": "S1",
        "stream_id": result["stream_id"]})
    assert recorded.status_code == 201, recorded.text
    shown = client.get(f"{API}/demonstrations/{recorded.json()['id']}").json()
    assert shown["stream_id"] == result["stream_id"] and shown["sequence"] == THREE
    plain = client.post(f"{API}/demonstrations", json={
        "object": "ball", "sequence": THREE, "subject": "S1"}).json()
    assert client.get(f"{API}/demonstrations/{plain['id']}").json()["stream_id"] is None


def test_a_stream_id_with_control_characters_is_refused(client: TestClient) -> None:
    before = client.get(f"{API}/demonstrations").json()["total"]
    response = client.post(f"{API}/demonstrations", json={
        "object": "ball", "sequence": THREE, "subject": "S1", "stream_id": "a\u0000b"})
    _refused(response, 422, ("body", "stream_id"))
    assert client.get(f"{API}/demonstrations").json()["total"] == before
