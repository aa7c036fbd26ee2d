"""Commands over the model: `plan`, `lab taxonomy|graph|export` and `demo next`."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from app.cli.common import (
    DatabaseOption,
    JsonOption,
    ObjectFilterOption,
    ObjectOption,
    open_lab,
    print_json,
    print_table,
    read_lab,
    right,
    user_errors,
)
from app.figures.progress import draw_transition_graph
from app.model.active.strategies import QUEUE_STRATEGIES
from app.model.planning.table import PlanOrder
from app.services import export as export_service
from app.services import graph as graph_service
from app.services import planning
from app.services.active import queries
from app.services.export import ExportFormat
from app.services.lab.catalog import ObjectPublic
from app.services.planning import ORDER_HELP, PolicyChoice

PolicyOption = Annotated[PolicyChoice, typer.Option(
    "--policy", metavar="POLICY", help="Which policy: initial, learned, robot or inferred.")]
OrderOption = Annotated[PlanOrder, typer.Option("--order", metavar="ORDER", help=f"{ORDER_HELP}.")]

#: How each plan order's listing is introduced.
ORDER_HEADINGS: dict[PlanOrder, str] = {
    "policy": "the policy's own sequence first, then those closest to its choices",
    "success": "by success probability",
    "likelihood": "by policy probability",
}


def taxonomy(database_url: DatabaseOption = None, as_json: JsonOption = False) -> None:
    """List the grasps and objects."""
    _, cache = open_lab(database_url)
    catalog = cache.current().catalog
    objects = [ObjectPublic.from_object(o) for o in catalog.objects]
    if as_json:
        print_json({"grasps": catalog.grasps, "objects": objects})
        return
    print_table([right("#"), "grasp", "category", "opposition", "thumb", "VF2", "shape",
                 "aperture mm", "palm", "fingers", "thumb on"],
                ([g.id, g.name, g.category, g.opposition, g.thumb, g.virtual_fingers,
                  g.object_shape, g.aperture, "yes" if g.palm_contact else "no",
                  g.finger_posture, "yes" if g.thumb_contact else "no"]
                 for g in catalog.grasps))
    typer.echo("")
    print_table(["object", "name", "shape", "size", "impossible grasps"],
                ([o.id, o.name, o.shape, o.size, _grasp_list(o.infeasible_grasps)]
                 for o in objects))
    typer.echo("")
    # One part: every possible grasp holds it, nothing to show.
    print_table(["object", "part", "grasps holding it", "slides to"],
                ([o.id, part.name, _grasp_list(part.grasps), ", ".join(part.adjacent) or "-"]
                 for o in objects if len(o.parts) > 1 for part in o.parts))


def _grasp_list(grasps: list[int]) -> str:
    """Grasp ids joined by commas, '-' for none."""
    return ",".join(str(g) for g in grasps) or "-"


def plan(
    start: Annotated[int, typer.Option(metavar="GRASP", help="Start grasp number (1-33).")],
    goal: Annotated[int, typer.Option(metavar="GRASP", help="Goal grasp number (1-33).")],
    object: ObjectOption,
    k: Annotated[int, typer.Option("-k", metavar="N", help="How many sequences.")] = 3,
    policy: PolicyOption = "learned",
    order: OrderOption = "policy",
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Print the first k grasp sequences from start to goal."""
    _, cache = open_lab(database_url)
    snapshot = cache.current()
    with user_errors():
        result = planning.plan(snapshot, start=start, goal=goal, object_id=object, k=k,
                               policy=policy, order=order)
    if as_json:
        print_json(result)
        return
    names = {g.id: g.name for g in snapshot.catalog.grasps}
    typer.echo(
        f"{names[start]} ({start}) -> {names[goal]} ({goal}) with the {object}, "
        f"{result.policy} policy, {ORDER_HEADINGS[result.order]}"
    )
    if not result.sequences:
        typer.echo(f"no feasible sequence: {result.reason}")
        raise typer.Exit(1)
    several_parts = len({part for s in result.sequences for part in s.parts}) > 1
    for rank, s in enumerate(result.sequences, 1):
        chain = " -> ".join(f"{g} {names[g]}" + (f" ({part})" if several_parts else "")
                            for g, part in zip(s.grasps, s.parts, strict=True))
        typer.echo(f"{rank}. {chain}")
        typer.echo(
            f"   success probability {s.success_probability:.4f}, "
            f"policy probability {s.policy_probability:.4f}, "
            f"choice score {s.choice_score:.4f}"
        )


def next_queries(
    object: ObjectFilterOption = None,
    top: Annotated[int, typer.Option("--top", metavar="N", help="How many.")] = 20,
    policy: PolicyOption = "learned",
    strategy: Annotated[str | None, typer.Option(
        "--strategy", metavar="STRATEGY",
        help=f"Ranking strategy: {', '.join(QUEUE_STRATEGIES)} [default: the lab's "
        "query_strategy setting]", show_default=False)] = None,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Print the parent sets to demonstrate next (the lab's strategy).

    Or by the strategy given; entropy is the paper's (eq. 19)."""
    found = read_lab(database_url, lambda lab: queries.ranked(
        lab, object_id=object, limit=top, policy=policy, strategy=strategy))
    if as_json:
        print_json(found)
        return
    print_table(["object", right("start"), right("goal"), right("score"), right("H_norm"),
                 right("H"), right("actions"), right("demos")],
                ([q.object, q.start, q.goal, f"{q.score:.4g}", f"{q.normalized_entropy:.4f}",
                  f"{q.entropy:.4f}", q.actions, q.demonstrations] for q in found))


def export(
    format: Annotated[ExportFormat, typer.Option(
        "--format", metavar="FORMAT", help="File format: json, csv or npz.")] = "json",
    policy: PolicyOption = "learned",
    output: Annotated[
        Path | None, typer.Option("-o", "--output", metavar="FILE",
                                  help="File (default: stdout).")
    ] = None,
    database_url: DatabaseOption = None,
) -> None:
    """Write the policy tables as JSON, CSV or NPZ (docs/api.md)."""
    body = read_lab(database_url, lambda lab: export_service.export(lab, format, policy))
    if output is None:
        sys.stdout.buffer.write(body)
        sys.stdout.flush()
    else:
        output.write_bytes(body)
        typer.echo(f"wrote {output} ({len(body)} bytes)", err=True)


def graph(
    png: Annotated[Path | None, typer.Option("--png", metavar="FILE",
                                             help="Also draw the graph to this PNG.")] = None,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Print the Grasp Transition Graph's groups, optionally draw it.

    The graph of the paper's figure 6."""
    _, cache = open_lab(database_url)
    snapshot = cache.current()
    result = graph_service.transition_graph(snapshot)
    if png is not None:
        draw_transition_graph(result, png)
    if as_json:
        print_json(result)
        return
    names = {g.id: g.name for g in snapshot.catalog.grasps}
    typer.echo(f"{len(result.edges)} edges between {len(result.nodes)} grasps")
    if not result.hubs:
        typer.echo("no hubs: no grasps join otherwise separate groups (the groups are the "
                   "graph's connected parts)")
    for label, members in result.groups.items():
        role = ("" if not result.hubs else " (hubs, connected to every other group)"
                if label == "A" else " (connected to the hubs only)")
        typer.echo(f"group {label}{role}: " + ", ".join(f"{g} {names[g]}" for g in members))
    if png is not None:
        typer.echo(f"wrote {png}")
