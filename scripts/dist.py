#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Build the release artefacts into dist/ (what `make dist` runs).

    .venv-bpy50/bin/python scripts/dist.py              # -> dist/
    .venv-bpy50/bin/python scripts/dist.py --out DIR

Into the folder, for the one version of scripts/set_version.py:
  behavior_string-X.Y.Z.zip           the Blender extension, by Blender's own builder
                                      (scripts/build_extension.py), validated by it
  bs_segment-X.Y.Z-py3-none-any.whl   the core and the `bs-segment` command (`python -m build`)
  bs_segment-X.Y.Z.tar.gz             the core's source distribution
  SHA256SUMS                          `sha256sum -c SHA256SUMS` checks the three

Run it with a python that holds the pip `bpy` (for Blender's builder, or name it with
--builder); `python -m build` runs in --build-python (default: this python), which must hold
PyPI's `build` (it fetches setuptools into its own isolated environment; `make dist` sets up
.venv-dist for it). Earlier artefacts of any version in the folder are removed first, so
SHA256SUMS names exactly one release.
"""

import argparse
import glob
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

import build_extension  # noqa: E402  (scripts/ beside this file)
from set_version import release_version  # noqa: E402

# What this script writes into the folder (and so removes before writing).
# What the core's sdist and wheel are built from (pyproject.toml names the package and its files).
CORE_FILES = ("pyproject.toml", "README.md", "LICENSE")
PATTERNS = ("behavior_string-*.zip", "bs_segment-*.whl", "bs_segment-*.tar.gz", "SHA256SUMS")


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def artefacts(out, version):
    """The three files a release of ``version`` holds, by name."""
    return [os.path.join(out, name) for name in (f"behavior_string-{version}.zip",
                                                 f"bs_segment-{version}-py3-none-any.whl",
                                                 f"bs_segment-{version}.tar.gz")]


def build_core(python, out):
    """``python -m build``: the sdist, then the wheel from it. It runs on a copy of what the
    package is made of, so the tree gets no build/ or egg-info of setuptools'."""
    with tempfile.TemporaryDirectory(prefix="bs_segment-build-") as src:
        for name in CORE_FILES:
            shutil.copy2(os.path.join(ROOT, name), os.path.join(src, name))
        shutil.copytree(os.path.join(ROOT, "bs_segment"), os.path.join(src, "bs_segment"),
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        return subprocess.call([python, "-m", "build", "--outdir", out, src])


def main(argv=None):
    p = argparse.ArgumentParser(prog="dist.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=os.path.join(ROOT, "dist"), help="the folder (default: dist/)")
    p.add_argument("--builder", default=None, help="path to Blender's blender_ext.py (default: the pip bpy's)")
    p.add_argument("--build-python", default=sys.executable, help="the python that runs `-m build`")
    args = p.parse_args(argv)
    try:
        version = release_version(ROOT)
    except (OSError, ValueError) as exc:
        print(f"dist: error: {exc}", file=sys.stderr)
        return 2
    has_build = subprocess.run([args.build_python, "-c", "import build"], capture_output=True).returncode == 0
    if not has_build:
        print(f"dist: error: no `build` module in {args.build_python}; `pip install build` there "
              "(make dist sets up .venv-dist)", file=sys.stderr)
        return 2
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    for pattern in PATTERNS:
        for old in glob.glob(os.path.join(out, pattern)):
            os.remove(old)

    rc = build_extension.main(["--output-dir", out, "--validate"]
                              + (["--builder", args.builder] if args.builder else []))
    if rc != 0:
        return rc
    rc = build_core(args.build_python, out)
    if rc != 0:
        print("dist: error: `python -m build` failed", file=sys.stderr)
        return rc

    files = artefacts(out, version)
    missing = [os.path.basename(f) for f in files if not os.path.isfile(f)]
    if missing:
        print(f"dist: error: not built: {', '.join(missing)}", file=sys.stderr)
        return 1
    with open(os.path.join(out, "SHA256SUMS"), "w", encoding="utf-8") as f:
        for path in files:
            f.write(f"{sha256(path)}  {os.path.basename(path)}\n")
    for path in files + [os.path.join(out, "SHA256SUMS")]:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
