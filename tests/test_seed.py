"""The reviewed seed data: Feix grasps with their attributes, the nine objects and their parts,
the derived transition table, the overrides, and the seed graph the model uses."""

from __future__ import annotations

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
    INTERMEDIATE_GRASP,
    NO_SHARED_PART,
    PAPER_CLASS_PROBABILITIES,
    TransitionClass,
    feasibility_matrix,
    lies_between,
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
               g.palm_contact)
        seen.setdefault(key, []).append(g.id)
    assert [ids for ids in seen.values() if len(ids) > 1] == [[29, 32]]  # stated in grasps.csv
    wraps = [g for g in seed.grasps if g.id in (1, 2, 3, 10, 11)]
    assert len({(g.object_shape, g.aperture) for g in wraps}) == 5


def test_only_the_fixed_hook_holds_in_palm_opposition_without_the_palm(seed: SeedData) -> None:
    assert [g.id for g in seed.grasps if g.opposition == "palm" and not g.palm_contact] == [15]


def test_the_nine_objects_of_the_paper_with_parts(seed: SeedData) -> None:
    assert tuple(o.id for o in seed.objects) == PAPER_OBJECTS
    assert all(o.name and o.rationale and o.parts for o in seed.objects)
    for o in seed.objects:  # a grasp is possible iff it holds a part
        held = set().union(*(p.grasps for p in o.parts))
        assert held == set(range(1, N_GRASPS + 1)) - o.infeasible_grasps
    parts = {o.id: {p.name for p in o.parts} for o in seed.objects}
    assert parts["bottle"] == {"body", "neck", "cap"} and parts["mug_body"] == {"body", "rim"}


def test_every_object_keeps_choices_and_rules_something_out(seed: SeedData) -> None:
    feasible = feasibility_matrix(seed.objects, N_GRASPS)
    assert feasible.shape == (len(PAPER_OBJECTS), N_GRASPS)
    assert (feasible.sum(axis=1) >= 9).all()
    assert (~feasible).any(axis=1).all()


def test_object_lists_follow_the_stated_rules(seed: SeedData) -> None:
    objects = {o.id: o.infeasible_grasps for o in seed.objects}
    wraps, side_grips, spheres = {1, 2, 3, 10, 11}, {16, 20, 21, 23, 25, 29, 32}, {11, 13, 28}
    assert wraps <= objects["key"]
    assert side_grips <= objects["ball"] and side_grips <= objects["bottle"]
    assert not spheres & objects["ball"]
    assert all(spheres <= infeasible for oid, infeasible in objects.items() if oid != "ball")
    assert 16 not in objects["key"] and 20 not in objects["pen"]


def test_no_prismatic_grasp_on_the_ball(seed: SeedData) -> None:
    assert not {6, 7, 8} & feasible_ids(seed, "ball")
    assert {11, 13, 14, 26, 27, 28} <= feasible_ids(seed, "ball")


def test_the_ball_is_the_66_mm_ball_the_3d_view_draws(seed: SeedData) -> None:
    hand = tomllib.loads((SEED_DIR / "hand" / "objects.toml").read_text())
    ball = next(o for o in hand["object"] if o["id"] == "ball")
    diameter_mm = round(2000 * ball["part"][0]["radius"])
    assert diameter_mm == 66
    rationale = seed.objects[PAPER_OBJECTS.index("ball")].rationale
    assert f"{diameter_mm} mm" in rationale and "tennis ball" in rationale


def test_thumb_index_pinches_and_rim_pinches_go_together(seed: SeedData) -> None:
    for grasp_object in seed.objects:
        for part in grasp_object.parts:
            pinches = part.grasps & {9, 24, 33}
            assert pinches in (set(), {9, 24, 33}), (grasp_object.id, part.name)
            assert 7 not in part.grasps or 8 in part.grasps, (grasp_object.id, part.name)


def test_every_ordered_pair_is_classified(seed: SeedData) -> None:
    pairs = {(i, j) for i in range(1, N_GRASPS + 1) for j in range(1, N_GRASPS + 1) if i != j}
    assert set(seed.derived) == pairs
    assert set(seed.classes) == pairs


def test_the_stored_table_equals_what_the_rules_derive(seed: SeedData) -> None:
    stored = (SEED_DIR / CLASSES_FILE).read_text(encoding="utf-8")
    assert stored == transition_table(seed.grasps), "run: inhand seed derive"


def test_the_stored_table_lists_every_pair_once_with_its_intermediates(seed: SeedData) -> None:
    rows = [line for line in (SEED_DIR / CLASSES_FILE).read_text().splitlines()
            if not line.startswith("#")][1:]
    assert len(rows) == N_GRASPS * (N_GRASPS - 1)
    first = rows[0].split(",")
    assert first[:3] == ["1", "2", seed.derived[1, 2].transition_class.value]
    assert first[5] == " ".join(str(g) for g in seed.derived[1, 2].intermediates) == "3"


def test_intermediates_are_the_grasps_between(seed: SeedData) -> None:
    between = lies_between(seed.grasps)
    for (i, j), rule in seed.derived.items():
        listed = tuple(int(k) + 1 for k in np.flatnonzero(between[i - 1, j - 1]))
        assert rule.intermediates == listed


def test_overrides_win_and_each_changes_the_derived_class(seed: SeedData) -> None:
    assert seed.overrides
    for override in seed.overrides:
        pair = (override.source, override.target)
        assert seed.classes[pair] is override.transition_class
        assert seed.derived[pair].transition_class is not override.transition_class


def test_an_added_override_wins(seed_copy: Path) -> None:
    with (seed_copy / OVERRIDES_FILE).open("a") as overrides:
        overrides.write("2,1,impossible,test\n")
    seed = load_seed(seed_copy)
    assert seed.derived[2, 1].transition_class is EASY
    assert seed.classes[2, 1] is IMPOSSIBLE
    assert object_class(seed, "bottle", 2, 1)[1] == NO_SHARED_PART  # the part rule still wins


def test_reviewed_transitions(seed: SeedData) -> None:
    # The ball rolls from the palm onto the flexed fingers: two movements, not impossible.
    assert object_class(seed, "ball", 11, 26) == (COMPLEX, "palm_to_finger_translation")
    assert object_class(seed, "ball", 26, 11) == (COMPLEX, "several_movements")
    assert object_class(seed, "ball", 11, 28)[0] is COMPLEX
    # The book slides out of the palm onto the extended fingers (and the thumb abducts).
    assert object_class(seed, "book", 30, 18)[0] is COMPLEX
    # From the hook, the thumb comes onto the handle: direct.
    assert object_class(seed, "mug_handle", 15, 16)[0] is COMPLEX
    # Finger-to-palm translation is easy, palm-to-finger complex (Exner).
    assert object_class(seed, "ball", 13, 11) == (EASY, "single_movement")
    assert object_class(seed, "ball", 11, 13) == (COMPLEX, "palm_to_finger_translation")
    # The body wrap and the cap or rim do not follow each other in hand.
    assert object_class(seed, "bottle", 1, 12) == (IMPOSSIBLE, NO_SHARED_PART)
    assert object_class(seed, "mug_body", 1, 12) == (IMPOSSIBLE, NO_SHARED_PART)
    # Large to small diameter passes through the medium wrap.
    assert object_class(seed, "mug_handle", 2, 3)[0] is EASY
    assert object_class(seed, "bottle", 1, 3)[0] is EASY


def test_the_intermediate_rule_decides_only_where_the_object_takes_an_intermediate(
    seed: SeedData,
) -> None:
    tables = seed.object_classes
    rule = tables.rule_names.index(INTERMEDIATE_GRASP)
    for m, grasp_object in enumerate(seed.objects):
        feasible = feasible_ids(seed, grasp_object.id)
        for i, j in zip(*np.nonzero(tables.rule[m] == rule), strict=True):
            assert set(seed.derived[i + 1, j + 1].intermediates) & feasible


def test_every_ball_grasp_has_a_choice_of_next_grasps(seed: SeedData) -> None:
    ball = PAPER_OBJECTS.index("ball")
    p = seed.object_classes.probabilities(PAPER_CLASS_PROBABILITIES)[ball]
    feasible = feasibility_matrix(seed.objects, N_GRASPS)[ball]
    assert ((p[feasible] > 0).sum(axis=1) >= 2).all()


def test_the_object_independent_graph_is_connected(seed: SeedData) -> None:
    possible = np.zeros((N_GRASPS, N_GRASPS))
    for (i, j), cls in seed.classes.items():
        possible[i - 1, j - 1] = cls is not IMPOSSIBLE
    adjacency = transition_adjacency(possible)
    reach = np.eye(N_GRASPS, dtype=bool)
    for _ in range(N_GRASPS):
        reach = reach | (reach.astype(int) @ adjacency.astype(int) > 0)
    assert reach.all()
    # seed_data/README.md: unlike the first seed's, this graph has no hubs joined to separate
    # groups (Fig. 6); the finder returns it as one group.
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
    result = CliRunner().invoke(cli, ["seed", "derive", "--dir", str(seed_copy)])
    assert result.exit_code == 0, result.output
    assert table.read_text() == (SEED_DIR / CLASSES_FILE).read_text()
    assert f"wrote {table}" in result.output
    (seed_copy / GRASPS_FILE).write_text("id,name\n")
    broken = CliRunner().invoke(cli, ["seed", "derive", "--dir", str(seed_copy)])
    assert broken.exit_code == 2 and f"{GRASPS_FILE}:1: header" in broken.output


def _replace(path: Path, old: str, new: str) -> None:
    """Replace the one occurrence of old in a file."""
    text = path.read_text()
    assert text.count(old) == 1
    path.write_text(text.replace(old, new))


def _line_of(path: Path, text: str) -> int:
    """The 1-based line number of the first line containing text."""
    return next(n for n, line in enumerate(path.read_text().splitlines(), 1) if text in line)


TRIPOD = "14,Tripod,precision,pad,abducted,2-3,sphere,small,no"


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (TRIPOD, TRIPOD.replace("precision", "fine"), "category 'fine'"),
        (TRIPOD, TRIPOD + ",x", "10 fields"),
        (TRIPOD, TRIPOD.replace("14,", "15,"), "expected 14"),
        (TRIPOD, TRIPOD.replace("2-3", "1-3"), "VF2 .1-3."),
        (TRIPOD, TRIPOD.replace("sphere", "cube"), "object_shape 'cube'"),
        (TRIPOD, TRIPOD.replace("small", "huge"), "aperture 'huge'"),
        (TRIPOD, TRIPOD.replace(",no", ",maybe"), "palm_contact 'maybe'"),
        (TRIPOD, TRIPOD.replace(",no", ",yes"), "palm_contact needs palm opposition"),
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
        ('name = "neck"', 'name = "body"', "names a part twice"),
        ('grasps = [9, 11, 13', 'grasps = ["9", 11, 13', r"parts\.0\.grasps\.0"),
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
        ("8,23,easy,again", "already overridden"),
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
