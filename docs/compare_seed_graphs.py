"""The numbers behind seed_data/README.md's comparison of transition graphs (issue 10).

Seeds a temporary SQLite lab exactly as `inhand serve` does, loads its model snapshot and
prints, as JSON: the object-independent class counts, every object's class counts (pairs of
grasps possible on it), actions per parent set of the initial policy, the ball's H' histogram
(eq. 19), the Fig. 6 hubs and groups, and the length of the best-success chain (eq. 13) of
every (object, start, goal) triple.

    python docs/compare_seed_graphs.py                      # this checkout's rules and facts
    python docs/compare_seed_graphs.py --without-intermediate-rule
    mkdir /tmp/old && git archive a58e50a | tar -x -C /tmp/old
    PYTHONPATH=/tmp/old python docs/compare_seed_graphs.py

`--without-intermediate-rule` rebuilds the reviewed facts with the rules this issue replaced:
no intermediate-grasp rule, and instead the approximations of the first seed (impossible
between a grasp with the palm on the object and a side grasp; impossible with three
movements or more). The last form runs the first seed's own code (commit a58e50a).
"""

from __future__ import annotations

import argparse
import json
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np

from app.db.engine import session_scope
from app.model.active import entropies
from app.model.graph import find_grasp_groups, transition_adjacency
from app.model.mdp import reach_values
from app.services.lab_state import load_snapshot
from app.services.setup import prepare_database

CLASS_NAMES = {0: "impossible", 1: "complex", 2: "easy"}  # the class codes of either version


def _without_intermediate_rule() -> None:
    """Patch this checkout's derivation to the first seed's approximations (see module doc)."""
    import app.model.taxonomy as taxonomy
    import app.seed as seed

    def opposition_jump(source, target, movements):  # type: ignore[no-untyped-def]
        sides = (source.opposition == "side", target.opposition == "side")
        palms = (source.palm_contact, target.palm_contact)
        return taxonomy.TransitionClass.IMPOSSIBLE if (
            (palms[0] and sides[1]) or (palms[1] and sides[0])) else None

    def too_many_movements(source, target, movements):  # type: ignore[no-untyped-def]
        return taxonomy.TransitionClass.IMPOSSIBLE if len(movements) >= 3 else None

    rules = list(taxonomy.RULES)
    taxonomy.RULES = (rules[0], opposition_jump, too_many_movements, *rules[1:])
    derive = taxonomy.derive_transition_classes

    def no_intermediates(grasps):  # type: ignore[no-untyped-def]
        from dataclasses import replace
        return {pair: replace(rule, intermediates=()) for pair, rule in derive(grasps).items()}

    seed.derive_transition_classes = no_intermediates


def graph_numbers(seed_dir: Path | None) -> dict[str, object]:
    """The numbers of the module docstring for the lab seeded from seed_dir (default: shipped)."""
    url = f"sqlite:///{tempfile.mkdtemp()}/lab.db"
    prepare_database(url, seed_dir)
    with session_scope(url, snapshot=True) as session:
        snapshot = load_snapshot(session)
    catalog, model = snapshot.catalog, snapshot.model
    n_grasps = len(catalog.grasps)
    off_diagonal = ~np.eye(n_grasps, dtype=bool)
    general = snapshot.general_class_codes
    feasible = np.array([[g.id not in o.infeasible_grasps for g in catalog.grasps]
                         for o in catalog.objects])
    per_object = {}
    for m, grasp_object in enumerate(catalog.objects):
        pairs = feasible[m][:, None] & feasible[m][None, :] & off_diagonal
        p = model.success[m][pairs]
        per_object[grasp_object.id] = {
            "feasible grasps": int(feasible[m].sum()), "easy": int((p == 0.8).sum()),
            "complex": int((p == 0.2).sum()), "impossible": int((p == 0).sum())}
    prior = model.prior
    values = entropies(prior.q)
    actions = values.actions[prior.decided]
    ball = [o.id for o in catalog.objects].index("ball")
    ball_h = values.normalized[ball][prior.decided[ball]]
    probabilities = snapshot.hyperparameters.class_probabilities()[general] * off_diagonal
    groups = find_grasp_groups(transition_adjacency(probabilities))
    horizon = snapshot.hyperparameters.horizon
    reach = [reach_values(model.success, t) for t in range(horizon + 1)]
    lengths: Counter[int] = Counter()
    without_plan = 0
    for m in range(len(catalog.objects)):
        for i in np.flatnonzero(feasible[m]):
            for f in np.flatnonzero(feasible[m]):
                best = reach[horizon][m, i, f]
                if i == f:
                    continue
                if best <= 0:
                    without_plan += 1
                    continue
                lengths[next(t for t in range(1, horizon + 1)
                             if reach[t][m, i, f] >= best * (1 - 1e-12))] += 1
    return {
        "classes (object independent)": {
            name: int((general[off_diagonal] == code).sum()) for code, name in CLASS_NAMES.items()},
        "classes per object": per_object,
        "actions per parent set": {
            "min": int(actions.min()), "median": float(np.median(actions)),
            "mean": round(float(actions.mean()), 2), "max": int(actions.max()),
            "histogram": {int(k): v for k, v in sorted(Counter(actions.tolist()).items())}},
        "ball parent sets": int(prior.decided[ball].sum()),
        "ball actions per parent set": {
            int(k): v for k, v in sorted(Counter(values.actions[ball][prior.decided[ball]]
                                                 .tolist()).items())},
        "ball H' histogram (10 bins over [0, 1])": [
            int(c) for c in np.histogram(ball_h, bins=np.linspace(0, 1, 11))[0]],
        "ball H' of the 20 highest": [round(float(h), 4) for h in np.sort(ball_h)[::-1][:20]],
        "Fig. 6 hubs": list(groups.hubs),
        "Fig. 6 groups": [list(g) for g in groups.groups],
        "triples with a start and goal possible on the object": int(sum(lengths.values()))
        + without_plan,
        "triples without a plan": without_plan,
        "transitions in the best-success chain": dict(sorted(lengths.items())),
    }


def main() -> None:
    """Print the numbers as JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--without-intermediate-rule", action="store_true")
    parser.add_argument("--seed-dir", type=Path, default=None)
    arguments = parser.parse_args()
    if arguments.without_intermediate_rule:
        _without_intermediate_rule()
    print(json.dumps(graph_numbers(arguments.seed_dir), indent=1))


if __name__ == "__main__":
    main()
