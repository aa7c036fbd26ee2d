"""Commands over the model: taxonomy, plan, queries, export."""

from __future__ import annotations

import sys
from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from app.cli.common import DatabaseOption, JsonOption, open_lab, print_json, user_errors
from app.model.planning import PlanOrder
from app.plots import draw_transition_graph
from app.services import export as export_service
from app.services import graph as graph_service
from app.services import planning, queries


class PolicyChoice(StrEnum):
    initial = "initial"
    learned = "learned"
    robot = "robot"


class ExportFormat(StrEnum):
    json = "json"
    csv = "csv"
    npz = "npz"


PolicyOption = Annotated[PolicyChoice, typer.Option("--policy", help="Which policy to use.")]

#: How each plan order's listing is introduced.
ORDER_HEADINGS = {
    "policy": "the policy's own sequence first, then those closest to its choices",
    "success": "by success probability",
    "likelihood": "by policy probability",
}


def taxonomy(database_url: DatabaseOption = None, as_json: JsonOption = False) -> None:
    """List the grasps and objects."""
    _, cache = open_lab(database_url)
    catalog = cache.current().catalog
    if as_json:
        print_json(
            {
                "grasps": list(catalog.grasps),
                "objects": [
                    {
                        "id": o.id,
                        "name": o.name,
                        "shape": o.shape,
                        "size": o.size,
                        "infeasible_grasps": sorted(o.infeasible_grasps),
                        "parts": [{"name": p.name, "grasps": sorted(p.grasps)} for p in o.parts],
                        "rationale": o.rationale,
                    }
                    for o in catalog.objects
                ],
            }
        )
        return
    typer.echo(f"{'#':>3}  {'grasp':<24} {'category':<13} {'opposition':<10} {'thumb':<9} "
               f"{'VF2':<10} {'shape':<9} {'aperture':<8} palm")
    for g in catalog.grasps:
        typer.echo(
            f"{g.id:>3}  {g.name:<24} {g.category:<13} {g.opposition:<10} {g.thumb:<9} "
            f"{g.virtual_fingers:<10} {g.object_shape:<9} {g.aperture:<8} "
            f"{'yes' if g.palm_contact else 'no'}"
        )
    typer.echo("")
    typer.echo(f"{'object':<11} {'name':<12} {'shape':<8} {'size':<6} impossible grasps")
    for o in catalog.objects:
        impossible = ",".join(str(g) for g in sorted(o.infeasible_grasps)) or "-"
        typer.echo(f"{o.id:<11} {o.name:<12} {o.shape:<8} {o.size:<6} {impossible}")
        if len(o.parts) > 1:  # one part: every possible grasp holds it
            for part in o.parts:
                typer.echo(f"{'':<11} part {part.name}: "
                           + ",".join(str(g) for g in sorted(part.grasps)))


def plan(
    start: Annotated[int, typer.Option(help="Start grasp number (1-33).")],
    goal: Annotated[int, typer.Option(help="Goal grasp number (1-33).")],
    object: Annotated[str, typer.Option("--object", help="Object id, e.g. ball.")],
    k: Annotated[int, typer.Option("--k", help="How many sequences.")] = 3,
    policy: PolicyOption = PolicyChoice.learned,
    order: Annotated[PlanOrder, typer.Option(
        "--order", help="policy: the policy's generation first, then the sequences closest to "
                        "its choices; success: by success probability; likelihood: by policy "
                        "probability.")] = "policy",
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Print the first k grasp sequences from start to goal in an order."""
    _, cache = open_lab(database_url)
    snapshot = cache.current()
    with user_errors():
        result = planning.plan(
            snapshot, start=start, goal=goal, object_id=object, k=k, policy=policy.value,
            order=order,
        )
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
    for rank, s in enumerate(result.sequences, 1):
        chain = " -> ".join(f"{g} {names[g]}" for g in s.grasps)
        typer.echo(f"{rank}. {chain}")
        typer.echo(
            f"   success probability {s.success_probability:.4f}, "
            f"policy probability {s.policy_probability:.4f}, "
            f"choice score {s.choice_score:.4f}"
        )


def query_list(
    object: Annotated[str | None, typer.Option("--object", help="Only this object.")] = None,
    top: Annotated[int, typer.Option("--top", help="How many.")] = 20,
    policy: PolicyOption = PolicyChoice.learned,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Print the parent sets to demonstrate next, by normalised entropy (eq. 19)."""
    _, cache = open_lab(database_url)
    with user_errors():
        found = queries.ranked(cache.current(), object_id=object, limit=top, policy=policy.value)
    if as_json:
        print_json(found)
        return
    typer.echo(
        f"{'object':<11} {'start':>5} {'goal':>5} {'H_norm':>7} {'H':>7} "
        f"{'actions':>7} {'demos':>5}"
    )
    for q in found:
        typer.echo(
            f"{q.object:<11} {q.start:>5} {q.goal:>5} {q.normalized_entropy:>7.4f} "
            f"{q.entropy:>7.4f} {q.actions:>7} {q.demonstrations:>5}"
        )


def export(
    format: Annotated[ExportFormat, typer.Option("--format", help="File format.")] = (
        ExportFormat.json
    ),
    policy: PolicyOption = PolicyChoice.learned,
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="File (default: stdout).")
    ] = None,
    database_url: DatabaseOption = None,
) -> None:
    """Write the policy tables (JSON, CSV or NPZ; formats in the README)."""
    _, cache = open_lab(database_url)
    with user_errors():
        body = export_service.export(cache.current(), format.value, policy.value)
    if output is None:
        sys.stdout.buffer.write(body)
        sys.stdout.flush()
    else:
        output.write_bytes(body)
        typer.echo(f"wrote {output} ({len(body)} bytes)", err=True)


def register(app: typer.Typer) -> None:
    """Add the model commands to the CLI."""
    app.command()(taxonomy)
    app.command()(plan)
    app.command("queries")(query_list)
    app.command()(export)
    app.command()(graph)


def graph(
    png: Annotated[Path | None, typer.Option("--png", help="Also draw the graph to this PNG.")] = (
        None
    ),
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Print the groups of the Grasp Transition Graph (paper Fig. 6) and optionally draw it."""
    _, cache = open_lab(database_url)
    snapshot = cache.current()
    result = graph_service.transition_graph(snapshot)
    names = {g.id: g.name for g in snapshot.catalog.grasps}
    if png is not None:
        draw_transition_graph(result.groups, result.edges, names, png)
    if as_json:
        print_json(
            {"hubs": result.groups.hubs, "groups": result.groups.groups, "edges": len(result.edges)}
        )
        return
    typer.echo(f"{len(result.edges)} edges between {len(names)} grasps")
    hubs = result.groups.hubs
    if hubs:
        typer.echo("hubs (group A, connected to every other group): "
                   + ", ".join(f"{g} {names[g]}" for g in hubs))
    else:
        typer.echo("no hubs: no grasps join otherwise separate groups (the groups are the "
                   "graph's connected parts)")
    first, joined = ("B", " (connected to the hubs only)") if hubs else ("A", "")
    for k, members in enumerate(result.groups.groups):
        typer.echo(f"group {chr(ord(first) + k)}{joined}: "
                   + ", ".join(f"{g} {names[g]}" for g in members))
    if png is not None:
        typer.echo(f"drew {png}")
