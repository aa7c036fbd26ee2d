"""`inhand robot add|list|estimates`, `inhand lab progress` and `inhand lab agreement`.

The robot's executions, when to stop recording, and where subjects disagree."""

from __future__ import annotations

from typing import Annotated

import typer

from app.cli.common import (
    DatabaseOption,
    JsonOption,
    NotesOption,
    ObjectFilterOption,
    ObjectOption,
    command_group,
    open_lab,
    print_json,
    print_table,
    read_lab,
    right,
    user_errors,
)
from app.config import get_settings
from app.db.engine import session_scope
from app.model.active.stopping import DEFAULT_MOST_CHANGED, DEFAULT_STOP_WINDOW
from app.model.active.strategies import PAPER_BATCH
from app.services.active import agreement as agreement_service
from app.services.active import progress as progress_service
from app.services.active.progress import StoppingPublic
from app.services.recording import robot

robot_app = command_group("Record the robot's executions and see what they taught.")


@robot_app.command()
def add(
    object: ObjectOption,
    start: Annotated[int, typer.Option("--from", metavar="GRASP",
                                       help="Grasp the robot started in (1-33).")],
    end: Annotated[int, typer.Option("--to", metavar="GRASP",
                                     help="Grasp it tried to reach (1-33).")],
    success: Annotated[bool, typer.Option("--success/--failure",
                                          help="Whether the transition worked.")],
    notes: NotesOption = "",
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Record one execution of a transition by the robot."""
    url, cache = open_lab(database_url)
    with user_errors(), session_scope(url, write=True) as session:
        execution = robot.record(session=session, cache=cache, object_id=object, start=start,
                                 end=end, success=success, notes=notes)
    if as_json:
        print_json(execution)
        return
    outcome = "success" if success else "failure"
    typer.echo(f"execution {execution.id}: {start} -> {end} on {object}, {outcome}")


@robot_app.command("list")
def list_command(
    object: ObjectFilterOption = None,
    limit: Annotated[int, typer.Option("--limit", metavar="N", help="How many.")] = 50,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """List the robot's executions, newest first."""
    url, _ = open_lab(database_url)
    with session_scope(url, snapshot=True) as session:
        page = robot.list_page(session, object_id=object, limit=limit)
    if as_json:
        print_json(page)
        return
    typer.echo(f"{page.total} execution(s)")
    print_table([right("id"), "object", right("from"), right("to"), "outcome", "created (UTC)"],
                ([e.id, e.object, e.from_grasp, e.to_grasp, "success" if e.success else "failure",
                  f"{e.created_at:%Y-%m-%d %H:%M:%S}"] for e in page.items))


@robot_app.command()
def estimates(
    object: ObjectFilterOption = None,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Per transition tried: the robot's learned p, the expert's p."""
    found = read_lab(database_url, lambda lab: robot.estimates(lab, object_id=object))
    if as_json:
        print_json(found)
        return
    typer.echo(f"{len(found)} transition(s) tried")
    print_table(["object", right("from"), right("to"), right("ok"), right("failed"),
                 right("expert p"), right("learned p")],
                ([e.object, e.from_grasp, e.to_grasp, e.successes, e.failures,
                  f"{e.p_expert:.3f}", f"{e.p:.3f} +- {e.sd:.3f}"] for e in found))


def progress(
    object: ObjectFilterOption = None,
    batch: Annotated[int, typer.Option("--batch", metavar="N",
                                       help="Size of the next batch.")] = PAPER_BATCH,
    threshold: Annotated[float | None, typer.Option(
        "--threshold", metavar="PLANS",
        help="The earlier rule: flag when the best next recording is expected "
        "to change fewer plans (default: the stop_threshold setting).",
        show_default=False)] = None,
    window: Annotated[int, typer.Option(
        "--window", metavar="N", help="Recordings of an object over which its plans are compared.",
        min=1)] = DEFAULT_STOP_WINDOW,
    most_changed: Annotated[float, typer.Option(
        "--most-changed", metavar="FRACTION",
        help="Stop once fewer than this fraction of an object's plans changed over the window.",
        min=0.0, max=1.0)] = DEFAULT_MOST_CHANGED,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Per object: whether to stop recording and what to record next.

    Per object: demonstrations so far, the lab strategy's next query and batch with the plans
    they are expected to change, whether the plans have settled (stop recording), and how much
    the subjects agree."""
    url, cache = open_lab(database_url)
    with user_errors(), session_scope(url, snapshot=True) as session:
        found = progress_service.progress(session, cache.current(), object_id=object,
                                          batch=batch, threshold=threshold,
                                          default_threshold=get_settings().stop_threshold,
                                          window=window, most_changed=most_changed)
    if as_json:
        print_json(found)
        return
    for p in found:
        s, a = p.stopping, p.agreement
        verdict = "STOP recording" if s.stop else "keep recording"
        typer.echo(f"{p.object}: {p.demonstrations} demonstration(s) by {p.subjects} "
                   f"subject(s); {verdict}")
        typer.echo(f"  {_settled(s)}")
        best = f"{s.best_query.start} -> {s.best_query.goal}" if s.best_query else "none"
        typer.echo(f"  best next query ({s.strategy}) {best}: expected to change "
                   f"{s.best_plan_changes:.3f} plan(s); next {len(s.batch)}: "
                   f"{s.batch_plan_changes:.3f}; at most {s.most_plan_changes:.3f} for one "
                   f"query (the earlier rule: below {s.threshold:g})")
        if a.most_disputed is not None:
            d = a.most_disputed
            typer.echo(f"  subjects compared on {a.compared_parent_sets} parent set(s), mean "
                       f"JSD {a.mean_divergence:.3f}; most disputed {d.start} -> goal {d.goal} "
                       f"({d.subjects} subjects, JSD {d.divergence:.3f})")


def _settled(s: StoppingPublic) -> str:
    """The stopping rule's verdict in its own terms (`app.model.active.stopping`)."""
    limit = f"stop once fewer than {s.most_changed:.0%} of its {s.plans} plans change"
    if s.changed_plans is None:
        return (f"fewer than {s.window} recordings so far: the plans cannot have settled yet "
                f"({limit} over {s.window} recordings)")
    return (f"the last {s.window} recordings changed {s.changed_plans} of its {s.plans} "
            f"plans ({limit}); expected plan agreement {s.plan_agreement:.3f}")


def agreement(
    object: ObjectOption,
    limit: Annotated[int, typer.Option("--limit", metavar="N",
                                       help="How many, most disputed first.")] = 20,
    database_url: DatabaseOption = None,
    as_json: JsonOption = False,
) -> None:
    """Where subjects disagree (Jensen-Shannon divergence).

    Per parent set demonstrated by two or more subjects, the divergence of their posteriors
    (0 = they agree)."""
    url, cache = open_lab(database_url)
    with user_errors(), session_scope(url, snapshot=True) as session:
        report = agreement_service.agreement(session, cache.current(), object_id=object,
                                             limit=limit)
    if as_json:
        print_json(report)
        return
    typer.echo(f"{report.object}: {report.subjects} subject(s), {len(report.parent_sets)} "
               "parent set(s) demonstrated by two or more")
    print_table([right("start"), right("goal"), right("subjects"), right("observed"),
                 right("JSD (nats)")],
                ([c.start, c.goal, c.subjects, c.observations, f"{c.divergence:.4f}"]
                 for c in report.parent_sets))

