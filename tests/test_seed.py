"""The reviewed seed data: Feix grasps with their attributes, the nine objects and their parts,
the derived transition table, the overrides, and the seed graph the model uses."""

from __future__ import annotations

import csv
import shutil
import tomllib
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from app.cli import app as cli
from app.model.graph import GraspGroups, find_grasp_groups, transition_adjacency
from app.model.taxonomy import (
    CLASS_OF_CODE,
    PAPER_CLASS_PROBABILITIES,
    TransitionClass,
    feasibility_matrix,
)
from app.model.transition_rules import (
    INTERMEDIATE_GRASP,
    every_order_passes,
    hand_changes,
    waypoints,
)
from app.seed import (
    CLASSES_FILE,
    GRASPS_FILE,
    OBJECTS_FILE,
    OVERRIDES_FILE,
    SEED_DIR,
    SeedData,
    SeedDataError,
    derive,
    load_seed,
    main,
    transition_table,
)

PAPER_OBJECTS = ("key", "mug_handle", "mug_body", "pen", "phone", "ball", "ladle", "book", "bottle")
N_GRASPS = 33
EASY, COMPLEX = TransitionClass.EASY, TransitionClass.COMPLEX
IMPOSSIBLE = TransitionClass.IMPOSSIBLE


@pytest.fixture(scope="module")
def seed() -> SeedData:
    """The repository's seed data."""
    return load_seed()


@pytest.fixture
def seed_copy(tmp_path: Path) -> Path:
    """A writable copy of the seed directory."""
    copy = tmp_path / "seed_data"
    shutil.copytree(SEED_DIR, copy)
    return copy


def object_class(seed: SeedData, object_id: str, source: int, target: int) -> tuple[
        TransitionClass, str]:
    """The class of source -> target for one object and the rule that decided it."""
    tables = seed.object_classes
    m = PAPER_OBJECTS.index(object_id)
    cell = (m, source - 1, target - 1)
    return CLASS_OF_CODE[int(tables.codes[cell])], tables.rule_names[tables.rule[cell]]


def feasible_ids(seed: SeedData, object_id: str) -> set[int]:
    """The grasps possible on an object."""
    grasp_object = seed.objects[PAPER_OBJECTS.index(object_id)]
    return set(range(1, N_GRASPS + 1)) - grasp_object.infeasible_grasps


def test_the_seed_directory_is_found_beside_the_package() -> None:
    assert (SEED_DIR / GRASPS_FILE).is_file()
    assert SEED_DIR == Path(__file__).resolve().parent.parent / "seed_data"


def test_33_feix_grasps_numbered_in_order(seed: SeedData) -> None:
    assert [g.id for g in seed.grasps] == list(range(1, N_GRASPS + 1))
    assert Counter(g.category for g in seed.grasps) == {
        "power": 15, "intermediate": 6, "precision": 12
    }
    names = {g.id: g.name for g in seed.grasps}
    assert (names[1], names[14], names[16], names[20], names[33]) == (
        "Large Diameter", "Tripod", "Lateral", "Writing Tripod", "Inferior Pincer"
    )


def test_the_grasps_group_into_the_taxonomys_17_general_grasps(seed: SeedData) -> None:
    general = {(g.category, g.opposition, g.thumb, g.virtual_fingers.split()[0])
               for g in seed.grasps}
    assert len(general) == 17


def test_object_shape_and_aperture_tell_apart_the_grasps_of_one_general_grasp(
    seed: SeedData,
) -> None:
    seen: dict[tuple[object, ...], list[int]] = {}
    for g in seed.grasps:
        key = (g.category, g.opposition, g.thumb, g.fingers, g.object_shape, g.aperture,
               g.palm_contact, g.finger_posture, g.thumb_contact)
        seen.setdefault(key, []).append(g.id)
    assert [ids for ids in seen.values() if len(ids) > 1] == [[29, 32]]  # stated in grasps.csv
    wraps = [g for g in seed.grasps if g.id in (1, 2, 3, 10, 11)]
    assert len({(g.object_shape, g.aperture) for g in wraps}) == 5


def test_the_three_wraps_split_the_diameters(seed: SeedData) -> None:
    small, medium, large = (seed.grasps[i].aperture_mm for i in (1, 2, 0))
    assert small[1] == medium[0] and medium[1] == large[0]


def test_only_the_fixed_hook_holds_in_palm_opposition_without_the_palm(seed: SeedData) -> None:
    assert [g.id for g in seed.grasps if g.opposition == "palm" and not g.palm_contact] == [15]


def test_only_the_hook_and_the_adduction_grip_hold_without_the_thumb(seed: SeedData) -> None:
    assert [g.id for g in seed.grasps if not g.thumb_contact] == [15, 23]


def test_the_fingers_lie_flat_in_the_extension_grasps_and_palmar(seed: SeedData) -> None:
    assert [g.id for g in seed.grasps if g.finger_posture == "extended"] == [18, 22, 30]


def test_the_nine_objects_of_the_paper_with_parts(seed: SeedData) -> None:
    assert tuple(o.id for o in seed.objects) == PAPER_OBJECTS
    assert all(o.name and o.rationale and o.parts for o in seed.objects)
    for o in seed.objects:  # a grasp is possible iff it holds a part, and holds only one
        held = [g for p in o.parts for g in p.grasps]
        assert set(held) == set(range(1, N_GRASPS + 1)) - o.infeasible_grasps
        assert len(held) == len(set(held))
    parts = {o.id: {p.name: set(p.adjacent) for p in o.parts} for o in seed.objects}
    assert parts["bottle"] == {"body": {"neck and cap"}, "neck and cap": {"body"}}
    assert parts["mug_body"] == {"body": {"rim"}, "rim": {"body", "top"}, "top": {"rim"}}


def test_every_object_keeps_choices_and_rules_something_out(seed: SeedData) -> None:
    feasible = feasibility_matrix(seed.objects, N_GRASPS)
    assert feasible.shape == (len(PAPER_OBJECTS), N_GRASPS)
    assert (feasible.sum(axis=1) >= 6).all()
    assert (~feasible).any(axis=1).all()


def test_every_listed_grasp_opens_to_its_parts_extent(seed: SeedData) -> None:
    """A part's grasps close on one of its extents (objects.toml's grasped_mm): no tip pinch of
    a tennis ball, no tripod on a 400 g book's 25 mm edge without the list saying so."""
    for o in seed.objects:
        for part in o.parts:
            assert part.grasped_mm, (o.id, part.name)
            for g in part.grasps:
                low, high = seed.grasps[g - 1].aperture_mm
                assert any(low <= extent <= high for extent in part.grasped_mm), (
                    o.id, part.name, g, part.grasped_mm, (low, high))


def test_one_wrap_size_per_part(seed: SeedData) -> None:
    for o in seed.objects:
        for part in o.parts:
            assert len(part.grasps & {1, 2, 3}) <= 1, (o.id, part.name)


def test_the_extents_are_the_sizes_the_3d_view_draws(seed: SeedData) -> None:
    hand = {o["id"]: o for o in tomllib.loads(
        (SEED_DIR / "hand" / "objects.toml").read_text())["object"]}
    first = {o.id: o.parts[0].grasped_mm[0] for o in seed.objects}
    ball = hand["ball"]["part"][0]
    assert first["ball"] == round(2000 * ball["radius"]) == 66
    assert first["pen"] == round(2000 * hand["pen"]["part"][0]["radius"]) == 9
    assert first["book"] == round(1000 * hand["book"]["part"][0]["size"][0]) == 25
    assert first["key"] == round(1000 * hand["key"]["part"][0]["size"][0]) == 3
    rationale = seed.objects[PAPER_OBJECTS.index("ball")].rationale
    assert "66 mm" in rationale and "tennis ball" in rationale


def test_object_lists_follow_the_stated_rules(seed: SeedData) -> None:
    objects = {o.id: o.infeasible_grasps for o in seed.objects}
    wraps, side_grips, spheres = {1, 2, 3, 10, 11}, {16, 20, 21, 23, 25, 29, 32}, {11, 13, 28}
    assert wraps <= objects["key"]
    assert side_grips <= objects["ball"] and side_grips <= objects["bottle"]
    assert side_grips <= objects["book"]
    assert not spheres & objects["ball"]
    assert all(spheres <= infeasible for oid, infeasible in objects.items() if oid != "ball")
    assert 16 not in objects["key"] and 20 not in objects["pen"]
    # Tip pinches only for light, small things: the key and the pen.
    assert [o for o, infeasible in objects.items() if 24 not in infeasible] == ["key", "pen"]


def test_no_prismatic_grasp_and_no_tip_pinch_on_the_ball(seed: SeedData) -> None:
    assert feasible_ids(seed, "ball") == {9, 11, 13, 14, 26, 27, 28}


def test_every_ordered_pair_is_classified(seed: SeedData) -> None:
    pairs = {(i, j) for i in range(1, N_GRASPS + 1) for j in range(1, N_GRASPS + 1) if i != j}
    assert set(seed.derived) == pairs
    assert set(seed.classes) == pairs


def test_the_stored_table_equals_what_the_rules_derive(seed: SeedData) -> None:
    stored = (SEED_DIR / CLASSES_FILE).read_text(encoding="utf-8")
    assert stored == transition_table(seed.grasps, seed.objects), "run: inhand db derive-seed"


def test_the_stored_table_lists_every_pair_once_with_its_changes(seed: SeedData) -> None:
    lines = [line for line in (SEED_DIR / CLASSES_FILE).read_text().splitlines()
             if not line.startswith("#")]
    rows = list(csv.reader(lines))[1:]
    assert len(rows) == N_GRASPS * (N_GRASPS - 1)
    fields = {tuple(row[:2]): row for row in rows}
    rule = seed.derived[13, 24]
    assert fields["13", "24"] == ["13", "24", rule.transition_class.value, "finger gaiting+pinch",
                                  "the middle, ring and little fingers lift; the contact moves "
                                  "to the fingertips", rule.rule, ""]


def test_an_intermediate_is_a_stop_on_every_order_held_where_the_pair_is(seed: SeedData) -> None:
    for (i, j), rule in seed.derived.items():
        if rule.rule != INTERMEDIATE_GRASP:
            assert rule.intermediates == ()
            continue
        assert len(rule.movements) >= 2
        on_way = waypoints(seed.grasps[i - 1], seed.grasps[j - 1], seed.grasps)
        assert set(rule.intermediates) <= set(on_way)
        assert every_order_passes(frozenset(hand_changes(seed.grasps[i - 1], seed.grasps[j - 1])),
                                  {on_way[k] for k in rule.intermediates})
        for o in seed.objects:
            for part in o.parts:
                if {i, j} <= part.grasps:
                    assert set(rule.intermediates) <= part.grasps


def test_no_override_is_needed(seed: SeedData) -> None:
    assert seed.overrides == ()


def test_an_added_override_wins(seed_copy: Path) -> None:
    with (seed_copy / OVERRIDES_FILE).open("a") as overrides:
        overrides.write("2,1,impossible,test\n")
    seed = load_seed(seed_copy)
    assert seed.derived[2, 1].transition_class is EASY
    assert seed.classes[2, 1] is IMPOSSIBLE
    assert object_class(seed, "pen", 2, 1)[0] is IMPOSSIBLE  # 1 is impossible on the pen
    assert object_class(seed, "mug_body", 1, 4)[0] is EASY


def test_every_ball_grasp_has_a_choice_of_next_grasps(seed: SeedData) -> None:
    ball = PAPER_OBJECTS.index("ball")
    p = seed.object_classes.probabilities(PAPER_CLASS_PROBABILITIES)[ball]
    feasible = feasibility_matrix(seed.objects, N_GRASPS)[ball]
    assert ((p[feasible] > 0).sum(axis=1) >= 2).all()


def test_every_object_cell_on_one_part_is_the_object_independent_class(seed: SeedData) -> None:
    """The object acts in a binary way (III-A.1): where both grasps hold one part, its class is
    the object-independent one; only the part rules decide the others."""
    tables = seed.object_classes
    for m, o in enumerate(seed.objects):
        for part in o.parts:
            for i in part.grasps:
                for j in part.grasps - {i}:
                    assert tables.codes[m, i - 1, j - 1] == tables.general[i - 1, j - 1]


def test_the_object_independent_graph_is_connected(seed: SeedData) -> None:
    possible = np.zeros((N_GRASPS, N_GRASPS))
    for (i, j), cls in seed.classes.items():
        possible[i - 1, j - 1] = cls is not IMPOSSIBLE
    adjacency = transition_adjacency(possible)
    reach = np.eye(N_GRASPS, dtype=bool)
    for _ in range(N_GRASPS):
        reach = reach | (reach.astype(int) @ adjacency.astype(int) > 0)
    assert reach.all()
    # seed_data/README.md reports the groups the finder gives beside the paper's (Fig. 6).
    assert find_grasp_groups(adjacency) == GraspGroups((), (tuple(range(1, N_GRASPS + 1)),))


def test_derive_rewrites_the_table(seed_copy: Path, capsys: pytest.CaptureFixture[str]) -> None:
    table = seed_copy / CLASSES_FILE
    table.write_text("stale\n")
    main(["derive", "--dir", str(seed_copy)])
    assert table.read_text() == (SEED_DIR / CLASSES_FILE).read_text()
    assert str(table) in capsys.readouterr().out
    table.unlink()
    assert derive(seed_copy) == table
    assert table.read_text() == (SEED_DIR / CLASSES_FILE).read_text()


def test_inhand_seed_derive_is_the_same_command(seed_copy: Path) -> None:
    table = seed_copy / CLASSES_FILE
    table.write_text("stale\n")
    result = CliRunner().invoke(cli, ["db", "derive-seed", "--dir", str(seed_copy)])
    assert result.exit_code == 0, result.output
    assert table.read_text() == (SEED_DIR / CLASSES_FILE).read_text()
    assert f"wrote {table}" in result.output
    (seed_copy / GRASPS_FILE).write_text("id,name\n")
    broken = CliRunner().invoke(cli, ["db", "derive-seed", "--dir", str(seed_copy)])
    assert broken.exit_code == 2 and f"{GRASPS_FILE}:1: header" in broken.output


def _replace(path: Path, old: str, new: str) -> None:
    """Replace the one occurrence of old in a file."""
    text = path.read_text()
    assert text.count(old) == 1
    path.write_text(text.replace(old, new))


def _line_of(path: Path, text: str) -> int:
    """The 1-based line number of the first line containing text."""
    return next(n for n, line in enumerate(path.read_text().splitlines(), 1) if text in line)


TRIPOD = "14,Tripod,precision,pad,abducted,2-3,sphere,2-70,no,pads,yes"


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (TRIPOD, TRIPOD.replace("precision", "fine"), "category 'fine'"),
        (TRIPOD, TRIPOD + ",x", "12 fields"),
        (TRIPOD, TRIPOD.replace("14,", "15,"), "expected 14"),
        (TRIPOD, TRIPOD.replace("2-3", "1-3"), "VF2 .1-3."),
        (TRIPOD, TRIPOD.replace("sphere", "cube"), "object_shape 'cube'"),
        (TRIPOD, TRIPOD.replace("2-70", "huge"), "aperture 'huge'"),
        (TRIPOD, TRIPOD.replace(",no,", ",maybe,"), "palm_contact 'maybe'"),
        (TRIPOD, TRIPOD.replace(",no,", ",yes,"), "palm_contact needs palm opposition"),
        (TRIPOD, TRIPOD.replace(",pads,", ",bent,"), "finger_posture 'bent'"),
        (TRIPOD, TRIPOD.replace(",yes", ",sometimes"), "thumb_contact 'sometimes'"),
    ],
)
def test_a_bad_grasp_line_is_named(seed_copy: Path, old: str, new: str, message: str) -> None:
    path = seed_copy / GRASPS_FILE
    line = _line_of(path, old)
    _replace(path, old, new)
    with pytest.raises(SeedDataError, match=message) as error:
        load_seed(seed_copy)
    assert f"{GRASPS_FILE}:{line}:" in str(error.value)


def test_a_bad_grasp_header_is_named(seed_copy: Path) -> None:
    path = seed_copy / GRASPS_FILE
    _replace(path, "id,name,category", "id,title,category")
    with pytest.raises(SeedDataError, match=rf"{GRASPS_FILE}:\d+: header"):
        load_seed(seed_copy)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('shape = "rounded"\nsize = "small"', 'shape = "round"\nsize = "small"', "shape"),
        ('grasps = [9, 11, 13', 'grasps = [9, 34, 13', r"\[34\], not in 1\.\.33"),
        ('id = "bottle"', 'id = "ball"', "appears twice"),
        ('name = "Ball"', 'name = "Ball"\ncolour = "yellow"', "colour: Extra inputs"),
        ('grasps = [9, 11, 13', 'grasps = [9, 9, 13', "lists a grasp twice"),
        ('name = "neck and cap"', 'name = "body"', "names a part twice"),
        ('grasps = [9, 11, 13', 'grasps = ["9", 11, 13', r"parts\.0\.grasps\.0"),
        ('grasps = [3, 4]', 'grasps = [3, 4, 9]', r"grasps \[9\] hold two parts"),
        ('adjacent = ["body"]', 'adjacent = ["body", "lid"]', "adjacent to 'lid'"),
        ('  adjacent = ["neck and cap"]\n', '  adjacent = []\n',
         "but not 'body' to 'neck and cap'"),
        ('grasped_mm = [66]\n  grasps = [9', 'grasped_mm = [-66]\n  grasps = [9',
         "extents must be positive"),
    ],
)
def test_a_bad_object_is_named_with_its_line(
    seed_copy: Path, old: str, new: str, message: str
) -> None:
    path = seed_copy / OBJECTS_FILE
    _replace(path, old, new)
    with pytest.raises(SeedDataError, match=message) as error:
        load_seed(seed_copy)
    assert f"{OBJECTS_FILE}:" in str(error.value) and "object #" in str(error.value)


def test_an_object_without_parts_is_refused(seed_copy: Path) -> None:
    path = seed_copy / OBJECTS_FILE
    text = path.read_text()
    start = text.index('  [[objects.parts]]\n  name = "ball"')
    end = text.index("[[objects]]", start)
    path.write_text(text[:start] + text[end:])
    with pytest.raises(SeedDataError, match=rf"{OBJECTS_FILE}:\d+: object #6: parts"):
        load_seed(seed_copy)


def test_invalid_toml_is_named(seed_copy: Path) -> None:
    _replace(seed_copy / OBJECTS_FILE, 'id = "pen"', 'id = "pen')
    with pytest.raises(SeedDataError, match=OBJECTS_FILE):
        load_seed(seed_copy)


@pytest.mark.parametrize(
    ("row", "message"),
    [
        ("1,2,hard,too hard", "class 'hard'"),
        ("3,3,easy,a hold", "distinct"),
        ("1,34,easy,no such grasp", "distinct"),
        ("1,x,easy,not a number", "to 'x'"),
        ("1,2,easy,", "reason"),
        ("8,23,easy,first\n8,23,easy,again", "already overridden"),
    ],
)
def test_a_bad_override_is_named(seed_copy: Path, row: str, message: str) -> None:
    path = seed_copy / OVERRIDES_FILE
    with path.open("a") as overrides:
        overrides.write(row + "\n")
    line = len(path.read_text().splitlines())
    with pytest.raises(SeedDataError, match=message) as error:
        load_seed(seed_copy)
    assert f"{OVERRIDES_FILE}:{line}:" in str(error.value)


def test_a_quoted_reason_may_span_lines_and_later_lines_keep_their_numbers(
    seed_copy: Path,
) -> None:
    path = seed_copy / OVERRIDES_FILE
    with path.open("a") as overrides:
        overrides.write('2,1,complex,"first line,\nsecond line"\n1,2,hard,bad\n')
    line = len(path.read_text().splitlines())
    with pytest.raises(SeedDataError, match=rf"{OVERRIDES_FILE}:{line}: class 'hard'"):
        load_seed(seed_copy)
    _replace(path, "1,2,hard,bad\n", "")
    reasons = {(o.source, o.target): o.reason for o in load_seed(seed_copy).overrides}
    assert reasons[2, 1] == "first line,\nsecond line"
