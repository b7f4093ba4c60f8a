#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Write a static Blender extension repository from dist/ (what `make repo` runs).

    python3 scripts/make_repo.py                        # dist/ -> dist/repo/
    python3 scripts/make_repo.py --repo-dir /srv/blender-extensions

The folder gets this version's extension zip (the one `make dist` built) and, from
`blender --command extension server-generate --repo-dir FOLDER --html`, the `index.json`
Blender reads and an `index.html` to browse. Any static web server or a shared folder serves
it: Blender adds it as a remote repository at `https://HOST/PATH/index.json` (or
`file:///mnt/share/PATH/index.json`) and installs and updates from it.

Earlier zips of this extension are removed from the folder: Blender 4.3 does not pick the
highest of two versions of one extension in an index, so the repository offers one.
`blender` is the binary on PATH; without one, the same program (`blender_ext.py`, which
`blender --command extension` runs) is taken from the pip `bpy` of this python, or --builder.
"""

import argparse
import glob
import os
import shutil
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

from build_extension import find_builder  # noqa: E402  (scripts/ beside this file)
from set_version import release_version  # noqa: E402

EXT_ID = "behavior_string"


def stage(dist_dir, repo_dir, version):
    """Put ``behavior_string-VERSION.zip`` from ``dist_dir`` into ``repo_dir``, alone of its kind."""
    src = os.path.join(dist_dir, f"{EXT_ID}-{version}.zip")
    if not os.path.isfile(src):
        raise FileNotFoundError(f"{src} not found: run `make dist` first")
    os.makedirs(repo_dir, exist_ok=True)
    for old in glob.glob(os.path.join(repo_dir, f"{EXT_ID}-*.zip")):
        if os.path.basename(old) != os.path.basename(src):
            os.remove(old)
    dst = os.path.join(repo_dir, os.path.basename(src))
    shutil.copyfile(src, dst + ".tmp")
    os.replace(dst + ".tmp", dst)
    return dst


def server_generate_command(repo_dir, builder=None):
    """The command that writes index.json and index.html into ``repo_dir``."""
    args = ["server-generate", "--repo-dir", repo_dir, "--html"]
    if builder is None and shutil.which("blender"):
        return ["blender", "--background", "--factory-startup", "--command", "extension", *args]
    builder = builder or find_builder()
    if not builder:
        raise FileNotFoundError("no `blender` on PATH and no pip bpy's blender_ext.py: pass --builder")
    return [sys.executable, builder, *args]


def main(argv=None):
    p = argparse.ArgumentParser(prog="make_repo.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--dist", default=os.path.join(ROOT, "dist"), help="where `make dist` built (default: dist/)")
    p.add_argument("--repo-dir", default=None, help="the repository folder (default: DIST/repo)")
    p.add_argument("--builder", default=None, help="path to blender_ext.py (default: `blender` on PATH)")
    args = p.parse_args(argv)
    repo_dir = os.path.abspath(args.repo_dir or os.path.join(args.dist, "repo"))
    try:
        version = release_version(ROOT)
        zip_path = stage(os.path.abspath(args.dist), repo_dir, version)
        cmd = server_generate_command(repo_dir, args.builder)
    except (OSError, ValueError) as exc:
        print(f"make_repo: error: {exc}", file=sys.stderr)
        return 2
    rc = subprocess.call(cmd)
    if rc != 0:
        print(f"make_repo: error: {' '.join(cmd)} failed (exit {rc})", file=sys.stderr)
        return 1
    print(f"{os.path.join(repo_dir, 'index.json')} ({os.path.basename(zip_path)})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
