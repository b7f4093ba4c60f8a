"""The extension in a real `blender --background` binary (Debian 13's Blender 4.3, or a native one).

1. The zip built by scripts/build_extension.py is installed into a fresh, temporary user
   profile with Blender's own `blender --command extension install-file -r user_default --enable`.
2. The batch command runs as pipelines run it:
   `blender -b --factory-startup --addons bl_ext.user_default.behavior_string scene.blend -c bs_segment ...`
   (--factory-startup ignores the profile's enabled extensions, --addons enables ours for the run)
   on a .blend the binary itself generates, with known behaviour changes, and on CMU 86_01.
3. A second binary run reads the saved .blend back (markers, NLA, stored results) as JSON.
4. Bad input: non-zero exit status and a one-line message; nothing written.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from bsseg_binary_harness import EXT_ID, EXT_MODULE, HERE, REPO, binary_builder

SCRIPTS = HERE / "blender_scripts"
SHARED_CMU = Path(os.environ.get("BSSEG_CMU86_DIR", REPO.parent / "shared" / "data" / "cmu86"))
LAYOUT = "A:300,B:240,C:240,A:300"      # behaviours and lengths (frames at 30 fps)
CUT_TOLERANCE = 15                      # frames (0.5 s): a true cut must have a reported cut this close


# --- fixtures ------------------------------------------------------------------------------------

def _python_with_bpy() -> list[str]:
    """Pythons that can run scripts/build_extension.py without --builder (they hold the pip bpy)."""
    cands = [sys.executable, REPO / ".venv-bpy50" / "bin" / "python", REPO / ".venv-bpy42" / "bin" / "python"]
    out = []
    for c in cands:
        c = str(c)
        if os.path.exists(c) and subprocess.run(
                [c, "-c", "import importlib.util as u, sys; sys.exit(u.find_spec('bpy') is None)"],
                capture_output=True, check=False).returncode == 0:
            out.append(c)
    return out


@pytest.fixture(scope="session")
def extension_zip(blender, tmp_path_factory) -> Path:
    """The installable zip: $BSSEG_EXTENSION_ZIP, or built now by scripts/build_extension.py."""
    given = os.environ.get("BSSEG_EXTENSION_ZIP")
    if given:
        assert Path(given).is_file(), f"BSSEG_EXTENSION_ZIP={given} does not exist"
        return Path(given)
    script = REPO / "scripts" / "build_extension.py"
    if not script.is_file():
        pytest.fail("scripts/build_extension.py is missing: cannot build the extension zip", pytrace=False)
    out_dir = tmp_path_factory.mktemp("dist")
    pythons = _python_with_bpy()
    if pythons:
        cmd = [pythons[0], str(script), "--output-dir", str(out_dir)]
    else:   # no pip bpy around: use the builder that ships with the binary under test
        builder = binary_builder(blender)
        assert builder, "no python with bpy and no blender_ext.py in the binary: cannot build the zip"
        cmd = [sys.executable, str(script), "--output-dir", str(out_dir), "--builder", builder]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, check=False)
    assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{proc.stdout}\n{proc.stderr}"
    zips = sorted(out_dir.glob(f"{EXT_ID}-*.zip"))
    assert len(zips) == 1, f"expected one {EXT_ID}-*.zip in {out_dir}, got {zips}\n{proc.stdout}"
    return zips[0]


class Installed:
    """A fresh user profile with the extension installed by `blender --command extension install-file`."""

    def __init__(self, blender, folder: Path, zip_path: Path, result):
        self.blender = blender
        self.folder = folder
        self.profile = folder / "profile"
        self.zip = zip_path
        self.install = result

    @property
    def package_dir(self) -> Path:
        return self.profile / "resources" / "extensions" / "user_default" / EXT_ID

    def run(self, args, *, extension=True):
        """`blender -b --factory-startup [--addons EXT] ARGS` in this profile."""
        pre = ["-b", "--factory-startup"] + (["--addons", EXT_MODULE] if extension else [])
        r = self.blender.run(pre + list(args), profile=self.profile)
        if extension:
            assert "Add-on not loaded" not in r.stdout + r.stderr, f"the extension did not load\n{r.describe()}"
        return r

    def python(self, script: str, args, *, blend: Path | None = None, extension=False):
        return self.blender.python(self._copy_script(script), [str(a) for a in args], profile=self.profile,
                                   blend=blend, extension=extension)

    def _copy_script(self, name: str) -> Path:
        dst = self.folder / "scripts"
        dst.mkdir(exist_ok=True)
        for f in SCRIPTS.glob("*.py"):
            shutil.copy2(f, dst / f.name)
        return dst / name


@pytest.fixture(scope="session")
def installed(blender, extension_zip, request) -> Installed:
    folder = blender.new_workdir("profile")
    (folder / "profile").mkdir()
    zip_in = folder / extension_zip.name
    shutil.copy2(extension_zip, zip_in)
    r = blender.run(["-b", "--factory-startup", "--command", "extension", "install-file",
                     "-r", "user_default", "--enable", blender.inner(zip_in)], profile=folder / "profile")
    if r.returncode != 0:
        pytest.fail(f"installing {extension_zip.name} into a fresh profile failed\n{r.describe()}", pytrace=False)
    yield Installed(blender, folder, zip_in, r)
    if request.session.testsfailed:
        print(f"\nkept the real-binary work folder for inspection: {folder}", file=sys.stderr)
    else:
        shutil.rmtree(folder, ignore_errors=True)


def _sha256(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _error_lines(r) -> list[str]:
    return [ln for ln in r.stderr.splitlines() if ln.startswith("bs_segment:")]


def _assert_bad_input(r, *mentions):
    """Non-zero exit, exactly one `bs_segment: error: ...` line naming the problem, no traceback."""
    assert r.returncode == 2, f"expected exit status 2 (bad input)\n{r.describe()}"
    lines = _error_lines(r)
    assert len(lines) == 1 and lines[0].startswith("bs_segment: error: "), \
        f"expected one 'bs_segment: error:' line on stderr\n{r.describe()}"
    for m in mentions:
        assert m in lines[0], f"the message should mention {m!r}: {lines[0]!r}"
    assert "Traceback" not in r.stdout + r.stderr, r.describe()


def _frames_of_behaviour(segments):
    """frame -> behaviour id, from the report's segments (inclusive ends)."""
    out = {}
    for s in segments:
        for f in range(int(s["start"]), int(s["end"]) + 1):
            assert f not in out, f"frame {f} is in two segments"
            out[f] = s["behavior"]
    return out


def _stored_report(action_props):
    """The core report stored on the action (whichever property holds it)."""
    for v in action_props.values():
        if isinstance(v, str) and '"bs_segment.report/1"' in v:
            return json.loads(v)
    return None


# --- install ---------------------------------------------------------------------------------------

def test_zip_validates_with_this_blender(installed):
    r = installed.run(["--command", "extension", "validate", installed.blender.inner(installed.zip)],
                      extension=False)
    assert r.returncode == 0, r.describe()


def test_install_file_into_fresh_profile(installed):
    r = installed.install
    assert r.returncode == 0, r.describe()
    assert f'Installed "{EXT_ID}"' in r.stdout + r.stderr, r.describe()
    pkg = installed.package_dir
    assert (pkg / "blender_manifest.toml").is_file() and (pkg / "__init__.py").is_file(), \
        f"not installed under {pkg}: {sorted(p.name for p in pkg.parent.glob('*'))}"
    shipped = {str(p.relative_to(pkg)) for p in pkg.rglob("*") if "__pycache__" not in p.parts}
    assert not [p for p in shipped if p.startswith(("tests", "scripts", ".git", "bench"))], \
        f"dev files in the installed package: {sorted(shipped)}"
    assert any(p.startswith("bs_segment/") for p in shipped), f"the core is not bundled: {sorted(shipped)}"
    # --enable was stored in the profile's preferences: without --factory-startup it loads by itself.
    expr = "import bpy, json; print('BSSEG_PREFS ' + json.dumps(sorted(bpy.context.preferences.addons.keys())))"
    r2 = installed.blender.run(["-b", "--python-expr", expr], profile=installed.profile)
    assert r2.returncode == 0, r2.describe()
    assert EXT_MODULE in r2.json_after("BSSEG_PREFS"), r2.describe()


def test_enable_registers_and_disable_unregisters(installed):
    r = installed.python("registration.py", [EXT_MODULE], extension=True)
    assert r.returncode == 0, r.describe()
    reg = r.json_after("BSSEG_REGISTRATION")
    assert reg["loaded_before"], reg      # --addons loads it (it is not added to the preferences)
    ops = reg["before"]["operators"]
    assert "bsseg.segment_action" in ops and "bsseg.clear_segmentation" in ops, ops
    spaces = {(p[0], p[2]) for p in reg["before"]["panels"]}
    assert ("NLA_EDITOR", "Behavior") in spaces and ("DOPESHEET_EDITOR", "Behavior") in spaces, reg["before"]
    assert not reg["enabled_after"] and not reg["loaded_after"], reg
    assert reg["after"] == {"operators": [], "panels": [], "other": []}, f"left registered: {reg['after']}"


def test_batch_command_is_registered(installed):
    r = installed.run(["-c", "bs_segment", "--help"])
    assert r.returncode == 0, r.describe()
    assert "usage:" in r.stdout and "--json" in r.stdout and "--armature" in r.stdout, r.describe()


# --- batch on a generated .blend ---------------------------------------------------------------

class Segmented:
    pass


@pytest.fixture(scope="module")
def segmented(installed) -> Segmented:
    """Generate scene.blend in the binary, run the batch command with --json --save, read it back."""
    s = Segmented()
    s.dir = installed.folder / "generated"
    s.dir.mkdir(exist_ok=True)
    s.blend = s.dir / "scene.blend"
    s.truth_path = s.dir / "truth.json"
    inner = installed.blender.inner
    r = installed.python("make_scene.py", [inner(s.blend), inner(s.truth_path), LAYOUT])
    assert r.returncode == 0, f"could not generate the scene\n{r.describe()}"
    s.truth = json.loads(s.truth_path.read_text())
    s.original = s.dir / "scene-original.blend"
    shutil.copy2(s.blend, s.original)

    s.report_path = s.dir / "out.json"
    s.batch = installed.run([inner(s.blend), "-c", "bs_segment", "--json", inner(s.report_path), "--save"])
    assert s.batch.returncode == 0, s.batch.describe()
    s.report = json.loads(s.report_path.read_text())
    rb = installed.python("readback.py", [inner(s.dir / "readback.json")], blend=s.blend)
    assert rb.returncode == 0, rb.describe()
    s.readback = json.loads((s.dir / "readback.json").read_text())
    rb0 = installed.python("readback.py", [inner(s.dir / "readback-original.json")], blend=s.original)
    assert rb0.returncode == 0, rb0.describe()
    s.readback_original = json.loads((s.dir / "readback-original.json").read_text())
    return s


def _entry(s):
    entries = s.report["armatures"]
    assert [e["armature"] for e in entries] == ["Rig"], entries
    return entries[0]


def test_batch_json_report(segmented):
    s = segmented
    assert s.report["schema"] == "bs_segment.blender_batch/1"
    e = _entry(s)
    rep = e["report"]
    assert rep["schema"] == "bs_segment.report/1"
    assert e["action"] == "Capture"
    assert (e["frame_start"], e["frame_end"]) == (s.truth["frame_start"], s.truth["frame_end"])
    assert rep["n_frames"] == s.truth["n_frames"] and rep["frame_start"] == s.truth["frame_start"]
    assert rep["fps"] == s.truth["fps"]
    # Every true behaviour change has a reported cut close to it.
    for cut in s.truth["cuts"]:
        near = [c for c in rep["cuts"] if abs(c - cut) <= CUT_TOLERANCE]
        assert near, (f"no reported cut within {CUT_TOLERANCE} frames of the true cut {cut}: cuts {rep['cuts']}, "
                      f"segments {[(g['start'], g['end'], g['word']) for g in rep['segments']]}, "
                      f"string {rep['behavior_string'][:160]}")
    # Segments tile the action; the behaviour id is constant inside each true segment (away from
    # its ends), the same for the two walk segments and different between different behaviours.
    by_frame = _frames_of_behaviour(rep["segments"])
    assert sorted(by_frame) == list(range(s.truth["frame_start"], s.truth["frame_end"] + 1))
    ids = {}
    for letter, start, end in s.truth["segments"]:
        inner_ids = {by_frame[f] for f in range(start + CUT_TOLERANCE, end - CUT_TOLERANCE + 1)}
        assert len(inner_ids) == 1, f"true segment {letter} {start}-{end} has behaviours {inner_ids}"
        ids.setdefault(letter, set()).update(inner_ids)
    assert all(len(v) == 1 for v in ids.values()), f"a behaviour got several ids: {ids}"
    assert len({next(iter(v)) for v in ids.values()}) == len(ids), f"behaviours share an id: {ids}"
    assert len(rep["behaviors"]) == len(ids), rep["behaviors"]
    # The summary line on stdout names the armature.
    assert "Rig (Capture):" in s.batch.stdout, s.batch.describe()


def test_saved_markers_at_the_reported_cuts(segmented):
    s = segmented
    rep = _entry(s)["report"]
    markers = s.readback["scene"]["markers"]
    ours = [m for m in markers if m[0] != "user mark"]
    assert sorted(f for _, f in ours) == sorted(rep["cuts"]), (ours, rep["cuts"])
    assert ["user mark", 6] in markers, "the user's own timeline marker is gone"
    # Same behaviour starting -> same marker name; different behaviours -> different names.
    starts = {int(seg["start"]): seg["behavior"] for seg in rep["segments"]}
    names_by_beh = {}
    for name, frame in ours:
        names_by_beh.setdefault(starts[frame], set()).add(name)
    assert all(len(n) == 1 for n in names_by_beh.values()), names_by_beh
    assert len({next(iter(n)) for n in names_by_beh.values()}) == len(names_by_beh), names_by_beh
    pose = s.readback["actions"]["Capture"]["pose_markers"]
    assert sorted(f for n, f in pose if n != "user pose") == sorted(rep["cuts"]), pose
    assert ["user pose", 8] in pose, "the user's own pose marker is gone"


def test_saved_nla_tracks_one_strip_per_clip(segmented):
    s = segmented
    rep = _entry(s)["report"]
    rig = s.readback["objects"]["Rig"]
    assert rig["action"] == "Capture", "the source action must stay assigned"
    tracks = rig["tracks"]
    user = [t for t in tracks if t["name"] == "User Track"]
    assert len(user) == 1 and [st["name"] for st in user[0]["strips"]] == ["User Strip"], tracks
    ours = [t for t in tracks if t["name"] != "User Track"]
    assert len(ours) == len(rep["behaviors"]), [t["name"] for t in ours]
    assert [t["name"] for t in ours] == [b["name"] for b in rep["behaviors"]]   # named as the report names them
    # Each track's strips are exactly the clips of one behaviour of the report.
    want = sorted(sorted((int(seg["start"]), int(seg["end"])) for seg in rep["segments"] if seg["behavior"] == b["id"])
                  for b in rep["behaviors"])
    got = []
    for t in ours:
        clips = []
        for st in t["strips"]:
            assert st["action"] == "Capture", st
            assert st["frame_start"] == st["action_frame_start"], f"strip not at its clip's own frames: {st}"
            assert st["frame_end"] - st["frame_start"] == pytest.approx(
                st["action_frame_end"] - st["action_frame_start"]), st
            assert st["extrapolation"] == "NOTHING", f"strip extrapolation would leak into other frames: {st}"
            assert st["action_slot"] is None or st["action_slot"] == rig["action_slot"], st
            start, end = int(st["action_frame_start"]), st["action_frame_end"]
            clips.append((start, end))
        got.append(sorted(clips))
    # Blender 4.3 ignores the name given to NlaStrips.new() (the strip gets the action's name);
    # 4.2 and 5.0 keep it. The extension's own strip names must survive on every version.
    names = [st["name"] for t in ours for st in t["strips"]]
    assert len(set(names)) == len(names) and "Capture" not in names, \
        f"strip names not set (NlaStrips.new ignores its name on 4.3; set strip.name afterwards): {names[:6]}"
    got_rounded = sorted([(a, round(b)) for a, b in c] for c in got)
    # The strip end is the clip's last frame (inclusive) or one past it; both are honest ranges.
    for g, w in zip(got_rounded, want):
        assert [a for a, _ in g] == [a for a, _ in w], (g, w)
        assert all(b in (we, we + 1) for (_, b), (_, we) in zip(g, w)), (g, w)
    assert len(got_rounded) == len(want)


def test_source_action_untouched_and_results_stored(segmented):
    s = segmented
    after = s.readback["actions"]["Capture"]
    assert after["digests"] == s.truth["digests"], "the source action's F-curves changed"
    assert s.readback_original["actions"]["Capture"]["digests"] == s.truth["digests"]
    stored = _stored_report(after["props"])
    assert stored is not None, f"no core report stored on the action: {list(after['props'])}"
    assert stored["behavior_string"] == _entry(s)["report"]["behavior_string"]
    assert stored["cuts"] == _entry(s)["report"]["cuts"]
    assert _stored_report(s.readback_original["actions"]["Capture"]["props"]) is None


def test_rerun_on_saved_file_replaces_its_own_output(installed, segmented):
    s = segmented
    inner = installed.blender.inner
    second = s.dir / "second.blend"
    r = installed.run([inner(s.blend), "-c", "bs_segment", "--armature", "Rig", "--json", inner(s.dir / "out2.json"),
                       "--save-as", inner(second)])
    assert r.returncode == 0, r.describe()
    rb = installed.python("readback.py", [inner(s.dir / "readback2.json")], blend=second)
    assert rb.returncode == 0, rb.describe()
    again = json.loads((s.dir / "readback2.json").read_text())
    assert again["scene"]["markers"] == s.readback["scene"]["markers"]
    assert again["actions"]["Capture"]["pose_markers"] == s.readback["actions"]["Capture"]["pose_markers"]
    assert again["objects"]["Rig"]["tracks"] == s.readback["objects"]["Rig"]["tracks"]
    assert again["actions"]["Capture"]["digests"] == s.truth["digests"]
    assert json.loads((s.dir / "out2.json").read_text())["armatures"][0]["report"]["cuts"] == \
        _entry(s)["report"]["cuts"], "the same file segmented twice gave different cuts"


# --- bad input ---------------------------------------------------------------------------------------

def _glb_animations(path: Path) -> dict:
    """``{name: (first key time, last key time)}`` of a .glb (its JSON chunk, after the 12-byte header)."""
    import struct
    data = path.read_bytes()
    assert data[:4] == b"glTF"
    size, kind = struct.unpack_from("<I4s", data, 12)
    assert kind == b"JSON"
    doc = json.loads(data[20:20 + size])
    out = {}
    for anim in doc.get("animations", []):
        times = [doc["accessors"][s["input"]] for s in anim["samplers"]]
        assert anim["name"] not in out, anim["name"]
        out[anim["name"]] = (min(t["min"][0] for t in times), max(t["max"][0] for t in times))
    return out


def test_gltf_export_one_animation_per_clip_from_time_0(installed, segmented):
    """Issue 31: after Split to Actions and Extract Cycle, the binary's own glTF exporter in
    Animation mode Actions (its defaults otherwise) writes one animation per clip named after it,
    the cycle and the source take (and the user's own actions), each clip and the cycle from
    time 0, and no warning."""
    blend = segmented.dir / "scene-gltf.blend"
    shutil.copy2(segmented.blend, blend)
    glb = segmented.dir / "scene.glb"
    r = installed.python("gltf_export.py", [installed.blender.inner(glb)], blend=blend, extension=True)
    assert r.returncode == 0, r.describe()
    got = r.json_after("BSSEG_GLTF")
    assert got["split"] == got["extract"] == got["export"] == ["FINISHED"], got
    assert "single-strip" not in r.stdout + r.stderr and "WARNING" not in r.stdout, r.describe()
    anims = _glb_animations(glb)
    # the user's own actions of the rig come along too (the exporter's Export all Armature Actions)
    assert set(anims) - set(got["users"]) == set(got["clips"]) | set(got["cycles"]) | {got["source"]}, sorted(anims)
    assert len(got["clips"]) == len(_entry(segmented)["report"]["segments"])
    fps = got["fps"]
    for name, (start, end) in got["clips"].items():
        assert anims[name][0] == pytest.approx(0.0, abs=1e-6), name
        assert anims[name][1] == pytest.approx((end - start) / fps, abs=0.5 / fps), name
    for name, length in got["cycles"].items():
        assert anims[name] == pytest.approx((0.0, length / fps), abs=0.5 / fps), name
    print(f"\nglTF export of {len(anims)} animations: {got['seconds']:.1f} s")


@pytest.fixture
def scene_copy(installed, segmented, request):
    d = installed.folder / f"bad-{request.node.name[-20:]}".replace("[", "-").replace("]", "")
    d.mkdir(exist_ok=True)
    blend = d / "scene.blend"
    shutil.copy2(segmented.original, blend)
    return d, blend


def test_bad_input_missing_blend_argument(installed, scene_copy):
    d, _ = scene_copy
    inner = installed.blender.inner
    out = d / "out.json"
    r = installed.run(["-c", "bs_segment", inner(d / "missing.blend"), "--json", inner(out)])
    _assert_bad_input(r, "missing.blend")
    assert not out.exists()


def test_bad_input_blender_cannot_open_the_file(installed, scene_copy):
    # Blender itself only prints an error for a missing file and runs the command on its
    # factory scene: the command must still fail rather than report "nothing to do".
    d, _ = scene_copy
    inner = installed.blender.inner
    out = d / "out.json"
    r = installed.run([inner(d / "missing.blend"), "-c", "bs_segment", "--json", inner(out), "--save"])
    assert r.returncode != 0, r.describe()
    lines = _error_lines(r)
    assert len(lines) == 1, r.describe()
    assert not out.exists()


def test_bad_input_unknown_armature(installed, scene_copy):
    d, blend = scene_copy
    inner = installed.blender.inner
    before = _sha256(blend)
    out = d / "out.json"
    r = installed.run([inner(blend), "-c", "bs_segment", "--armature", "NoSuchRig", "--json", inner(out), "--save"])
    _assert_bad_input(r, "NoSuchRig")
    assert not out.exists()
    assert _sha256(blend) == before, "the .blend changed on bad input"
    assert not (d / "scene.blend1").exists(), "the .blend was saved on bad input"


def test_bad_input_report_folder_missing(installed, scene_copy):
    d, blend = scene_copy
    inner = installed.blender.inner
    before = _sha256(blend)
    r = installed.run([inner(blend), "-c", "bs_segment", "--json", inner(d / "nope" / "out.json"), "--save"])
    _assert_bad_input(r, "nope")
    assert _sha256(blend) == before, "the .blend changed on bad input"


# --- CMU 86_01 -----------------------------------------------------------------------------------

def _host_core_report(amc: Path, asf: Path, preset: str):
    """The core's own report on the file, computed by a host Python with numpy (None if none has it)."""
    code = ("import json, sys; sys.path.insert(0, sys.argv[1]); import bs_segment as bs; "
            "m = bs.read_motion(sys.argv[2], asf=sys.argv[3]); r = bs.segment(m, preset=sys.argv[4]); "
            "print('BSSEG_CORE ' + json.dumps({'cuts': [int(c) + m.frame_start for c in r.cuts], "
            "'n_behaviors': len(r.behaviors), 'behavior_string': r.behavior_string, 'n_frames': int(r.n_frames)}))")
    for py in (sys.executable, REPO / ".venv-core" / "bin" / "python", REPO / ".venv-bpy50" / "bin" / "python"):
        if not os.path.exists(py):
            continue
        proc = subprocess.run([str(py), "-c", code, str(REPO), str(amc), str(asf), preset],
                              capture_output=True, text=True, check=False)
        if "No module named 'numpy'" in proc.stderr:
            continue
        assert proc.returncode == 0, f"the core failed on {amc} in the host python {py}:\n{proc.stderr[-3000:]}"
        line = [ln for ln in proc.stdout.splitlines() if ln.startswith("BSSEG_CORE ")][-1]
        return json.loads(line[len("BSSEG_CORE "):])
    return None


def test_batch_imports_and_segments_cmu86_01(installed):
    amc, asf = SHARED_CMU / "86_01.amc", SHARED_CMU / "86.asf"
    if not (amc.is_file() and asf.is_file()):
        pytest.skip(f"CMU subject 86 data not found in {SHARED_CMU} (../shared is absent)")
    help_r = installed.run(["-c", "bs_segment", "--help"])
    assert help_r.returncode == 0, help_r.describe()
    if "--import" not in help_r.stdout:
        pytest.skip("the batch command has no --import option yet: cannot segment 86_01.amc from the binary")
    d = installed.folder / "cmu86"
    d.mkdir(exist_ok=True)
    for f in (amc, asf):
        shutil.copy2(f, d / f.name)
    inner = installed.blender.inner
    out, blend = d / "out.json", d / "86_01.blend"
    args = ["-c", "bs_segment", "--import", inner(d / amc.name)]
    if "--asf" in help_r.stdout:
        args += ["--asf", inner(d / asf.name)]
    r = installed.run(args + ["--json", inner(out), "--save-as", inner(blend)])
    assert r.returncode == 0, r.describe()
    report = json.loads(out.read_text())
    assert len(report["armatures"]) == 1, report["armatures"]
    entry = report["armatures"][0]
    rep = entry["report"]
    amc_frames = [int(ln) for ln in (d / amc.name).read_text().splitlines() if ln.strip().isdigit()]
    assert (entry["frame_start"], entry["frame_end"]) == (amc_frames[0], amc_frames[-1])
    assert rep["n_frames"] == len(amc_frames) and rep["fps"] == 120.0
    assert rep["segments"], "no segments for 86_01"

    # What the .blend holds is what the report says.
    rb = installed.python("readback.py", [inner(d / "readback.json")], blend=blend)
    assert rb.returncode == 0, rb.describe()
    back = json.loads((d / "readback.json").read_text())
    rigs = [n for n, o in back["objects"].items() if o["type"] == "ARMATURE"]
    assert rigs == [entry["armature"]], back["objects"]
    rig = back["objects"][rigs[0]]
    assert rig["action"] == entry["action"]
    assert sorted(f for _, f in back["scene"]["markers"]) == sorted(rep["cuts"])
    ours = [t for t in rig["tracks"] if t["name"] in {b["name"] for b in rep["behaviors"]}]
    assert len(ours) == len(rep["behaviors"]) == len(rig["tracks"])
    assert sorted((round(st["action_frame_start"]) for t in ours for st in t["strips"])) == \
        sorted(int(seg["start"]) for seg in rep["segments"])
    assert _stored_report(back["actions"][entry["action"]]["props"])["cuts"] == rep["cuts"]

    # The Blender path (import -> F-curves -> read back -> core) gives the core's own result on the file.
    core = _host_core_report(d / amc.name, d / asf.name, report["params"].get("preset", "default"))
    if core is None:
        pytest.skip("no host python with numpy to compare with the core's own result")
    assert core["n_frames"] == rep["n_frames"]
    assert len(core["cuts"]) == len(rep["cuts"]) and all(abs(a - b) <= 2 for a, b in zip(core["cuts"], rep["cuts"])), \
        f"cuts through Blender {rep['cuts']} differ from the core's on the file {core['cuts']}"
    assert core["n_behaviors"] == len(rep["behaviors"])


# --- a capture library: blender -b -c bs_segment --library SRC --out DIR ---------------------------

def test_library_segments_every_take_into_one_blend_each(installed):
    from bs_segment.synthetic import write_synthetic_library

    d = installed.folder / "library"
    src, out = d / "src", d / "out"
    write_synthetic_library(src, n_takes=2, seconds=24.0, seed=40)
    text = (src / "90_01.amc").read_text()
    (src / "90_99.amc").write_text(text[:len(text) // 3] + "\nlfemur 1.0 oops\n")
    inner = installed.blender.inner
    r = installed.run(["-c", "bs_segment", "--library", inner(src), "--out", inner(out)])
    assert r.returncode == 1, r.describe()
    assert "2 segmented, 0 skipped, 1 failed" in r.stdout, r.describe()
    index = [json.loads(line) for line in (out / "index.jsonl").read_text().splitlines()]
    assert [(e["take"], e["status"]) for e in index] == [("90_01.amc", "ok"), ("90_02.amc", "ok"),
                                                         ("90_99.amc", "failed")]
    for e in index[:2]:
        blend = out / e["outputs"][0]
        rb = installed.python("readback.py", [inner(d / "readback.json")], blend=blend)
        assert rb.returncode == 0, rb.describe()
        back = json.loads((d / "readback.json").read_text())
        assert sorted(f for _, f in back["scene"]["markers"]) == e["cuts"]
        rigs = [o for o in back["objects"].values() if o["type"] == "ARMATURE"]
        assert len(rigs) == 1
        assert len(rigs[0]["tracks"]) == e["behaviors"]   # the imported take has no tracks of its own
        assert json.loads((out / e["report"]).read_text())["cuts"] == e["cuts"]
    r = installed.run(["-c", "bs_segment", "--library", inner(src), "--out", inner(out)])
    assert "0 segmented, 3 skipped, 1 failed" in r.stdout, r.describe()


def test_library_assets_open_in_the_real_binary(installed):
    """--assets: one asset-library .blend, read back by the real binary: an Action asset per clip
    in its library behaviour's catalogue, its frames only, tagged with its take."""
    import csv

    from bs_segment.kinds import kind_title
    from bs_segment.library.behaviors import library_title
    from bs_segment.synthetic import write_synthetic_library

    d = installed.folder / "assets"
    src, out = d / "src", d / "out"
    write_synthetic_library(src, n_takes=2, seconds=24.0, seed=41)
    inner = installed.blender.inner
    r = installed.run(["-c", "bs_segment", "--library", inner(src), "--out", inner(out), "--no-blend", "--assets"])
    assert r.returncode == 0, r.describe()
    assert "asset library" in r.stdout, r.describe()
    clips = list(csv.DictReader((out / "clips.csv").open()))
    title = {b["library_behavior"]: library_title(b) for b in csv.DictReader((out / "behaviors.csv").open())}
    cats = {line.split(":")[0]: line.split(":")[1]
            for line in (out / "assets" / "blender_assets.cats.txt").read_text().splitlines()
            if line and not line.startswith(("#", "VERSION"))}
    assert sorted(p.name for p in (out / "assets").iterdir()) == ["blender_assets.cats.txt", "library_assets.blend"]
    rb = installed.python("assets_readback.py", [], blend=out / "assets" / "library_assets.blend")
    assert rb.returncode == 0, rb.describe()
    back = rb.json_after("BSSEG_ASSETS")
    assert back["objects"] == 0 and len(back["actions"]) == len(clips)
    by_name = {a["name"]: a for a in back["actions"]}
    for c in clips:
        name = title[c["library_behavior"]]                           # "Walk L3" by its kind, else "L3"
        kind = json.loads((out / (c["take"] + ".json")).read_text())["segments"][int(c["clip"])]["kind"]
        a = by_name[f"{os.path.splitext(c['take'])[0]} clip {c['clip']}" + (f" · {kind_title(kind)}" if kind else "")]
        assert a["asset"] and cats[a["catalog"]].endswith("/" + name)
        assert a["range"] == [int(c["start"]), int(c["end"])] == a["keys"]
        assert f"take:{c['take']}" in a["tags"]
