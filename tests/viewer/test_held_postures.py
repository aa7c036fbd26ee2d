"""Every allowed (object, grasp) pair's fitted posture holds its object as its grasp says.

The postures are read from seed_data/hand/held_postures.toml (`inhand viewer fit`) and checked
with the holding check (app/viewer/holding.py), against the part of the object each grasp holds
(a mug's handle, a bottle's neck); the fitter is run on a few pairs only, to show
that it reproduces the stored file.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from viser import transforms as vtf

from app.seed import load_seed
from app.viewer.fitting import Fitter, allowed_pairs, held_object
from app.viewer.holding import check_holding, default_hand_shapes, grasp_contacts
from app.viewer.placement import grasp_object_pose, load_hand
from app.viewer.postures import (
    default_held_postures,
    grasp_posture,
    held_posture,
    holding_joints,
    open_posture,
)

LAB = load_seed()
GRASPS = {grasp.id: grasp for grasp in LAB.grasps}
OBJECTS = {obj.id: obj for obj in LAB.objects}
PAIRS = allowed_pairs(LAB.objects, LAB.grasps)
# Pairs whose stored posture does not hold the part its grasp holds yet, each with why; strict,
# so a refit that holds it fails here until it is taken off the list.
NOT_HOLDING_YET = {
    ("mug_handle", 2): "not refitted since the handle became a loop: the fist holds the body",
    ("mug_handle", 19): "not refitted since the handle became a loop",
    ("bottle", 2): "the stored fist holds the body; a refit round the 50 mm neck did not end",
    ("bottle", 27): "four fingertips round the 50 mm neck: the ring finger is 18 mm off it",
}
IDS = [f"{object_id}-{grasp_id}" for object_id, grasp_id in PAIRS]
PARAMS = [pytest.param(*pair, marks=pytest.mark.xfail(reason=NOT_HOLDING_YET[pair], strict=True))
          if pair in NOT_HOLDING_YET else pair for pair in PAIRS]


def test_the_file_holds_exactly_the_allowed_pairs() -> None:
    assert sorted(default_held_postures()) == sorted(PAIRS)


@pytest.mark.parametrize(("object_id", "grasp_id"), PARAMS, ids=IDS)
def test_fitted_posture_holds_its_object(object_id: str, grasp_id: int) -> None:
    pose = grasp_object_pose(load_hand(), grasp_id, object_id)
    check = check_holding(default_hand_shapes(), grasp_contacts(GRASPS[grasp_id]),
                          holding_joints(grasp_id, object_id),
                          held_object(OBJECTS[object_id], grasp_id), pose.rotation, pose.position)
    assert check.passed, check.failures


@pytest.mark.parametrize(("object_id", "grasp_id"), [("pen", 24), ("ball", 11)])
def test_fitter_reproduces_the_stored_posture(object_id: str, grasp_id: int) -> None:
    fitter = Fitter(load_hand(), default_hand_shapes(), open_posture())
    fitted = fitter.fit(GRASPS[grasp_id], grasp_posture(grasp_id),
                        held_object(OBJECTS[object_id], grasp_id))
    stored = held_posture(grasp_id, object_id)
    assert stored is not None
    for name, angle in stored.joints.items():
        assert math.degrees(abs(fitted.joints[name] - angle)) <= 0.01, name
    np.testing.assert_allclose(fitted.pose.position, stored.position, atol=2e-6)
    np.testing.assert_allclose(fitted.pose.rotation,
                               vtf.SO3(np.array(stored.wxyz)).as_matrix(), atol=1e-5)
