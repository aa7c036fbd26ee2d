"""A viser scene of the hand and an object: show one grasp, or play a grasp sequence.

One `HandScene` per connected client (or one on `server.scene` for a shared view). Playback
runs in a worker thread that paces itself with `threading.Event.wait`, so nothing ever sleeps
inside viser's event loop; every update of joints and object pose happens under one lock, so
pause/resume/step from GUI callbacks (which viser runs in its thread pool) never interleave
with a frame.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import viser
from viser import transforms as vtf
from viser.extras import ViserUrdf

from app.viewer.hand_model import URDF_PATH
from app.viewer.placement import (
    PALM_FRAME,
    Pose,
    grasp_object_pose,
    load_hand,
    sequence_object_poses,
)
from app.viewer.postures import JointConfig, hand_object, posture, sequence_frames

DEFAULT_STEPS_PER_TRANSITION = 30
DEFAULT_FRAME_PERIOD = 1.0 / 30.0  # seconds


class HandScene:
    """The hand, an optional object and the animation state of one viser scene."""

    def __init__(
        self,
        target: viser.ViserServer | viser.ClientHandle,
        *,
        root: str = "/hand",
        urdf_path: Path = URDF_PATH,
        frame_period: float = DEFAULT_FRAME_PERIOD,
        steps_per_transition: int = DEFAULT_STEPS_PER_TRANSITION,
    ) -> None:
        self._scene = target.scene
        self._root = root
        self._frame_period = frame_period
        self._steps = steps_per_transition
        self._lock = threading.Lock()
        # Commands (show, play, stop, ...) may come from several threads at once (HTTP
        # requests, viser callbacks); one at a time, so that no playback thread is orphaned.
        self._control = threading.RLock()
        self._root_frame = self._scene.add_frame(root, show_axes=False)
        # ViserUrdf mutates its URDF's configuration; placement gets its own copy for FK.
        self._display = load_hand(urdf_path, with_meshes=True)
        self._kinematics = load_hand(urdf_path)
        self.hand = ViserUrdf(target, self._display, root_node_name=root)
        self._object_frame = self._scene.add_frame(f"{root}/object", show_axes=False)
        self._object_nodes: list[viser.SceneNodeHandle] = []
        self._object_id: str | None = None
        self._frames: list[JointConfig] = []
        self._poses: list[Pose] = []
        self._index = 0
        self._loop = False
        self._worker: threading.Thread | None = None
        self._stop = threading.Event()
        self._running = threading.Event()  # set while not paused

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Return the hand's actuated joint names in URDF order."""
        return self.hand.get_actuated_joint_names()

    @property
    def object_id(self) -> str | None:
        """Return the key of the object shown, if any."""
        return self._object_id

    @property
    def frame_index(self) -> int:
        """Return the index of the frame last shown by playback."""
        return self._index

    @property
    def frame_count(self) -> int:
        """Return the number of frames of the current sequence (0 if none)."""
        return len(self._frames)

    @property
    def steps_per_transition(self) -> int:
        """Return the number of frames between two grasps of a sequence."""
        return self._steps

    @property
    def configuration(self) -> JointConfig:
        """Return the joint angles (rad) last shown, by joint name."""
        with self._lock:
            return dict(zip(self.joint_names, map(float, self._display.cfg), strict=True))

    @property
    def playing(self) -> bool:
        """Return whether a sequence is playing and not paused."""
        return self._worker is not None and self._worker.is_alive() and self._running.is_set()

    def set_object(self, object_id: str | None) -> None:
        """Given an object id (or None), replace the object primitives shown in the scene."""
        with self._lock:
            for node in self._object_nodes:
                node.remove()
            self._object_nodes = []
            self._object_id = object_id
            if object_id is None:
                return
            for index, part in enumerate(hand_object(object_id).parts):
                name = f"{self._root}/object/{part.shape}{index}"
                if part.shape == "sphere":
                    node = self._scene.add_icosphere(
                        name, radius=part.radius, color=part.color, position=part.offset
                    )
                elif part.shape == "cylinder":
                    node = self._scene.add_cylinder(
                        name,
                        radius=part.radius,
                        height=part.length,
                        color=part.color,
                        position=part.offset,
                    )
                else:
                    node = self._scene.add_box(
                        name, color=part.color, dimensions=part.size, position=part.offset
                    )
                self._object_nodes.append(node)

    def show_joints(self, joints: Mapping[str, float], object_pose: Pose | None = None) -> None:
        """Given a full joint configuration (rad) and an object pose in the palm frame, show it."""
        with self._lock:
            self._apply(joints, object_pose)

    def show_grasp(self, grasp_id: int, object_id: str | None = None) -> None:
        """Given a grasp id and optionally an object id, stop playback and show that grasp."""
        with self._control:
            self.stop()
            if object_id != self._object_id:
                self.set_object(object_id)
            pose = None
            if object_id is not None:
                pose = grasp_object_pose(self._kinematics, grasp_id, object_id)
            self.show_joints(posture(grasp_id), pose)

    def play(
        self, grasp_ids: Sequence[int], object_id: str | None = None, *, loop: bool = False
    ) -> None:
        """Given a grasp sequence, animate it from a worker thread (interpolating joints)."""
        with self._control:
            self.stop()
            if object_id != self._object_id:
                self.set_object(object_id)
            frames = sequence_frames(grasp_ids, self._steps)
            poses = (
                []
                if object_id is None
                else sequence_object_poses(self._kinematics, grasp_ids, object_id, self._steps)
            )
            with self._lock:
                self._frames, self._poses, self._index = frames, poses, 0
            self._loop = loop
            if frames:
                self._start_worker()

    def pause(self) -> None:
        """Pause playback at the current frame."""
        self._running.clear()

    def resume(self) -> None:
        """Resume a paused playback (or one that ended early through stepping back)."""
        with self._control:
            ended = self._worker is None or not self._worker.is_alive()
            if ended and self._index + 1 < len(self._frames):
                self._start_worker()
            self._running.set()

    def step(self) -> None:
        """Pause playback and show the next frame of the sequence (if any)."""
        self.pause()
        with self._lock:
            if self._index + 1 < len(self._frames):
                self._index += 1
                self._show_frame(self._index)

    def step_grasp(self, direction: int = 1) -> None:
        """Pause playback and show the next grasp of the sequence (the previous one if
        direction < 0); between two grasps, the one ahead (or behind) the current frame."""
        with self._control:
            self.pause()
            with self._lock:
                if not self._frames:
                    return
                last = len(self._frames) - 1
                if direction >= 0:
                    target = min((self._index // self._steps + 1) * self._steps, last)
                else:
                    target = max((-(-self._index // self._steps) - 1) * self._steps, 0)
                self._index = target
                self._show_frame(target)

    def join(self, timeout: float | None = None) -> bool:
        """Wait up to timeout seconds for playback to end; return whether it has ended."""
        worker = self._worker
        if worker is not None:
            worker.join(timeout)
        return worker is None or not worker.is_alive()

    def stop(self) -> None:
        """Stop playback and wait for the worker thread to end."""
        with self._control:
            self._stop.set()
            self._running.set()  # wake a paused worker so it can see the stop
            worker, self._worker = self._worker, None
            if worker is not None and worker is not threading.current_thread():
                worker.join()
            self._running.clear()

    def close(self) -> None:
        """Stop playback and remove the hand and the object from the scene."""
        with self._control:
            self.stop()
            with self._lock:
                # Removing the root removes every node below it; ViserUrdf.remove() would warn
                # about removing children twice.
                self._object_nodes, self._object_id = [], None
                self._root_frame.remove()

    def _start_worker(self) -> None:
        """Start the playback thread from the current frame."""
        self._stop.clear()
        self._running.set()
        self._worker = threading.Thread(
            target=self._run, args=(self._loop,), daemon=True, name="hand-scene-playback"
        )
        self._worker.start()

    def _run(self, loop: bool) -> None:
        """Show frames until the end (or forever if looping), honouring pause and stop."""
        with self._lock:
            self._show_frame(self._index)
        while not self._stop.is_set():
            self._running.wait()
            if self._stop.wait(self._frame_period):
                return
            with self._lock:
                if self._stop.is_set():
                    return
                if not self._running.is_set():  # paused (or stepped) while waiting
                    continue
                if self._index + 1 < len(self._frames):
                    self._index += 1
                elif loop:
                    self._index = 0
                else:
                    return
                self._show_frame(self._index)

    def _show_frame(self, index: int) -> None:
        """Show one frame of the current sequence; the caller holds the lock."""
        self._apply(self._frames[index], self._poses[index] if self._poses else None)

    def _apply(self, joints: Mapping[str, float], object_pose: Pose | None) -> None:
        """Set the hand's joints and place the object relative to the palm; caller holds lock."""
        self.hand.update_cfg(np.array([joints[name] for name in self.joint_names]))
        if object_pose is None:
            return
        palm = self._display.get_transform(PALM_FRAME)
        rotation = palm[:3, :3] @ object_pose.rotation
        self._object_frame.position = palm[:3, :3] @ object_pose.position + palm[:3, 3]
        self._object_frame.wxyz = vtf.SO3.from_matrix(rotation).wxyz
