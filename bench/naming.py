#!/usr/bin/env python3
"""Naming benchmark: the kind each clip is given (``bs_segment.kinds``) against its human label,
on the CMU takes of subject 86 and on the Human3.6M performers, in one run.

Run from the repository root::

    python bench/naming.py                    # everything available
    python bench/naming.py --sets cmu --json out/naming.json

Two readings of every take:

``true cuts``  ``bs_segment.segment(motion, cuts=<the label changes>)``: each true clip's kind
               against its label;
``default``    ``bs_segment.segment(motion)``: each of the default's own clips against the label
               covering most of its frames.

A label accepts the kinds of :data:`LABEL_KINDS` (printed with the results; a label may accept
two). A clip is *named* when it gets a kind, *right* when the kind is accepted by its label;
``named`` and ``right`` are shares of all clips, ``precision`` is right / named. Per kind: how
often it was given and how often right. The kinds come from physics alone (``kinds/__init__.py``):
nothing here is fitted, the labels only judge. The Human3.6M files are research-licensed: read
from ``<shared>`` (``$BSSEG_SHARED`` or ``../shared``), never copied.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
for _p in (REPO, REPO / "bench"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

import bs_segment as bs  # noqa: E402
from bs_segment.kinds import KINDS  # noqa: E402

from accuracy import CMU_TRIALS, Trial, cmu_dir, load_cmu_trial, table  # noqa: E402
from performers import h36m_dir, load_trials as load_performer_trials  # noqa: E402

#: Human label -> the kinds it accepts.
LABEL_KINDS = {
    # CMU subject 86 (ground-truth.txt)
    "walk": ("walk",), "run": ("run",), "jump": ("jump",), "punch": ("arms",), "leg_kick": ("legs",),
    "look_around": ("stand", "turn"), "clap": ("arms", "stand"), "stand_and_clap": ("arms", "stand"),
    "sit": ("sit",), "stand_in_inclined_position": ("bend", "stand"), "both_arms_rotation": ("arms",),
    "right_arm_rotation": ("arms",), "left_arm_rotation": ("arms",),
    # Human3.6M labels8
    "standing": ("stand", "arms"), "walking": ("walk", "turn"), "sitting down": ("sit_down",),
    "standing up": ("stand_up",), "sitting chair": ("sit",), "sitting floor": ("sit", "lie"),
    "sitting midway": ("sit", "crouch"), "leaning down": ("bend", "crouch"),
}


def label_changes(labels):
    """0-based rows where the label changes: the true cuts."""
    labels = np.asarray(labels)
    return [int(i) for i in np.nonzero(labels[1:] != labels[:-1])[0] + 1]


def judged_clips(result, trial):
    """``[(label, kind), ...]`` of every clip of ``result``: the label covering most of its frames."""
    out = []
    for s in result.segments:
        ids, counts = np.unique(trial.labels[s.start:s.end + 1], return_counts=True)
        out.append((trial.label_names[int(ids[np.argmax(counts)])], s.kind))
    return out


def load_sets(sets):
    """``{set name: [Trial, ...]}`` of what is available."""
    out, missing = {}, []
    if "cmu" in sets:
        if (cmu_dir() / "ground-truth.txt").is_file():
            out["CMU 86"] = [load_cmu_trial(n) for n in CMU_TRIALS]
        else:
            missing.append(f"CMU: {cmu_dir()} not found")
    if "h36m" in sets:
        folder = h36m_dir(cmu_dir().parents[1])
        if (folder / "labels8.csv").is_file():
            out["Human3.6M"] = load_performer_trials(folder, Trial)
        else:
            missing.append(f"Human3.6M: {folder} not found")
    return out, missing


def summarise(pairs):
    """Shares of named and right clips, precision, and per kind ``{kind: [given, right]}``."""
    n = len(pairs)
    named = [(lab, k) for lab, k in pairs if k is not None]
    right = [(lab, k) for lab, k in named if k in LABEL_KINDS.get(lab, ())]
    per = {}
    for lab, k in named:
        per.setdefault(k, [0, 0])
        per[k][0] += 1
        per[k][1] += k in LABEL_KINDS.get(lab, ())
    return {"clips": n, "named": len(named) / n if n else 0.0, "right": len(right) / n if n else 0.0,
            "precision": len(right) / len(named) if named else 0.0, "unnamed": 1 - len(named) / n if n else 0.0,
            "per_kind": per}


def confusion(pairs):
    """``{label: {kind or "-": count}}``."""
    out = {}
    for lab, k in pairs:
        row = out.setdefault(lab, {})
        row[k or "-"] = row.get(k or "-", 0) + 1
    return out


def render(results):
    lines = ["Label -> accepted kinds", ""]
    lines.append(table([[lab, ", ".join(ks)] for lab, ks in LABEL_KINDS.items()], ["label", "accepts"], set()))
    lines += ["", "Clips given an accepted kind (right), a kind at all (named), and right / named (precision)", ""]
    rows = []
    for (name, reading), res in results.items():
        s = res["summary"]
        rows.append([name, reading, str(s["clips"]), f"{s['named']:.2f}", f"{s['right']:.2f}", f"{s['precision']:.2f}",
                     f"{s['unnamed']:.2f}"])
    lines.append(table(rows, ["data", "cuts", "clips", "named", "right", "precision", "unnamed"], {2, 3, 4, 5, 6}))
    lines += ["", "Per kind: given / right", ""]
    keys = list(results)
    rows = []
    for k in KINDS:
        cells = []
        for key in keys:
            g, r = results[key]["summary"]["per_kind"].get(k, [0, 0])
            cells.append(f"{g} / {r}" if g else "-")
        rows.append([k] + cells)
    lines.append(table(rows, ["kind"] + [f"{a}, {b}" for a, b in keys], set(range(1, len(keys) + 1))))
    for key in keys:
        lines += ["", f"Label -> kinds given ({key[0]}, {key[1]})", ""]
        conf = results[key]["confusion"]
        lines.append(table([[lab, ", ".join(f"{k} {c}" for k, c in sorted(row.items(), key=lambda kv: -kv[1]))]
                            for lab, row in conf.items()], ["label", "kinds given"], set()))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sets", default="cmu,h36m", help="comma separated: cmu, h36m")
    ap.add_argument("--readings", default="true,default", help="comma separated: true, default")
    ap.add_argument("--json", metavar="OUT", help="also write every number to this JSON file")
    args = ap.parse_args(argv)
    sets, missing = load_sets(set(args.sets.split(",")))
    for m in missing:
        print(f"skipped: {m}")
    readings = [r for r in ("true", "default") if r in args.readings.split(",")]
    results = {}
    t0 = time.perf_counter()
    for name, trials in sets.items():
        for reading in readings:
            pairs = []
            for trial in trials:
                cuts = label_changes(trial.labels) if reading == "true" else None
                result = bs.segment(trial.motion, cuts=cuts)
                pairs += judged_clips(result, trial)
            key = (name, "true cuts" if reading == "true" else "default")
            results[key] = {"summary": summarise(pairs), "confusion": confusion(pairs)}
    print(render(results))
    print(f"\n{time.perf_counter() - t0:.0f} s")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({f"{a} / {b}": v for (a, b), v in results.items()}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
