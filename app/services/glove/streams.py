"""A data-glove stream as it arrives, checked and put into the hand model's joints.

Two forms: CSV with a header `t,<channel>,...` (t in seconds; blank lines and lines starting with
'#' are skipped; UTF-8, a byte-order mark allowed), or JSON frames {"t": s, "q": [values]} with
the channel names in `joints`. A stream has 2 to MAX_FRAMES frames (more is a 413) in strictly
increasing finite time, one finite value per channel in every frame; every channel is a model
joint or named by the lab's glove mapping, no two give one joint, and mapped angles lie within
+-2 pi rad. Any other input is a 422 naming the frame (JSON) or line (CSV) and channel.
"""

from __future__ import annotations

import csv
import hashlib
import io
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.errors import InvalidInput, TooLarge
from app.services.glove.mapping import GloveMapping
from app.viewer.postures import JOINT_NAMES

#: At most this many frames per stream: 13 minutes at 120 Hz, far beyond one demonstration of
#: at most D + 1 = 6 grasps; it bounds memory and time per request.
MAX_FRAMES = 100_000
MAX_CHANNELS = 256
MAX_ANGLE = 2 * math.pi
Location = tuple[str | int, ...]


@dataclass(frozen=True, slots=True)
class RawStream:
    """A stream as given: channel names, times, values, each frame's CSV line and the stream's id.

    Channel names (C,), times (F,) s, values (F, C) in glove units, the CSV line of each frame (F,)
    (None for JSON).
    """

    channels: tuple[str, ...]
    times: NDArray[np.float64]
    values: NDArray[np.float64]
    lines: NDArray[np.int64] | None
    stream_id: str

    def where(self, frame: int, channel: int | None = None, field: str = "q") -> Location:
        """The location of a frame's field (and channel) in the request."""
        if self.lines is not None:
            line: Location = ("body", "line", int(self.lines[frame]))
            if field == "t":
                return (*line, "t")
            return line if channel is None else (*line, self.channels[channel])
        if field == "t":
            return ("body", "frames", frame, "t")
        return ("body", "frames", frame, "q") + (() if channel is None else (channel,))

    def channel_location(self, channel: int) -> Location:
        """Where a channel is named: the CSV header or `joints`."""
        if self.lines is not None:
            return ("body", "line", "header", self.channels[channel])
        return ("body", "joints", channel)


@dataclass(frozen=True, slots=True)
class JointStream:
    """A stream in the hand model's joints.

    Times (F,) s, angles (F, J) rad over `joints` (in the model's order), the channels the
    mapping ignores, and the stream's id.
    """

    times: NDArray[np.float64]
    angles: NDArray[np.float64]
    joints: tuple[str, ...]
    ignored: tuple[str, ...]
    stream_id: str


def stream_id(body: bytes) -> str:
    """The id of a stream: the SHA-256 of the bytes uploaded, so `sha256sum FILE` finds it."""
    return "sha256:" + hashlib.sha256(body).hexdigest()


def _check_channels(channels: Sequence[str], location: Location) -> tuple[str, ...]:
    if not channels:
        raise InvalidInput("no channels: name at least one joint", location)
    if len(channels) > MAX_CHANNELS:
        raise InvalidInput(f"{len(channels)} channels; at most {MAX_CHANNELS}", location)
    return tuple(channels)


def parse_csv(body: bytes) -> RawStream:
    """Given CSV bytes, return the raw stream; InvalidInput naming the line and column."""
    try:
        text = body.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise InvalidInput(f"not UTF-8 text (byte {error.start})", ("body",)) from None
    reader = csv.reader(io.StringIO(text, newline=""))
    header: list[str] | None = None
    rows: list[list[float]] = []
    lines: list[int] = []
    for row in _csv_rows(reader):
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        cells = [cell.strip() for cell in row]
        if header is None:
            if cells[0] != "t":
                raise InvalidInput("the header must be t (seconds) then one name per channel, "
                                   "e.g. t,FFJ3,FFJ2", ("body", "line", reader.line_num))
            header = cells
            _check_channels(header[1:], ("body", "line", reader.line_num))
            continue
        if len(cells) != len(header):
            raise InvalidInput(f"{len(cells)} value(s); the header names {len(header)} "
                               "(t and one per channel)", ("body", "line", reader.line_num))
        if len(rows) == MAX_FRAMES:
            raise TooLarge(f"more than {MAX_FRAMES} frames; split the recording",
                           ("body", "frames"))
        try:
            rows.append([float(cell) for cell in cells])
        except ValueError:
            column = next(k for k, cell in enumerate(cells) if not _is_number(cell))
            raise InvalidInput(f"{cells[column]!r} is not a number",
                               ("body", "line", reader.line_num, header[column])) from None
        lines.append(reader.line_num)
    if header is None:
        raise InvalidInput("empty: no header t,<channel>,... and no frames", ("body",))
    table = np.array(rows, dtype=np.float64).reshape(-1, len(header))
    return _checked(RawStream(channels=tuple(header[1:]), times=table[:, 0],
                              values=table[:, 1:], lines=np.array(lines, dtype=np.int64),
                              stream_id=stream_id(body)))


def _csv_rows(reader: Iterator[list[str]]) -> Iterator[list[str]]:
    """The reader's rows; a line the csv module cannot read is InvalidInput naming it."""
    while True:
        try:
            yield next(reader)
        except StopIteration:
            return
        except csv.Error as error:
            raise InvalidInput(f"not CSV: {error}",
                               ("body", "line", getattr(reader, "line_num", 0))) from None


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def from_frames(
    channels: Sequence[str], frames: Sequence[tuple[float, Sequence[float]]], body: bytes
) -> RawStream:
    """The raw stream from JSON's channel names and (t, q) frames; InvalidInput naming the frame."""
    channels = _check_channels(channels, ("body", "joints"))
    if len(frames) > MAX_FRAMES:
        raise TooLarge(f"{len(frames)} frames; at most {MAX_FRAMES} (13 minutes at 120 Hz): "
                       "split the recording", ("body", "frames"))
    for k, (_, q) in enumerate(frames):
        if len(q) != len(channels):
            raise InvalidInput(f"{len(q)} values; expected {len(channels)}, one per name in "
                               "joints", ("body", "frames", k, "q"))
    times = np.array([t for t, _ in frames], dtype=np.float64)
    values = np.array([q for _, q in frames], dtype=np.float64).reshape(-1, len(channels))
    return _checked(RawStream(channels=channels, times=times, values=values, lines=None,
                              stream_id=stream_id(body)))


def _checked(raw: RawStream) -> RawStream:
    """The stream if it has 2+ frames in strictly increasing finite time and finite values."""
    if len(raw.times) < 2:
        raise InvalidInput(f"{len(raw.times)} frame(s); a stream needs at least 2",
                           ("body", "frames") if raw.lines is None else ("body",))
    bad_time = np.flatnonzero(~np.isfinite(raw.times))
    if len(bad_time):
        k = int(bad_time[0])
        raise InvalidInput(f"time {raw.times[k]} is not a finite number of seconds",
                           raw.where(k, field="t"))
    backwards = np.flatnonzero(np.diff(raw.times) <= 0)
    if len(backwards):
        k = int(backwards[0]) + 1
        raise InvalidInput(f"t = {raw.times[k]:g} s is not after the previous frame's "
                           f"{raw.times[k - 1]:g} s: frames must come in strictly increasing "
                           "time", raw.where(k, field="t"))
    bad_value = np.argwhere(~np.isfinite(raw.values))
    if len(bad_value):
        k, c = (int(x) for x in bad_value[0])
        raise InvalidInput(f"{raw.values[k, c]} is not a finite angle; a frame with a sample "
                           "missing must be left out", raw.where(k, c))
    return raw


def to_joints(raw: RawStream, mapping: GloveMapping) -> JointStream:
    """Given a checked raw stream, return it in the model's joints through the mapping."""
    columns: dict[str, int] = {}
    ignored: list[str] = []
    scales, offsets = np.ones(len(raw.channels)), np.zeros(len(raw.channels))
    for c, name in enumerate(raw.channels):
        try:
            channel = mapping.channel(name)
        except KeyError:
            raise InvalidInput(
                f"unknown channel {name!r}; allowed: the hand model's joints (GET /api/v1/hand)"
                f" or a channel of the glove mapping ({mapping.source})",
                raw.channel_location(c)) from None
        if channel is None:
            ignored.append(name)
            continue
        if channel.joint in columns:
            raise InvalidInput(f"{raw.channels[columns[channel.joint]]!r} and {name!r} both give "
                               f"{channel.joint}", raw.channel_location(c))
        columns[channel.joint] = c
        scales[c], offsets[c] = channel.scale, channel.offset
    joints = tuple(j for j in JOINT_NAMES if j in columns)
    order = [columns[j] for j in joints]
    angles = (raw.values[:, order] * scales[order] + offsets[order]) * mapping.to_radians
    beyond = np.argwhere(np.abs(angles) > MAX_ANGLE)
    if len(beyond):
        k, j = (int(x) for x in beyond[0])
        raise InvalidInput(
            f"{angles[k, j]:.4g} rad for {joints[j]} is beyond +-2 pi; are the values in "
            f"degrees? the glove mapping says {mapping.units} ({mapping.source})",
            raw.where(k, order[j]))
    return JointStream(times=raw.times, angles=angles, joints=joints, ignored=tuple(ignored),
                       stream_id=raw.stream_id)
