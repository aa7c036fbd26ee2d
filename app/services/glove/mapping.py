"""A lab's glove mapping: how the channels of its data glove become the hand model's joints.

The file is TOML, named by INHAND_GLOVE_MAPPING (the server) or `--mapping` (the CLI); without
one, streams must name the model's joints (GET /api/v1/hand) and give radians. Format:

    units = "degrees"                  # the glove's values: "radians" (default) or "degrees"
    ignore = ["wrist_pitch", "arch"]   # channels with no model joint: accepted, not used

    [channels]                         # glove channel = model joint, or a table:
    index_mcp = "FFJ3"
    thumb_rotation = { joint = "THJ5", scale = -1.0, offset = 10.0 }

A channel's model angle is scale * value + offset, in the glove's units, then converted to
radians. The model's own joint names are always accepted as themselves.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from app.viewer.postures import JOINT_NAMES

UNITS = {"radians": 1.0, "degrees": math.pi / 180.0}


class MappingError(ValueError):
    """A mapping file that cannot be used, with the key at fault in its message."""


@dataclass(frozen=True, slots=True)
class Channel:
    """Where one glove channel goes: a model joint, with a scale and offset in glove units."""

    joint: str
    scale: float = 1.0
    offset: float = 0.0


@dataclass(frozen=True, slots=True)
class GloveMapping:
    """Glove channels by name, the channels to ignore, the glove's units and the file's name."""

    channels: Mapping[str, Channel] = field(default_factory=dict)
    ignored: frozenset[str] = frozenset()
    units: str = "radians"
    source: str = "no mapping file (INHAND_GLOVE_MAPPING): the model's joint names, in radians"

    def channel(self, name: str) -> Channel | None:
        """The channel a column name gives (None if ignored); KeyError if it is unknown."""
        if name in self.channels:
            return self.channels[name]
        if name in self.ignored:
            return None
        if name in JOINT_NAMES:
            return Channel(joint=name)
        raise KeyError(name)

    @property
    def to_radians(self) -> float:
        """The factor from the glove's units to radians."""
        return UNITS[self.units]


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise MappingError(f"{where} must be a finite number, not {value!r}")
    return float(value)


def _channel(name: str, entry: Any) -> Channel:
    """Given one [channels] entry (a joint name or a table), return its Channel."""
    if isinstance(entry, str):
        entry = {"joint": entry}
    if not isinstance(entry, dict):
        raise MappingError(f"channels.{name} must be a joint name or a table with 'joint'")
    unknown = set(entry) - {"joint", "scale", "offset"}
    if unknown:
        raise MappingError(f"channels.{name}: unknown keys {sorted(unknown)}; allowed: "
                           "joint, scale, offset")
    joint = entry.get("joint")
    if joint not in JOINT_NAMES:
        raise MappingError(f"channels.{name}.joint {joint!r} is not a joint of the hand model; "
                           f"allowed: {', '.join(JOINT_NAMES)}")
    scale = _number(entry.get("scale", 1.0), f"channels.{name}.scale")
    if scale == 0:
        raise MappingError(f"channels.{name}.scale must not be 0")
    return Channel(joint=joint, scale=scale,
                   offset=_number(entry.get("offset", 0.0), f"channels.{name}.offset"))


def parse_mapping(text: str, source: str) -> GloveMapping:
    """Given a mapping file's text and its name, return the mapping; MappingError if unusable."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise MappingError(f"{source}: not TOML ({error})") from None
    unknown = set(data) - {"units", "ignore", "channels"}
    if unknown:
        raise MappingError(f"{source}: unknown keys {sorted(unknown)}; allowed: units, ignore, "
                           "channels")
    units = data.get("units", "radians")
    if units not in UNITS:
        raise MappingError(f"{source}: units {units!r}; allowed: {', '.join(UNITS)}")
    ignored = data.get("ignore", [])
    if not isinstance(ignored, list) or not all(isinstance(n, str) for n in ignored):
        raise MappingError(f"{source}: ignore must be a list of channel names")
    entries = data.get("channels", {})
    if not isinstance(entries, dict):
        raise MappingError(f"{source}: [channels] must be a table")
    channels = {name: _channel(name, entry) for name, entry in entries.items()}
    targets: dict[str, str] = {}
    for name, channel in channels.items():
        if channel.joint in targets:
            raise MappingError(f"{source}: channels {targets[channel.joint]!r} and {name!r} both "
                               f"give {channel.joint}")
        targets[channel.joint] = name
    both = set(channels) & set(ignored)
    if both:
        raise MappingError(f"{source}: {sorted(both)} both mapped and ignored")
    return GloveMapping(channels=channels, ignored=frozenset(ignored), units=units,
                        source=source)


def load_mapping(path: Path | None) -> GloveMapping:
    """The mapping in the file at `path`, or the model's own names without one."""
    if path is None:
        return GloveMapping()
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise MappingError(f"glove mapping {path}: {error.strerror or error}") from None
    return parse_mapping(text, str(path))
