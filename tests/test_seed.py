"""The reviewed seed data: Feix grasps, the nine objects, the derived transition table, the
overrides, and the Fig. 6 structure of the seed Grasp Transition Graph."""

from __future__ import annotations

import shutil
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from app.model.graph import find_grasp_groups, is_clique, transition_adjacency
from app.model.taxonomy import (
    PAPER_CLASS_PROBABILITIES,
    Grasp,
    TransitionClass,
    class_probability_matrix,
    feasibility_matrix,
    movements_between,
)
from app.seed import (
    CLASSES_FILE,
    GRASPS_FILE,
    OBJECTS_FILE,
    OVERRIDES_FILE,
    SEED_DIR,
    SeedData,
    SeedDataError,
    load_seed,
    main,
    transition_table,
    write_transition_classes,
)

PAPER_OBJECTS = ("key", "mug_handle", "mug_body", "pen", "phone", "ball", "ladle", "book", "bottle")
N_GRASPS = 33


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


def seed_adjacency(seed: SeedData) -> np.ndarray:
    """The object-independent Grasp Transition Graph of the seed classes (Fig. 6)."""
    p = class_probability_matrix(seed.classes, PAPER_CLASS_PROBABILITIES, len(seed.grasps))
    return transition_adjacency(p)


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


def test_the_nine_objects_of_the_paper(seed: SeedData) -> None:
    assert tuple(o.id for o in seed.objects) == PAPER_OBJECTS
    assert all(o.name and o.rationale for o in seed.objects)


def test_every_object_keeps_a_rich_set_of_feasible_grasps(seed: SeedData) -> None:
    feasible = feasibility_matrix(seed.objects, N_GRASPS)
    assert feasible.shape == (len(PAPER_OBJECTS), N_GRASPS)
    assert (feasible.sum(axis=1) >= 10).all()
    assert (~feasible).any(axis=1).all()  # and every object rules something out


def test_object_lists_follow_the_stated_rules(seed: SeedData) -> None:
    objects = {o.id: o.infeasible_grasps for o in seed.objects}
    wraps, side_grips, spheres = {1, 2, 3, 10, 11}, {16, 20, 21, 23, 25, 29, 32}, {11, 13, 28}
    assert wraps <= objects["key"]
    assert side_grips <= objects["ball"] and side_grips <= objects["bottle"]
    assert not spheres & objects["ball"]
    assert all(spheres <= infeasible for oid, infeasible in objects.items() if oid != "ball")
    assert 16 not in objects["key"] and 20 not in objects["pen"]


def test_every_ordered_pair_is_classified(seed: SeedData) -> None:
    pairs = {(i, j) for i in range(1, N_GRASPS + 1) for j in range(1, N_GRASPS + 1) if i != j}
    assert set(seed.derived) == pairs
    assert set(seed.classes) == pairs


def test_the_stored_table_equals_what_the_rules_derive(seed: SeedData) -> None:
    stored = (SEED_DIR / CLASSES_FILE).read_text(encoding="utf-8")
    assert stored == transition_table(seed.grasps), "run: python -m app.seed derive"


def test_the_stored_table_lists_every_pair_once(seed: SeedData) -> None:
    rows = [line for line in (SEED_DIR / CLASSES_FILE).read_text().splitlines()
            if not line.startswith("#")][1:]
    assert len(rows) == N_GRASPS * (N_GRASPS - 1)
    first = rows[0].split(",")
    assert first[:3] == ["1", "2", seed.derived[1, 2].transition_class.value]


def test_overrides_win_and_each_changes_the_derived_class(seed: SeedData) -> None:
    assert seed.overrides
    for override in seed.overrides:
        pair = (override.source, override.target)
        assert seed.classes[pair] is override.transition_class
        assert seed.derived[pair].transition_class is not override.transition_class
    overridden = {(o.source, o.target) for o in seed.overrides}
    for pair, rule in seed.derived.items():
        if pair not in overridden:
            assert seed.classes[pair] is rule.transition_class


def test_an_added_override_wins(seed_copy: Path) -> None:
    with (seed_copy / OVERRIDES_FILE).open("a") as overrides:
        overrides.write("1,2,impossible,test\n")
    seed = load_seed(seed_copy)
    assert seed.derived[1, 2].transition_class is TransitionClass.EASY
    assert seed.classes[1, 2] is TransitionClass.IMPOSSIBLE
    assert seed.classes[2, 1] is TransitionClass.EASY


def _attributes(grasp: Grasp) -> tuple[object, ...]:
    """What the rules see of a grasp."""
    return grasp.opposition, grasp.thumb, grasp.fingers, grasp.is_power_pad


def test_intermediate_grasp_rules_always_have_an_intermediate_grasp_in_the_list(
    seed: SeedData,
) -> None:
    # III-A.1: impossible "if any tentative uses an intermediate grasp (as defined in the
    # grasps list)": such a grasp k must exist, splitting the movements of i -> j.
    grasps = {g.id: g for g in seed.grasps}
    intermediate_rules = {"opposition_jump", "power_pad_regrasp", "too_many_movements"}
    decided = [pair for pair, rule in seed.derived.items() if rule.rule in intermediate_rules]
    assert decided
    for i, j in decided:
        source, target = grasps[i], grasps[j]
        assert any(
            _attributes(k) not in (_attributes(source), _attributes(target))
            and Counter(movements_between(source, k)) + Counter(movements_between(k, target))
            == Counter(seed.derived[i, j].movements)
            for k in seed.grasps
        ), f"{i} -> {j} has no intermediate grasp in the list"


def test_the_seed_graph_has_the_structure_of_fig_6(seed: SeedData) -> None:
    adjacency = seed_adjacency(seed)
    found = find_grasp_groups(adjacency)
    assert found.hubs and len(found.groups) >= 3
    for group in found.groups:
        columns = [g - 1 for g in group]
        # groupA: each hub is connected to grasps of every other group.
        assert all(adjacency[h - 1, columns].any() for h in found.hubs)
        # groups B, C, D: connected to no grasp outside themselves but the hubs.
        outside = [g - 1 for g in range(1, N_GRASPS + 1)
                   if g not in group and g not in found.hubs]
        assert not adjacency[np.ix_(columns, outside)].any()
    # groupB: its grasps are all connected to each other.
    assert any(is_clique(adjacency, group) for group in found.groups)


def test_the_seed_hubs_are_the_precision_pad_grasps(seed: SeedData) -> None:
    found = find_grasp_groups(seed_adjacency(seed))
    assert set(found.hubs) == {
        g.id for g in seed.grasps if g.category == "precision" and g.opposition == "pad"
    }
    assert {frozenset(g) for g in found.groups} == {
        frozenset(g.id for g in seed.grasps if g.opposition == "palm"),
        frozenset(g.id for g in seed.grasps if g.opposition == "side"),
        frozenset(g.id for g in seed.grasps if g.is_power_pad),
    }


def test_the_ball_keeps_an_uncertain_set_of_choices(seed: SeedData) -> None:
    ball = PAPER_OBJECTS.index("ball")
    feasible = feasibility_matrix(seed.objects, N_GRASPS)[ball]
    adjacency = seed_adjacency(seed) & feasible[:, None] & feasible[None, :]
    found = find_grasp_groups(seed_adjacency(seed))
    feasible_ids = {g + 1 for g in np.flatnonzero(feasible)}
    assert len(feasible_ids & set(found.hubs)) >= 5
    assert sum(bool(feasible_ids & set(group)) for group in found.groups) >= 2
    # From every feasible grasp the ball offers at least two possible next grasps.
    assert (adjacency[feasible].sum(axis=1) >= 2).all()


def test_derive_command_rewrites_the_table(
    seed_copy: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    table = seed_copy / CLASSES_FILE
    table.write_text("stale\n")
    main(["derive", "--dir", str(seed_copy)])
    assert table.read_text() == (SEED_DIR / CLASSES_FILE).read_text()
    assert str(table) in capsys.readouterr().out
    table.unlink()
    write_transition_classes(table)
    assert table.read_text() == (SEED_DIR / CLASSES_FILE).read_text()


def _replace(path: Path, old: str, new: str) -> None:
    """Replace the one occurrence of old in a file."""
    text = path.read_text()
    assert text.count(old) == 1
    path.write_text(text.replace(old, new))


def _line_of(path: Path, text: str) -> int:
    """The 1-based line number of the first line containing text."""
    return next(n for n, line in enumerate(path.read_text().splitlines(), 1) if text in line)


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("14,Tripod,precision,pad", "14,Tripod,fine,pad", "category 'fine'"),
        ("14,Tripod,precision,pad,abducted,2-3", "14,Tripod,precision,pad,abducted,2-3,x",
         "7 fields"),
        ("14,Tripod,precision,pad,abducted,2-3", "15,Tripod,precision,pad,abducted,2-3",
         "expected 14"),
        ("14,Tripod,precision,pad,abducted,2-3", "14,Tripod,precision,pad,abducted,1-3",
         "VF2 .1-3."),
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
        ('shape = "rounded"\nsize = "small"', 'shape = "round"\nsize = "small"', "shape 'round'"),
        ("infeasible_grasps = [1, 2, 3, 4, 5, 10, 12", "infeasible_grasps = [1, 2, 3, 4, 5, 34, 12",
         r"1\.\.33"),
        ('id = "bottle"', 'id = "ball"', "appears twice"),
    ],
)
def test_a_bad_object_is_named_with_its_line(
    seed_copy: Path, old: str, new: str, message: str
) -> None:
    path = seed_copy / OBJECTS_FILE
    _replace(path, old, new)
    with pytest.raises(SeedDataError, match=message) as error:
        load_seed(seed_copy)
    assert f"{OBJECTS_FILE}:" in str(error.value)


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
