"""Reading, importing and editing rows of ``bench/speed.py``.

Run through ``bench/speed.py`` (``--read-takes``, ``--read-frames``, ``--edit-take``). Each
child process times, in turn and ``--read-repeat`` times, on the same AMC file:

* ``reference``: read the bytes, blank the bone names (a regular expression: every word
  that starts with a letter), ``np.array(body.split(), float)``: the numbers parsed by numpy
  with no check of the file's structure (issue 24's reference);
* ``numpy only``: ``np.array(text.split(), float)`` on the numbers alone (the text with the
  names blanked, made before the clock starts): numpy's own parse, the floor;
* ``read_motion``: ``bs_segment.read_motion(amc, asf=asf)``;
* ``import``: ``bpy.ops.bsseg.import_acclaim(filepath=amc, asf_filepath=asf)`` in an empty
  file (armature, action, one key per frame on every channel; the empty file is made before
  the clock starts), when the child runs in Blender.

and keeps the best of each (and the CPU seconds of that run). The edit rows (``--edit-take``,
pip ``bpy``) import the take once, then ``--read-repeat`` times run Segment Behaviours,
More Cuts and Fewer Cuts (one step along the stored path and back: Segment's cuts again),
Update from Markers (the cuts unchanged), Merge Behaviours (behaviour 2 into 1) and Split
Behaviour (the first clip of a behaviour with two or more), each timed.

``write_long_amc`` makes the generated take: a CMU take's frames repeated in order and
numbered from 1, its header kept.
"""

from __future__ import annotations

import json
import re
import sys
import time
from pathlib import Path

import numpy as np

#: a frame-number line (the reference's body starts at the first)
FIRST_FRAME = re.compile(rb"(?m)^[ \t]*[0-9]+[ \t\r]*$")
#: the reference's bone names: every word that starts with a letter
NAMES = re.compile(rb"[A-Za-z_][A-Za-z0-9_]*")
ROWS = ("reference", "numpy only", "read_motion", "import")
EDITS = ("Segment", "More Cuts", "Fewer Cuts", "Update from Markers", "Merge", "Split")


def reference_parse(path):
    """The reference: read the bytes, blank the bone names, ``np.array(body.split(), float)``."""
    with open(path, "rb") as fh:
        data = fh.read()
    body = data[FIRST_FRAME.search(data).start():]
    return np.array(NAMES.sub(b" ", body).split(), dtype=np.float64)


def numbers_text(path):
    """The reference's text before its parse: the body with the names blanked."""
    with open(path, "rb") as fh:
        data = fh.read()
    return NAMES.sub(b" ", data[FIRST_FRAME.search(data).start():])


def write_long_amc(src, n_frames, out):
    """``out``: an AMC of ``n_frames`` frames, ``src``'s frames repeated in order and
    numbered from 1, ``src``'s header kept."""
    data = Path(src).read_bytes().replace(b"\r\n", b"\n")
    first = FIRST_FRAME.search(data)
    frames = re.split(rb"(?m)^[ \t]*[0-9]+[ \t]*\n", data[first.start():])[1:]
    with open(out, "wb") as fh:
        fh.write(data[:first.start()])
        for i in range(n_frames):
            fh.write(b"%d\n" % (i + 1))
            fh.write(frames[i % len(frames)])
    return out


def _timed(fn):
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0, time.process_time() - c0


def _best(runs):
    wall, cpu = min(runs)
    return {"s": wall, "cpu_s": cpu, "all_s": [w for w, _c in runs]}


def _register_extension(repo):
    """bpy.ops.bsseg.* in a pip-``bpy`` process: the repository registered as the extension
    package (in the real binary the extension is installed and enabled instead)."""
    import shutil
    import tempfile
    import bpy
    if hasattr(bpy.types, "BSSEG_OT_import_acclaim"):
        return
    import atexit
    pkg = Path(tempfile.mkdtemp(prefix="bs-speed-ext-"))
    (pkg / "behavior_string").symlink_to(repo)
    sys.path.insert(0, str(pkg))
    # the link stays until the process ends: the core imports its stages lazily, on first use
    atexit.register(shutil.rmtree, pkg, ignore_errors=True)
    import behavior_string
    behavior_string.register()


def run_child(spec, repo):
    """Inside the child: the rows of one take (see the module docstring)."""
    import bs_segment as bs
    try:
        import bpy
    except ImportError:
        bpy = None
    if bpy is not None:
        _register_extension(repo)
    amc, asf, repeat = spec["amc"], spec["asf"], int(spec["repeat"])
    text = numbers_text(amc)
    runs = {row: [] for row in ROWS}
    for _ in range(repeat):
        ref, wall, cpu = _timed(lambda: reference_parse(amc))
        runs["reference"].append((wall, cpu))
        _, wall, cpu = _timed(lambda: np.array(text.split(), dtype=np.float64))
        runs["numpy only"].append((wall, cpu))
        motion, wall, cpu = _timed(lambda: bs.read_motion(amc, asf=asf))
        runs["read_motion"].append((wall, cpu))
        if bpy is not None:
            bpy.ops.wm.read_homefile(use_empty=True)
            status, wall, cpu = _timed(lambda: bpy.ops.bsseg.import_acclaim(filepath=amc, asf_filepath=asf))
            if status != {'FINISHED'}:
                raise RuntimeError(f"import_acclaim: {status}")
            runs["import"].append((wall, cpu))
    n = motion.n_frames
    table = ref.reshape(n, -1)
    columns = [motion.channels.index(c) for c in _file_channels(amc, motion.channels)]
    out = {
        "frames": n, "mb": Path(amc).stat().st_size / 1e6, "numpy": np.__version__, "python": sys.version.split()[0],
        "blender": bpy.app.version_string if bpy is not None else None,
        # the reference holds the frame numbers too: the same numbers?
        "same_numbers": bool(np.array_equal(table[:, 1:], motion.values[:, columns])
                             and np.array_equal(table[:, 0], motion.frame_start + np.arange(n))),
        "rows": {row: _best(r) for row, r in runs.items() if r},
    }
    if spec.get("edit") and bpy is not None:
        out["edits"] = _edit_rows(bpy, repeat)
    return out


def _file_channels(path, channels):
    """The motion's channel names in the order the file lists its values: its first frame's
    bone lines, each bone's channels in the skeleton's dof order."""
    with open(path, "rb") as fh:
        data = fh.read(1 << 16)
    first = FIRST_FRAME.search(data)
    bones = []
    for line in data[first.end():].splitlines()[1:]:
        words = line.split()
        if len(words) == 1 and words[0].isdigit():
            break
        bones.append(words[0].decode())
    return [c for b in bones for c in channels if c.startswith(b + ".")]


def _edit_rows(bpy, repeat):
    obj = bpy.context.view_layer.objects.active
    ops = bpy.ops.bsseg
    runs = {row: [] for row in EDITS}

    def summary():
        return json.loads(obj.animation_data.action["bs_segment_summary"])

    def run(row, op, **kw):
        status, wall, cpu = _timed(lambda: op(**kw))
        if status != {'FINISHED'}:
            raise RuntimeError(f"{row}: {status}")
        runs[row].append((wall, cpu))

    for _ in range(repeat):
        run("Segment", ops.segment_action)
        cuts = summary()["cuts"]
        run("More Cuts", ops.step_cuts, step=1)         # along the path Segment kept: no new analysis
        run("Fewer Cuts", ops.step_cuts, step=-1)
        if summary()["cuts"] != cuts:
            raise RuntimeError("More then Fewer Cuts did not come back to Segment's cuts")
        run("Update from Markers", ops.update_from_markers)
        if summary()["cuts"] != cuts:
            raise RuntimeError("Update from Markers changed the cuts of unchanged markers")
        behaviors = summary()["behaviors"]
        run("Merge", ops.merge_behaviors, other=str(behaviors[1]["number"]), into=behaviors[0]["number"])
        segs = summary()["segments"]
        i = next(k for k, s in enumerate(segs) if sum(t["behavior"] == s["behavior"] for t in segs) > 1)
        obj.bs_segment_clip_index = i
        run("Split", ops.split_behavior, index=i)
    return {"cuts": len(cuts), "behaviours": len(behaviors), "rows": {row: _best(r) for row, r in runs.items()}}


def print_tables(results, edits):
    """The reading table (every take, pip and binary) and the edit table."""
    if results:
        print("\nReading and importing an AMC take (best of the repeats in one process; x ref: that row's time "
              "over the reference's in the same process)")
        line = "-" * 112
        print(line)
        print(f"{'take':>22} {'frames':>8} {'MB':>6} {'where':>6} | " + " | ".join(f"{r:>17}" for r in ROWS)
              + " | same numbers")
        print(line)
        for r in results:
            if "error" in r:
                print(f"{r['take']:>22} {'':>8} {'':>6} {r['where']:>6} | ERROR: {r['error'][:70]}")
                continue
            ref = r["rows"]["reference"]["s"]
            cells = []
            for row in ROWS:
                got = r["rows"].get(row)
                cells.append(f"{got['s']:6.3f} s {got['s'] / ref:5.2f}x " if got else f"{'-':>17}")
            print(f"{r['take']:>22} {r['frames']:8,d} {r['mb']:6.1f} {r['where']:>6} | " + " | ".join(cells)
                  + f" | {'yes' if r['same_numbers'] else 'NO'}")
        print(line)
        for r in results:
            if "error" not in r:
                mbps = {row: r["mb"] / got["s"] for row, got in r["rows"].items()}
                print(f"  {r['take']} {r['where']} (numpy {r['numpy']}"
                      + (f", Blender {r['blender']}" if r.get("blender") else "") + "): "
                      + ", ".join(f"{row} {v:.0f} MB/s" for row, v in mbps.items())
                      + "; every run (s): " + "; ".join(f"{row} " + ", ".join(f"{s:.3f}" for s in got["all_s"])
                                                         for row, got in r["rows"].items()))
                goals = {"read_motion": 1.0, "import": 2.0}
                for row, goal in goals.items():
                    if row in r["rows"]:
                        x = r["rows"][row]["s"] / r["rows"]["reference"]["s"]
                        print(f"  target: {row} within {goal:g}x of the reference: {x:.2f}x: "
                              f"{'met' if x <= goal else 'NOT met'}")
    if edits:
        if "error" in edits:
            print(f"\nEdits: ERROR: {edits['error']}")
            return
        seg = edits["rows"]["Segment"]["s"]
        print(f"\nEditing {edits['take']} imported (pip bpy {edits['blender']}; {edits['cuts']} cuts, "
              f"{edits['behaviours']} behaviours; best of the repeats; x Segment: over Segment's time)")
        for row in EDITS:
            got = edits["rows"][row]
            print(f"  {row:>20}: {got['s']:6.3f} s (CPU {got['cpu_s']:.3f} s) {got['s'] / seg:5.2f}x Segment"
                  f"{'' if row == 'Segment' else ('  faster than Segment' if got['s'] < seg else '  NOT faster')}"
                  f"; every run: {', '.join(f'{s:.3f}' for s in got['all_s'])}")
