"""A viser scene of the hand and an object: show one grasp, or play a grasp sequence.

One `HandScene` per connected client (or one on `server.scene` for a shared view). Playback
(app/viewer/playback.py: each grasp held, then a joint-space move to the next, paper Sec. IV)
runs in a worker thread (app/viewer/playback_thread.py); every update of joints and object pose
happens under one lock, so pause/resume/step from other threads never interleave with a frame.

The camera of a client is framed on the hand and the object (app/viewer/framing.py) when the
object changes, when a sequence is played and when the operator asks for a view; the object
is drawn translucent so that a mug or a book never hides the fingers that hold it.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager
from pathlib import Path

import numpy as np
import viser
import yourdfpy
from numpy.typing import NDArray
from viser import transforms as vtf
from viser.extras import ViserUrdf

from app.viewer.framing import (
    UP,
    VIEW_DIRECTIONS,
    CameraPose,
    CameraView,
    box_corners,
    frame_points,
)
from app.viewer.hand_model import URDF_PATH
from app.viewer.kinematics import LinkSamples, link_samples, posed_points
from app.viewer.placement import (
    PALM_FRAME,
    Pose,
    grasp_object_pose,
    interpolate_pose,
    load_hand,
)
from app.viewer.playback import DEFAULT_HOLD, DEFAULT_MOVE, SPEEDS, Timeline, blend
from app.viewer.playback_thread import PlaybackThread
from app.viewer.postures import JointConfig, hand_object, holding_joints

DEFAULT_FRAME_PERIOD = 1.0 / 30.0  # seconds
#: Opacity of the object: the fingers stay visible through a mug or a book.
OBJECT_OPACITY = 0.55
#: Links that are not framed: the forearm stub and the wrist may leave the image.
UNFRAMED_LINKS = frozenset({"forearm", "wrist"})


def dead_write_scope(target: viser.ViserServer | viser.ClientHandle
                     ) -> Callable[[], AbstractContextManager[None]]:
    """Given a scene's target, return a context expecting writes to a client that just left.

    Viser marks a connection closed before it calls the disconnect callbacks, so a frame can cross
    the departure however fast the hub stops the playback; viser would warn about it once per
    connection (`sanctioned_dead_writes`, viser 1.1's per-connection message buffer, is its own
    scope for such benign writes)."""
    if not isinstance(target, viser.ClientHandle):
        return contextlib.nullcontext
    try:
        return target._websock_connection.get_message_buffer().sanctioned_dead_writes
    except AttributeError as error:
        raise RuntimeError(
            f"viser {viser.__version__} no longer has ClientHandle._websock_connection"
            ".get_message_buffer().sanctioned_dead_writes; app/viewer/scene.py needs another"
            " way to send frames that may cross a client's departure") from error


def held_outline(
    urdf: yourdfpy.URDF, links: Sequence[str], samples: LinkSamples, grasp_ids: Sequence[int],
    object_id: str | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Given the hand, its framed links' samples, grasps and an object, return what to keep in view.

    The points (N, 3, world frame) are the samples of the links' visual primitives, radii (N,) their
    radii, and the corners of the object's parts (radius 0), in each of the grasps: the hand's
    outline, not its joints, so that no finger or palm leaves the image. `urdf` is posed in turn."""
    parts = hand_object(object_id).parts if object_id is not None else ()
    clouds, radii = [], []
    for grasp_id in grasp_ids:
        pose = grasp_object_pose(urdf, grasp_id, object_id) if object_id is not None else None
        urdf.update_cfg(holding_joints(grasp_id, object_id))  # after placement's FK
        poses = np.array([urdf.get_transform(link) for link in links])
        clouds.append(posed_points(samples, poses))
        radii.append(samples.radii)
        if pose is not None:
            palm = urdf.get_transform(PALM_FRAME)
            centres = [part.offset for part in parts]
            halves = [[part.half_extent(axis) for axis in range(3)] for part in parts]
            corners = box_corners(centres, halves, palm[:3, :3] @ pose.rotation,
                                  palm[:3, :3] @ pose.position + palm[:3, 3])
            clouds.append(corners)
            radii.append(np.zeros(len(corners)))
    return np.concatenate(clouds), np.concatenate(radii)


class HandScene:
    """The hand, an optional object, the animation state and the camera of one viser scene."""

    def __init__(
        self,
        target: viser.ViserServer | viser.ClientHandle,
        *,
        root: str = "/hand",
        urdf_path: Path = URDF_PATH,
        frame_period: float = DEFAULT_FRAME_PERIOD,
        hold: float = DEFAULT_HOLD,
        move: float = DEFAULT_MOVE,
    ) -> None:
        self._scene = target.scene
        self._camera = target.camera if isinstance(target, viser.ClientHandle) else None
        self._sending = dead_write_scope(target)
        self._root = root
        self._frame_period = frame_period
        self._hold, self._move = hold, move
        self._lock = threading.Lock()
        # Commands (show, play, stop, ...) may come from several threads at once (HTTP
        # requests, viser callbacks); one at a time, so that no playback thread is orphaned.
        self._control = threading.RLock()
        with self._sending():
            self._root_frame = self._scene.add_frame(root, show_axes=False)
            # ViserUrdf mutates its URDF's configuration; placement and framing get their own
            # copy for forward kinematics.
            self._display = load_hand(urdf_path, with_meshes=True)
            self._kinematics = load_hand(urdf_path)
            self.hand = ViserUrdf(target, self._display, root_node_name=root)
            self._object_frame = self._scene.add_frame(f"{root}/object", show_axes=False)
        self._framed_links = [link for link in self._kinematics.link_map
                              if link not in UNFRAMED_LINKS]
        self._framed_samples = link_samples(self._kinematics, self._framed_links)
        self._object_nodes: list[viser.SceneNodeHandle] = []
        self._object_id: str | None = None
        self._timeline: Timeline | None = None
        self._keyframes: NDArray[np.float64] = np.zeros((0, len(self.joint_names)))
        self._key_poses: list[Pose] = []
        self._clock = 0.0  # seconds into the timeline
        self._shown_position: float | None = None
        self._speed = 1.0
        self._loop = False
        # The grasps shown (one, or a sequence played): a view frames all of them.
        self._shown_grasps: tuple[int, ...] = ()
        self.camera_pose: CameraPose | None = None  # the last framing sent to the camera
        self._player = PlaybackThread(self._lock, frame_period=frame_period)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Return the hand's actuated joint names in URDF order."""
        return self.hand.get_actuated_joint_names()

    @property
    def object_id(self) -> str | None:
        """Return the key of the object shown, if any."""
        return self._object_id

    @property
    def frame_count(self) -> int:
        """Return the number of frames of the current sequence at speed 1 (0 if none)."""
        timeline = self._timeline
        return 0 if timeline is None else round(timeline.duration / self._frame_period) + 1

    @property
    def frame_index(self) -> int:
        """Return the frame (at speed 1) where playback is."""
        return min(round(self._clock / self._frame_period), max(self.frame_count - 1, 0))

    @property
    def grasp_position(self) -> float:
        """Return where playback is: k while grasp k is held, k + f on the way to grasp k + 1."""
        timeline = self._timeline
        return 0.0 if timeline is None else float(timeline.grasp_position(self._clock))

    @property
    def speed(self) -> float:
        """Return the playback speed (1: each grasp held 0.8 s, each move 1 s)."""
        return self._speed

    @property
    def configuration(self) -> JointConfig:
        """Return the joint angles (rad) last shown, by joint name."""
        with self._lock:
            return dict(zip(self.joint_names, map(float, self._display.cfg), strict=True))

    @property
    def playing(self) -> bool:
        """Return whether a sequence is playing and not paused."""
        return self._player.playing

    def set_object(self, object_id: str | None) -> None:
        """Given an object id (or None), replace the object primitives shown in the scene."""
        with self._lock, self._sending():
            for node in self._object_nodes:
                node.remove()
            self._object_nodes = []
            self._object_id = object_id
            if object_id is None:
                return
            for index, part in enumerate(hand_object(object_id).parts):
                name = f"{self._root}/object/{part.shape}{index}"
                look = {"color": part.color, "position": part.offset, "opacity": OBJECT_OPACITY}
                if part.shape == "sphere":
                    node = self._scene.add_icosphere(name, radius=part.radius, **look)
                elif part.shape == "cylinder":
                    node = self._scene.add_cylinder(
                        name, radius=part.radius, height=part.length, **look)
                else:
                    node = self._scene.add_box(name, dimensions=part.size, **look)
                self._object_nodes.append(node)

    def show_grasp(self, grasp_id: int, object_id: str | None = None) -> None:
        """Given a grasp id and optionally an object id, stop playback and show that grasp.

        A new object (or the first command) frames the camera on it."""
        with self._control:
            self.stop()
            changed = object_id != self._object_id or not self._shown_grasps
            if object_id != self._object_id:
                self.set_object(object_id)
            pose = None if object_id is None else self._object_pose(grasp_id, object_id)
            with self._lock:
                self._timeline, self._key_poses, self._shown_position = None, [], None
                self._clock = 0.0
                self._apply(holding_joints(grasp_id, object_id), pose)
            self._shown_grasps = (grasp_id,)
            if changed:
                self._frame([grasp_id], None)

    def play(
        self, grasp_ids: Sequence[int], object_id: str | None = None, *, loop: bool = False
    ) -> None:
        """Given a grasp sequence, frame the camera on all its grasps and animate it.

        A worker thread holds each grasp, then moves in joint space to the next."""
        if not grasp_ids:
            raise ValueError("a sequence to play needs at least one grasp")
        with self._control:
            self.stop()
            if object_id != self._object_id:
                self.set_object(object_id)
            keyframes = np.array([[holding_joints(g, object_id)[name] for name in self.joint_names]
                                  for g in grasp_ids])
            poses = [] if object_id is None else [self._object_pose(g, object_id)
                                                  for g in grasp_ids]
            with self._lock:
                self._timeline = Timeline(len(grasp_ids), self._hold, self._move)
                self._keyframes, self._key_poses = keyframes, poses
                self._clock, self._shown_position = 0.0, None
            self._loop = loop
            self._shown_grasps = tuple(grasp_ids)
            self._frame(grasp_ids, None)
            self._player.start(self._draw)

    def look(self, view: CameraView) -> None:
        """Given a view (reset, palm, side, top), frame the camera on what is shown from it."""
        with self._control:
            if self._shown_grasps:
                self._frame(self._shown_grasps, view)

    def set_speed(self, speed: float) -> None:
        """Given a speed factor within SPEEDS, play at that speed from the next frame on."""
        if not SPEEDS[0] <= speed <= SPEEDS[1]:
            raise ValueError(f"speed must be within {SPEEDS}, got {speed}")
        with self._lock:
            self._speed = speed

    def pause(self) -> None:
        """Pause playback; on return no frame is being drawn and none will be until resumed."""
        self._player.pause()

    def resume(self) -> None:
        """Resume a paused playback (or one that ended early through stepping back)."""
        with self._control:
            timeline = self._timeline
            if (not self._player.alive and timeline is not None
                    and self._clock < timeline.duration):
                self._player.start(self._draw)
            self._player.resume()

    def step_grasp(self, direction: int = 1) -> None:
        """Pause playback and show the sequence's next grasp (the previous if direction < 0).

        Between two grasps, it shows the one ahead (or behind)."""
        with self._control:
            self.pause()
            with self._lock:
                timeline = self._timeline
                if timeline is None:
                    return
                position = float(timeline.grasp_position(self._clock))
                target = (int(np.floor(position)) + 1 if direction >= 0
                          else int(np.ceil(position)) - 1)
                self._clock = timeline.start_of(target)
                self._show_clock()

    def join(self, timeout: float | None = None) -> bool:
        """Wait up to timeout seconds for playback to end; return whether it has ended."""
        return self._player.join(timeout)

    def stop(self) -> None:
        """Stop playback and wait for the worker thread to end."""
        with self._control:
            self._player.stop()

    def close(self) -> None:
        """Stop playback and remove the hand and the object from the scene."""
        with self._control:
            self.stop()
            with self._lock, self._sending():
                # Removing the root removes every node below it; ViserUrdf.remove() would warn
                # about removing children twice.
                self._object_nodes, self._object_id = [], None
                self._root_frame.remove()

    def _draw(self, advance: bool) -> bool:
        """Show the next frame (the current one if not `advance`); return whether more follow.

        The playback thread calls it under the lock; the clock moves by frame period x speed."""
        timeline = self._timeline
        if timeline is None:
            return False
        if not advance:
            self._show_clock()
            return True
        clock = self._clock + self._frame_period * self._speed
        ended = clock >= timeline.duration
        if ended and self._loop:
            clock = 0.0
        self._clock = min(clock, timeline.duration)
        self._show_clock()
        return self._loop or not ended

    def _show_clock(self) -> None:
        """Show the hand where the timeline is; the caller holds the lock.

        Nothing is sent while a grasp is held."""
        if self._timeline is None:
            return
        position = float(self._timeline.grasp_position(self._clock))
        if position == self._shown_position:
            return
        self._shown_position = position
        joints = blend(self._keyframes, position)
        pose = None
        if self._key_poses:
            low = int(np.floor(position))
            high = min(low + 1, len(self._key_poses) - 1)
            pose = interpolate_pose(self._key_poses[low], self._key_poses[high], position - low)
        self._apply(dict(zip(self.joint_names, map(float, joints), strict=True)), pose)

    def _apply(self, joints: JointConfig, object_pose: Pose | None) -> None:
        """Set the hand's joints and place the object relative to the palm; caller holds lock."""
        with self._sending():
            self.hand.update_cfg(np.array([joints[name] for name in self.joint_names]))
            if object_pose is None:
                return
            palm = self._display.get_transform(PALM_FRAME)
            rotation = palm[:3, :3] @ object_pose.rotation
            self._object_frame.position = palm[:3, :3] @ object_pose.position + palm[:3, 3]
            self._object_frame.wxyz = vtf.SO3.from_matrix(rotation).wxyz

    def _object_pose(self, grasp_id: int, object_id: str) -> Pose:
        """The object's pose in the palm frame in a grasp; callers hold the control lock.

        The kinematics copy is shared with framing."""
        return grasp_object_pose(self._kinematics, grasp_id, object_id)

    def _frame(self, grasp_ids: Sequence[int], view: CameraView | None) -> None:
        """Aim the client's camera at the hand and object in these grasps, from a view's direction.

        With no view (None), from where the camera is now, so an operator's orbit is kept."""
        camera = self._camera
        if camera is None:
            return
        direction = np.asarray(VIEW_DIRECTIONS[view or "reset"], dtype=float)
        if view is None:
            current = np.asarray(camera.position) - np.asarray(camera.look_at)
            if np.linalg.norm(current) > 1e-6:
                direction = current
        aspect = camera.image_width / camera.image_height if camera.image_height else 1.0
        points, radii = held_outline(self._kinematics, self._framed_links, self._framed_samples,
                                     grasp_ids, self._object_id)
        pose = frame_points(points, direction, vertical_fov=camera.fov, aspect=aspect,
                            padding=radii)
        with self._sending():
            camera.up_direction = UP
            camera.position = pose.position  # moves look_at along; set it after
            camera.look_at = pose.look_at
        self.camera_pose = pose
