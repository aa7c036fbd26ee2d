"""Part 5: recognising grasp sequences from data-glove streams.

Synthetic streams made from the stored postures, read at run time (seed_data/hand/postures.toml
through the viewer's loader, so a rerun after the postures change measures the new ones): the
open hand, three grasps (consecutive ones differ), the open hand; dwells of 0.5-2 s,
minimum-jerk movements of 0.3-1 s, a per-subject offset per joint, Gaussian noise per joint and
frame, 5 % of frames dropped, 30-120 Hz. Reported against the noise:

- segment accuracy: the share of the held grasps whose most overlapping proposed segment is
  that grasp;
- exact match: the share of streams whose proposed sequence is exactly the three grasps;

with the stored postures, and with the subject calibrated first (a calibration stream holding
all 33 grasps, the open hand between them, same glove and noise). Then the confusion matrix of
the 33 postures (one grasp per stream) with the posture distance of the pairs confused most,
and the speed in frames per second on one core.

`python -m bench --only glove [--quick]`, or `python -m bench.glove [--quick] [--out DIR]`,
which also writes glove.md (the tables), glove.json and glove_confusion.png.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from app.model.glove.calibration import calibration_holds
from app.model.glove.recognition import recognise
from app.model.glove.synthesis import StreamSpec, SyntheticStream, synthetic_stream
from app.services.glove import streams as glove_streams
from app.services.glove.mapping import GloveMapping
from app.services.glove.recognition import (
    OPEN_HAND,
    RECOGNISED_JOINTS,
    SEGMENTATION,
    candidates,
    stored_templates,
)
from app.viewer.postures import GRASP_IDS, JOINT_NAMES, default_postures
from bench.harness import Figure, Report, best_time

SECTION = "glove"
#: Standard deviation of a subject's constant per-joint offset (how the glove sits, how the
#: subject forms a grasp), degrees, while the noise is swept; and the noise while it is swept.
OFFSET_DEG = 3.0
NOISE_DEG = 3.0
#: The offset of the confusion matrix: large enough for look-alike postures to be confused.
CONFUSION_OFFSET_DEG = 8.0
#: Postures whose nearest other one is this close (RMS over the joints, degrees) look alike.
LOOK_ALIKE_DEG = 6.0
DROP_RATE = 0.05
RATES_HZ = (30.0, 120.0)
#: Streams each simulated subject records with one glove fit (and one calibration).
STREAMS_PER_SUBJECT = 5
#: Exact match must stay at or above this for 3-grasp sequences.
TARGET = 0.95


@dataclass(frozen=True, slots=True)
class Level:
    """Accuracy at one noise level, with the stored postures or the subject's own."""

    noise_deg: float
    offset_deg: float
    templates: str
    streams: int
    segment_accuracy: float
    exact_match: float
    exact_low: float
    exact_high: float
    calibrations_failed: int


def wilson(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    """The 95 % Wilson score interval of a proportion."""
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials**2)) / (1 + z * z / trials)
    return max(0.0, centre - half), min(1.0, centre + half)


def _three_grasps(rng: np.random.Generator) -> list[int]:
    """Three candidate indices of grasps, consecutive ones different."""
    held = [int(rng.integers(OPEN_HAND))]
    while len(held) < 3:
        grasp = int(rng.integers(OPEN_HAND))
        if grasp != held[-1]:
            held.append(grasp)
    return held


def _spec(noise_deg: float, rng: np.random.Generator) -> StreamSpec:
    return StreamSpec(rate_hz=float(rng.uniform(*RATES_HZ)), noise=math.radians(noise_deg),
                      drop_rate=DROP_RATE)


def _calibrated(templates: NDArray[np.float64], offset: NDArray[np.float64], spec: StreamSpec,
                rng: np.random.Generator) -> NDArray[np.float64] | None:
    """The subject's measured postures (34, J) from a calibration holding all 33 grasps with
    the open hand between them, or None if the stream's holds did not come out as 33."""
    labels = [OPEN_HAND] + [x for g in range(OPEN_HAND) for x in (g, OPEN_HAND)]
    stream = synthetic_stream(templates, np.array(labels), offset, spec, rng)
    pieces, means = calibration_holds(stream.times, stream.angles, candidates(RECOGNISED_JOINTS),
                                      OPEN_HAND, SEGMENTATION)
    if len(pieces) != OPEN_HAND:
        return None
    measured = np.full((OPEN_HAND + 1, len(RECOGNISED_JOINTS)), np.nan)
    measured[:OPEN_HAND] = means
    return measured


def _proposed(stream: SyntheticStream, measured: NDArray[np.float64] | None):
    return recognise(stream.times, stream.angles, candidates(RECOGNISED_JOINTS, measured=measured),
                     OPEN_HAND, SEGMENTATION).holds


def _overlap_label(stream: SyntheticStream, holds, start: float, end: float) -> int | None:
    """The label of the proposed hold overlapping [start, end] most (None if none does)."""
    best, label = 0.0, None
    for hold in holds:
        overlap = (min(end, stream.times[hold.stop - 1]) - max(start, stream.times[hold.start]))
        if overlap > best:
            best, label = overlap, hold.label
    return label


def accuracy(noise_deg: float, offset_deg: float, streams: int, seed: int,
             calibrate: bool) -> Level:
    """Segment accuracy and exact match over `streams` three-grasp streams at one noise and
    subject offset (degrees)."""
    templates = stored_templates(RECOGNISED_JOINTS)
    rng = np.random.default_rng(seed)
    correct_segments = exact = failed = 0
    for k in range(streams):
        if k % STREAMS_PER_SUBJECT == 0:  # a new subject: glove, rate and calibration
            offset = rng.normal(0.0, math.radians(offset_deg), len(RECOGNISED_JOINTS))
            spec = _spec(noise_deg, rng)
            measured = _calibrated(templates, offset, spec, rng) if calibrate else None
            failed += calibrate and measured is None
        held = _three_grasps(rng)
        stream = synthetic_stream(templates, np.array([OPEN_HAND, *held, OPEN_HAND]), offset,
                                  spec, rng)
        holds = _proposed(stream, measured)
        exact += [h.label for h in holds] == held
        correct_segments += sum(_overlap_label(stream, holds, *stream.dwells[k + 1]) == label
                                for k, label in enumerate(held))
    low, high = wilson(exact, streams)
    return Level(noise_deg=noise_deg, offset_deg=offset_deg,
                 templates="subject" if calibrate else "postures", streams=streams,
                 segment_accuracy=correct_segments / (3 * streams),
                 exact_match=exact / streams, exact_low=low, exact_high=high,
                 calibrations_failed=int(failed))


def confusion(noise_deg: float, offset_deg: float, per_grasp: int,
              seed: int) -> NDArray[np.int64]:
    """(33, 34) counts: held grasp x proposed grasp, the last column 'no segment', from
    streams holding one grasp between open hands, with the stored postures."""
    templates = stored_templates(RECOGNISED_JOINTS)
    rng = np.random.default_rng(seed)
    counts = np.zeros((OPEN_HAND, OPEN_HAND + 1), dtype=np.int64)
    for grasp in range(OPEN_HAND):
        for _ in range(per_grasp):
            offset = rng.normal(0.0, math.radians(offset_deg), len(RECOGNISED_JOINTS))
            stream = synthetic_stream(templates, np.array([OPEN_HAND, grasp, OPEN_HAND]), offset,
                                      _spec(noise_deg, rng), rng)
            label = _overlap_label(stream, _proposed(stream, None), *stream.dwells[1])
            counts[grasp, OPEN_HAND if label is None or label == OPEN_HAND else label] += 1
    return counts


def confused_pairs(counts: NDArray[np.int64], top: int) -> list[dict[str, object]]:
    """The pairs confused most (both directions summed), with their posture distance (RMS over
    the recognised joints, degrees) and the joints that differ most."""
    templates = np.degrees(stored_templates(RECOGNISED_JOINTS)[:OPEN_HAND])
    grasp_counts = counts[:, :OPEN_HAND]
    both = grasp_counts + grasp_counts.T
    names = default_postures().grasps
    rows = []
    for a, b in zip(*np.triu_indices(OPEN_HAND, 1), strict=True):
        if both[a, b] == 0:
            continue
        difference = templates[a] - templates[b]
        order = np.argsort(-np.abs(difference))[:3]
        rows.append({
            "grasps": (GRASP_IDS[a], GRASP_IDS[b]),
            "names": (names[GRASP_IDS[a]].name, names[GRASP_IDS[b]].name),
            "confused": int(both[a, b]),
            "rate": float(both[a, b] / (counts[a].sum() + counts[b].sum())),
            "rms_deg": float(np.sqrt(np.mean(difference**2))),
            "differ_in": [f"{RECOGNISED_JOINTS[j]} {difference[j]:+.0f}" for j in order],
        })
    return sorted(rows, key=lambda r: -r["confused"])[:top]


def nearest_neighbour_rms() -> NDArray[np.float64]:
    """(33,) each grasp's RMS posture distance (degrees) to its nearest other grasp."""
    templates = np.degrees(stored_templates(RECOGNISED_JOINTS)[:OPEN_HAND])
    distance = np.sqrt(np.mean((templates[:, None] - templates[None]) ** 2, axis=2))
    np.fill_diagonal(distance, np.inf)
    return distance.min(axis=1)


def frames_per_second(seconds: float, seed: int, repeat: int) -> tuple[float, float, int]:
    """Frames per second of recognition alone and of CSV text to proposal (parse, map to
    joints, recognise), one core, on a stream of `seconds` at 120 Hz with 3 deg noise."""
    templates = stored_templates(JOINT_NAMES)
    rng = np.random.default_rng(seed)
    held = [OPEN_HAND] + [int(g) for g in rng.integers(0, OPEN_HAND, int(seconds / 2.5))]
    stream = synthetic_stream(templates, np.array([*held, OPEN_HAND]), np.zeros(len(JOINT_NAMES)),
                              StreamSpec(rate_hz=120.0, noise=math.radians(3.0)), rng)
    text = ("t," + ",".join(JOINT_NAMES) + "\n" + "\n".join(
        f"{t:.4f}," + ",".join(f"{a:.5f}" for a in q)
        for t, q in zip(stream.times, stream.angles, strict=True))).encode()
    used = [JOINT_NAMES.index(j) for j in RECOGNISED_JOINTS]
    chosen = candidates(RECOGNISED_JOINTS)

    def model() -> object:
        return recognise(stream.times, stream.angles[:, used], chosen, OPEN_HAND, SEGMENTATION)

    def whole() -> object:
        joints = glove_streams.to_joints(glove_streams.parse_csv(text), GloveMapping())
        picked = [joints.joints.index(j) for j in RECOGNISED_JOINTS]
        return recognise(joints.times, joints.angles[:, picked], chosen, OPEN_HAND,
                         SEGMENTATION)

    frames = len(stream.times)
    return (frames / best_time(model, repeat=repeat), frames / best_time(whole, repeat=repeat),
            frames)


def threshold(levels: list[Level], swept: str = "noise_deg") -> tuple[float | None, float | None]:
    """The highest value of `swept` up to which exact match stays >= TARGET at every level
    measured, and the first where it does not (None if none)."""
    passing, failing = None, None
    for level in sorted(levels, key=lambda x: getattr(x, swept)):
        if level.exact_match >= TARGET:
            passing = getattr(level, swept)
        else:
            failing = getattr(level, swept)
            break
    return passing, failing


def _table(levels: list[Level], swept: str) -> list[str]:
    """Rows of one sweep (`swept`: "noise_deg" or "offset_deg"), both templates side by side."""
    by = {(getattr(lv, swept), lv.templates): lv for lv in levels}
    heading = {"noise_deg": "noise (deg per joint and frame)",
               "offset_deg": "subject offset (deg per joint)"}[swept]
    lines = [f"| {heading} | segment accuracy | exact match, 3 grasps (95 % CI) | calibrated: "
             "segment accuracy | calibrated: exact match (95 % CI) |", "|---|---|---|---|---|"]
    for value in sorted({getattr(lv, swept) for lv in levels}):
        cells = [f"{value:g}"]
        for templates in ("postures", "subject"):
            lv = by[value, templates]
            failed = (f", {lv.calibrations_failed} of {lv.streams // STREAMS_PER_SUBJECT} "
                      "calibrations failed") if lv.calibrations_failed else ""
            cells += [f"{lv.segment_accuracy:.3f}",
                      f"{lv.exact_match:.3f} ({lv.exact_low:.2f}-{lv.exact_high:.2f}){failed}"]
        lines.append("| " + " | ".join(cells) + " |")
    for templates in ("postures", "subject"):
        passing, failing = threshold([lv for lv in levels if lv.templates == templates], swept)
        lines.append(f"\n{templates}: exact match >= {TARGET:.0%} up to {passing} deg"
                     + (f", below it at {failing:g} deg" if failing is not None else ""))
    return lines


def markdown(found: Findings) -> str:
    """The tables of docs/glove.md."""
    streams = found.noise_levels[0].streams
    lines = [f"Against the noise, subject offset {OFFSET_DEG:g} deg per joint:", "",
             *_table(found.noise_levels, "noise_deg"), "",
             f"Against the subject offset, noise {NOISE_DEG:g} deg:", "",
             *_table(found.offset_levels, "offset_deg"), "",
             f"{streams} streams per cell ({STREAMS_PER_SUBJECT} per simulated subject, whose "
             "glove offset, frame rate and calibration they share), "
             f"{DROP_RATE:.0%} of frames dropped, "
             f"{RATES_HZ[0]:g}-{RATES_HZ[1]:g} Hz."]
    counts = found.confusion
    held = int(counts.sum())
    wrong = held - int(np.trace(counts[:, :OPEN_HAND]))
    lines += ["", f"Confusions at noise {NOISE_DEG:g} deg and offset "
              f"{found.confusion_offset:g} deg ({held} single-grasp streams, stored "
              f"postures): {wrong} wrong or missed "
              f"({counts[:, OPEN_HAND].sum()} missed). Pairs confused most:", "",
              "| grasps | confused | rate | posture distance (RMS deg) | differ most in (deg) |",
              "|---|---|---|---|---|"]
    for pair in found.pairs:
        a, b = pair["grasps"]
        lines.append(f"| {a} {pair['names'][0]} / {b} {pair['names'][1]} | {pair['confused']} "
                     f"| {pair['rate']:.3f} | {pair['rms_deg']:.1f} | "
                     f"{', '.join(pair['differ_in'])} |")
    errors = 1 - np.diag(counts[:, :OPEN_HAND]) / np.maximum(counts.sum(axis=1), 1)
    near = found.nearest_rms_deg <= LOOK_ALIKE_DEG
    look_alikes = (
        f"The {near.sum()} grasps whose nearest other posture lies within {LOOK_ALIKE_DEG:g} "
        f"deg RMS are recognised wrongly {errors[near].mean():.1%} of the time, the other "
        f"{(~near).sum()} {errors[~near].mean():.1%}"
        if near.any() else
        f"No posture lies within {LOOK_ALIKE_DEG:g} deg RMS of another; the 33 are recognised "
        f"wrongly {errors.mean():.1%} of the time"
    )
    lines += ["", f"{look_alikes} (correlation of error and nearest-posture distance "
              f"{np.corrcoef(found.nearest_rms_deg, errors)[0, 1]:+.2f})."]
    model, whole, frames = found.speed
    lines += ["", f"Speed, one core, {frames} frames at 120 Hz: recognition {model:,.0f} frames/s"
              f", CSV to proposal {whole:,.0f} frames/s ({whole / 120:,.0f} x real time)."]
    return "\n".join(lines)


@dataclass(frozen=True, slots=True)
class Findings:
    """Everything the section measures."""

    noise_levels: list[Level]
    offset_levels: list[Level]
    confusion_offset: float
    confusion: NDArray[np.int64]
    pairs: list[dict[str, object]]
    nearest_rms_deg: NDArray[np.float64]
    speed: tuple[float, float, int]


def measure(quick: bool) -> Findings:
    """Every figure of the section."""
    noises = (0.0, 5.0, 10.0, 15.0, 20.0) if quick else (
        0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0, 25.0)
    offsets = (0.0, 5.0, 10.0) if quick else (0.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0)
    streams = 60 if quick else 300
    noise_levels = [accuracy(noise, OFFSET_DEG, streams, seed=int(noise * 10) + 1, calibrate=c)
                    for c in (False, True) for noise in noises]
    offset_levels = [accuracy(NOISE_DEG, offset, streams, seed=int(offset * 10) + 2, calibrate=c)
                     for c in (False, True) for offset in offsets]
    counts = confusion(NOISE_DEG, CONFUSION_OFFSET_DEG, per_grasp=10 if quick else 60, seed=7)
    return Findings(noise_levels=noise_levels, offset_levels=offset_levels,
                    confusion_offset=CONFUSION_OFFSET_DEG, confusion=counts,
                    pairs=confused_pairs(counts, top=10), nearest_rms_deg=nearest_neighbour_rms(),
                    speed=frames_per_second(30.0 if quick else 120.0, seed=3,
                                            repeat=2 if quick else 5))


def run(report: Report, *, quick: bool) -> None:
    """Measure, print the tables of docs/glove.md, add the figures and series to the report."""
    found = measure(quick)
    model, whole, frames = found.speed
    table = markdown(found)
    print(table, flush=True)
    report.series["glove"] = asdict(found) | {"markdown": table}
    report.add(Figure(SECTION, "CSV to proposal, 120 Hz real time as baseline", whole, 120.0,
                      "frames/s", whole / 120.0, 100.0,
                      f"one core, {frames} frames, 3 deg noise; recognition alone "
                      f"{model:,.0f} frames/s"))
    for templates in ("postures", "subject"):
        passing, _ = threshold([lv for lv in found.noise_levels if lv.templates == templates])
        report.add(Figure(SECTION, f"noise for exact match >= 95 %, {templates}",
                          -1.0 if passing is None else passing, None, "deg", None, None,
                          f"3-grasp streams, offset {OFFSET_DEG:g} deg; -1: not even at 0"))


def main(argv: list[str] | None = None) -> int:
    """Run the section alone and write glove.md, glove.json and glove_confusion.png."""
    parser = argparse.ArgumentParser(prog="python -m bench.glove", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="fewer streams and noise levels")
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent / "results")
    args = parser.parse_args(argv)
    began = time.perf_counter()
    found = measure(args.quick)
    table = markdown(found)
    print(table)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "glove.md").write_text(table + "\n")
    (args.out / "glove.json").write_text(json.dumps(asdict(found), indent=1, default=_plain)
                                         + "\n")
    _plot(found.confusion, found.confusion_offset, args.out / "glove_confusion.png")
    print(f"wrote {args.out}/glove.md, glove.json, glove_confusion.png "
          f"({time.perf_counter() - began:.0f} s)")
    return 0


def _plain(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(type(value).__name__)


def _plot(counts: NDArray[np.int64], offset_deg: float, path: Path) -> None:
    """The confusion matrix as a PNG (rows held, columns proposed, the last column missed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(9, 8))
    shares = counts / np.maximum(counts.sum(axis=1, keepdims=True), 1)
    axis.imshow(shares, cmap="Blues", vmin=0, vmax=1)
    labels = [str(g) for g in GRASP_IDS]
    axis.set_xticks(range(OPEN_HAND + 1), [*labels, "none"], fontsize=6, rotation=90)
    axis.set_yticks(range(OPEN_HAND), labels, fontsize=6)
    axis.set_xlabel("proposed grasp")
    axis.set_ylabel("held grasp")
    axis.set_title(f"glove recognition, {NOISE_DEG:g} deg noise, {offset_deg:g} deg offset, "
                   "stored postures")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


if __name__ == "__main__":
    raise SystemExit(main())
