#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Pictures of the real thing: the real Blender binary with a window, CMU 86_01 segmented.

    sudo .venv-bpy50/bin/python scripts/screenshots.py            # -> docs/screenshot-*.png

Uses the binary tests/binary runs (scripts/setup_blender_binary.sh: Debian 13's Blender 4.3
in /opt/bsseg-trixie, with Debian's xvfb and imagemagick): builds and installs the extension
into a fresh profile, starts Blender with a window on an Xvfb screen (Mesa's software
OpenGL), imports 86_01 through the extension's importer, segments it through the UI (the
modal operator) and saves screenshots with ImageMagick's ``import -window root``
(tests/binary/blender_scripts/window_session.py does the work inside Blender). The pictures
are scaled down to at most ``--width`` pixels and written into docs/.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests" / "binary"))

from bsseg_binary_harness import EXT_MODULE, copy_window_session, resolve_blender  # noqa: E402

CMU = Path(os.environ.get("BSSEG_CMU86_DIR", REPO.parent / "shared" / "data" / "cmu86"))
SHOTS = ("nla_editor", "action_editor", "clip_list", "progress", "import_dialog", "cycle", "asset_browser")


def build_zip(out_dir):
    py = REPO / ".venv-bpy50" / "bin" / "python"
    proc = subprocess.run([str(py if py.exists() else sys.executable), str(REPO / "scripts" / "build_extension.py"),
                           "--output-dir", str(out_dir)], capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        sys.exit(f"screenshots: building the extension failed:\n{proc.stdout}{proc.stderr}")
    return Path(proc.stdout.strip().splitlines()[-1])


def install(blender, zip_path):
    """A fresh work folder with a profile that has the extension installed."""
    folder = blender.new_workdir("window")
    (folder / "profile").mkdir()
    z = folder / zip_path.name
    shutil.copy2(zip_path, z)
    r = blender.run(["-b", "--factory-startup", "--command", "extension", "install-file", "-r", "user_default",
                     "--enable", blender.inner(z)], profile=folder / "profile")
    if r.returncode != 0:
        sys.exit(f"screenshots: installing the extension failed\n{r.describe()}")
    return folder


def asset_library(blender, folder):
    """The asset library of CMU 86's takes, made by the binary's own library command; its
    asset folder (None without the four takes)."""
    takes = sorted(CMU.glob("86_*.amc"))
    if not takes or not (CMU / "86.asf").is_file():
        return None
    data = folder / "library-data"
    data.mkdir(exist_ok=True)
    for f in [CMU / "86.asf", *takes]:
        shutil.copy2(f, data / f.name)
    lib = folder / "library"
    r = blender.run(["-c", "bs_segment", "--library", blender.inner(data), "--out", blender.inner(lib),
                     "--no-blend", "--assets"], profile=folder / "profile")
    if r.returncode != 0:
        sys.exit(f"screenshots: the library command failed\n{r.describe()}")
    return lib / "assets"


def run_session(blender, folder, *, shots, frame_step=1, size=(1600, 900), assets=None):
    """Run window_session.py in a real window; returns (Result, the session's JSON log)."""
    data = folder / "data"
    data.mkdir(exist_ok=True)
    for f in ("86.asf", "86_01.amc"):
        shutil.copy2(CMU / f, data / f)
    out = folder / "shots"
    out.mkdir(exist_ok=True)
    script = copy_window_session(folder)
    args = ["--factory-startup", "--enable-event-simulate", "--addons", EXT_MODULE,
            "--python-exit-code", "17", "--python", blender.inner(script), "--",
            "--asf", blender.inner(data / "86.asf"), "--amc", blender.inner(data / "86_01.amc"),
            "--out", blender.inner(out), "--frame-step", str(frame_step)] + (["--shots"] if shots else []) + \
        (["--assets", blender.inner(assets)] if assets else [])
    r = blender.run_windowed(args, profile=folder / "profile", size=size)
    log = None
    for line in r.stdout.splitlines():
        if line.startswith("BSSEG_WINDOW "):
            log = json.loads(line[len("BSSEG_WINDOW "):])
    return r, log, out


def convert(blender, args):
    """ImageMagick's convert from the Blender root (the one whose `import` took the pictures)."""
    cmd = ["convert", *args]
    if blender.mode == "chroot":
        cmd = ["chroot", str(blender.root), "/usr/bin/env", "-i", "PATH=/usr/bin:/bin", "HOME=/tmp", *cmd]
    subprocess.run(cmd, check=True, capture_output=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(REPO / "docs"), help="folder for the PNGs (default: docs/)")
    ap.add_argument("--width", type=int, default=1200, help="scale pictures down to this width")
    ap.add_argument("--keep", action="store_true", help="keep the work folder")
    args = ap.parse_args(argv)
    blender = resolve_blender()
    if isinstance(blender, str):
        sys.exit(f"screenshots: {blender}")
    why = blender.gui_missing()
    if why:
        sys.exit(f"screenshots: {why}")
    if not (CMU / "86_01.amc").is_file():
        sys.exit(f"screenshots: no CMU data in {CMU}")
    dist = blender.new_workdir("dist")
    folder = install(blender, build_zip(dist))
    shutil.rmtree(dist, ignore_errors=True)
    r, log, shots = run_session(blender, folder, shots=True, assets=asset_library(blender, folder))
    if log is None or log["errors"]:
        sys.exit(f"screenshots: the window session failed\n{(log or {}).get('errors')}\n{r.describe()}")
    out = Path(args.out)
    for name in SHOTS:
        src = shots / f"{name}.png"
        if not src.is_file():
            print(f"screenshots: no {name}.png ({log['shots'].get(name)})", file=sys.stderr)
            continue
        small = shots / f"{name}-small.png"
        width = args.width if name not in ("clip_list", "cycle") else 10 ** 6       # close-ups stay at their size
        convert(blender, [blender.inner(src), "-resize", f"{width}x>", "-strip", "-colors", "256",
                          f"PNG8:{blender.inner(small)}"])
        dst = out / f"screenshot-{name.replace('_', '-')}.png"
        shutil.copy2(small, dst)
        print(f"{dst.relative_to(REPO) if dst.is_relative_to(REPO) else dst}: {dst.stat().st_size // 1024} KB")
    print("session:", json.dumps({k: log[k] for k in ("checks", "drawn")}))
    if not args.keep:
        shutil.rmtree(folder, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
