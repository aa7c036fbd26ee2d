"""The tables of docs/inference.md, from the `inhand experiment inference --output` files here.

    python docs/inference/summarize.py

Each NAME.json is one run (`docs/inference/runs.sh` lists them). Prints markdown: per run
against the number of recordings, and the nine objects after 1000 side by side.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

HERE = Path(__file__).parent
OBJECTS = ("ball", "mug_body", "book", "key", "bottle", "mug_handle", "phone", "pen", "ladle")


def load(name: str) -> dict[str, Any]:
    return json.loads((HERE / f"{name}.json").read_text())


def _row(label: str, row: dict[str, Any]) -> str:
    return (f"| {label} | {row['inferred_error']:.4f} | {row['expert_error']:.4f} | "
            f"{row['error_ratio']:.2f} | {row['inferred_class_accuracy']:.3f} | "
            f"{row['expert_class_accuracy']:.3f} | {row['inferred_success_regret']:.4f} | "
            f"{row['expert_success_regret']:.4f} | {row['success_regret_ratio']:.2f} |")


_HEADER = ("| {first} | p error, inferred | expert | ratio | class accuracy, inferred | expert "
           "| success regret, inferred | expert | ratio |\n|---|---|---|---|---|---|---|---|---|")


def curve(name: str) -> str:
    """One run against the number of recordings."""
    document = load(name)
    settings = document["settings"]
    lines = [f"**{name}** ({settings['object']}, {settings['seeds']} seeds, subject "
             f"concentration {settings['subject_concentration']:g}, concentration "
             f"{settings['concentration']:g})", "", _HEADER.format(first="recordings")]
    lines += [_row(str(row["recordings"]), row) for row in document["table"]]
    return "\n".join(lines)


def overview() -> str:
    """Every object after its last checkpoint."""
    lines = [_HEADER.format(first="object (recordings, seeds)")]
    for name in OBJECTS:
        document = load(name)
        row = document["table"][-1]
        lines.append(_row(f"{name} ({row['recordings']}, {document['settings']['seeds']})",
                          row))
    return "\n".join(lines)


def main() -> None:
    print(overview())
    for name in ("ball", "mug_body", "ball-own-habits", "mug_body-own-habits", "ball-far",
                 "mug_body-far"):
        print()
        print(curve(name))


if __name__ == "__main__":
    main()
