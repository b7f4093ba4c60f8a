"""The extension in a real Blender window (Xvfb, Mesa's software OpenGL): every panel draws.

The real binary (Debian 13's Blender 4.3, see scripts/setup_blender_binary.sh) starts with a
window on an Xvfb screen and runs tests/binary/blender_scripts/window_session.py, which
drives the UI the way a user does: the import dialog, File > Import of a take, Segment from
the sidebar (modal: cancelled with Esc, then run to the end), a click in the clip list, Copy,
a rename, a moved marker and Update from Markers, the preview toggle, the Action editor with
its pose markers, no armature and no segmentation. Every draw of the extension's panels and
clip list is counted and any Python error from them fails the test.

No Xvfb/ImageMagick in the root: skipped with the reason, except under CI=true (fails).
The take is CMU 86_01 when ../shared/data/cmu86 holds it, else a generated 30 s take
written as ASF/AMC.
"""
from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import pytest

from bsseg_binary_harness import EXT_MODULE, HERE, REPO, unavailable
from test_real_blender import extension_zip, installed  # noqa: F401  (shared session fixtures)

SHARED_CMU = Path(os.environ.get("BSSEG_CMU86_DIR", REPO.parent / "shared" / "data" / "cmu86"))


@pytest.fixture(scope="module")
def session(blender, installed):  # noqa: F811
    why = blender.gui_missing()
    if why:
        unavailable(why)
    folder = installed.folder
    data = folder / "window-data"
    data.mkdir(exist_ok=True)
    if (SHARED_CMU / "86_01.amc").is_file():
        asf, amc = data / "86.asf", data / "86_01.amc"
        shutil.copy2(SHARED_CMU / "86.asf", asf)
        shutil.copy2(SHARED_CMU / "86_01.amc", amc)
        step = 4                                 # 30 fps: the same UI, a quarter of the work
    else:
        from bs_segment.synthetic import write_synthetic_library
        (amc, _truth), = write_synthetic_library(data, n_takes=1, seconds=30.0)
        amc, asf, step = Path(amc), data / "90.asf", 1
    script = folder / "window_session.py"
    shutil.copy2(HERE / "blender_scripts" / "window_session.py", script)
    args = ["--factory-startup", "--enable-event-simulate", "--addons", EXT_MODULE,
            "--python-exit-code", "17", "--python", blender.inner(script), "--",
            "--asf", blender.inner(asf), "--amc", blender.inner(amc), "--out", blender.inner(folder),
            "--frame-step", str(step)]
    r = blender.run_windowed(args, profile=installed.profile)
    logs = [ln for ln in r.stdout.splitlines() if ln.startswith("BSSEG_WINDOW ")]
    assert logs, f"the window session printed no result\n{r.describe()}"
    return r, json.loads(logs[-1][len("BSSEG_WINDOW "):])


def test_every_panel_draws_without_a_python_error(session):
    r, log = session
    assert r.returncode == 0, r.describe()
    assert log["errors"] == [], "\n".join(log["errors"])
    text = r.stdout + r.stderr
    ours = [m.group(0) for m in re.finditer(r"Traceback[\s\S]{0,2000}?behavior_string[^\n]*", text)]
    assert not ours, "Python errors from the extension:\n" + "\n\n".join(ours)
    drawn = log["drawn"]
    for editor in ("nla", "dopesheet"):
        for panel in ("segment", "expert", "results"):
            assert drawn.get(f"BSSEG_PT_{editor}_{panel}.draw", 0) > 0, (editor, panel, drawn)
    assert drawn.get("BSSEG_UL_clips.draw_item", 0) > 0, drawn
    assert drawn.get("BSSEG_OT_import_acclaim.draw", 0) > 0, drawn      # the import dialog
    assert [s["step"] for s in log["steps"]][-1] == "done", log["steps"]


def test_segment_is_modal_in_a_window_and_esc_cancels(session):
    _r, log = session
    c = log["checks"]
    assert c["modal_started"] == [["RUNNING_MODAL"]] * 3, c             # segment, cancel; segment; update
    assert c["cancel_wrote_nothing"] and c["running_after_esc"] == 0, c
    assert set(c["modal_seconds"]) == {"segment", "update"}, c


def test_importer_frames_the_take_and_the_clip_list_works(session):
    _r, log = session
    c = log["checks"]
    first, last, p0, p1 = c["scene_range"]
    assert first == p0 and last == p1 and last > first + 100, c["scene_range"]
    assert c["clicked_clip"][0] == c["clicked_clip"][1], c              # the click jumped to the clip
    assert c["copied"], "Copy did not put the Behavior String on the clipboard"
    before, after = c["updated_cuts"]
    assert after[:-1] == before[:-1] and after[-1] != before[-1], c["updated_cuts"]   # the moved marker's cut
    assert c["renamed"][0] == "Walk", c["renamed"]
    assert c["undo_redo_cuts"] == [before, after], c["undo_redo_cuts"]      # Update from Markers: one undo step
