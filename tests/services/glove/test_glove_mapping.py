"""The lab's glove mapping file: what it accepts, and every mistake named with its key."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from app.services.glove.mapping import Channel, MappingError, load_mapping, parse_mapping


def test_a_mapping_names_channels_scales_them_and_ignores_some() -> None:
    mapping = parse_mapping('units = "degrees"\nignore = ["arch"]\n[channels]\n'
                            'index_mcp = "FFJ3"\n'
                            'thumb = { joint = "THJ5", scale = -1.0, offset = 4.5 }\n', "lab.toml")
    assert mapping.channel("index_mcp") == Channel("FFJ3")
    assert mapping.channel("thumb") == Channel("THJ5", scale=-1.0, offset=4.5)
    assert mapping.channel("arch") is None
    assert mapping.channel("MFJ2") == Channel("MFJ2")  # the model's own names always work
    assert mapping.to_radians == pytest.approx(math.pi / 180)
    with pytest.raises(KeyError):
        mapping.channel("pinky_spread")


def test_without_a_file_streams_name_the_models_joints_in_radians() -> None:
    mapping = load_mapping(None)
    assert mapping.channel("FFJ3") == Channel("FFJ3") and mapping.to_radians == 1.0
    with pytest.raises(KeyError):
        mapping.channel("index_mcp")


@pytest.mark.parametrize(("text", "says"), [
    ('[channels]\nindex = "FFJ9"\n', "channels.index.joint 'FFJ9' is not a joint"),
    ('[channels]\na = "FFJ3"\nb = "FFJ3"\n', "'a' and 'b' both give FFJ3"),
    ('units = "gradians"\n', "units 'gradians'"),
    ('[channels]\na = { joint = "FFJ3", scale = 0 }\n', "channels.a.scale must not be 0"),
    ('[channels]\na = { joint = "FFJ3", scale = "2" }\n', "channels.a.scale must be a finite"),
    ('[channels]\na = { joint = "FFJ3", gain = 2 }\n', "unknown keys ['gain']"),
    ('[channels]\na = 3\n', "channels.a must be a joint name"),
    ('ignore = "arch"\n', "ignore must be a list"),
    ('ignore = ["a"]\n[channels]\na = "FFJ3"\n', "both mapped and ignored"),
    ('colour = "red"\n', "unknown keys ['colour']"),
    ('units = \n', "not TOML"),
])
def test_a_mistake_in_the_file_is_named(text: str, says: str) -> None:
    with pytest.raises(MappingError) as error:
        parse_mapping(text, "lab.toml")
    assert says in str(error.value)


def test_a_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(MappingError, match="glove mapping .*nowhere.toml"):
        load_mapping(tmp_path / "nowhere.toml")


def test_the_example_in_docs_maps_a_22_sensor_glove() -> None:
    example = Path(__file__).resolve().parents[3] / "docs" / "glove-mapping.example.toml"
    mapping = load_mapping(example)
    assert len(mapping.channels) == 22 and mapping.units == "degrees"
    assert {c.joint for c in mapping.channels.values()} >= {"THJ5", "FFJ3", "LFJ5", "WRJ1"}
