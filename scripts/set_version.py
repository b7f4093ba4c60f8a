#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Read or set the release version: the one number in bs_segment/__init__.py and the manifest.

    python3 scripts/set_version.py            # prints the version (exit 1 if the two files disagree)
    python3 scripts/set_version.py 0.2.0      # writes it into both (then add its CHANGELOG.md section)

``bs_segment.__version__`` is the version: pyproject.toml reads it (``dynamic = ["version"]``), the
command's ``--version`` and every JSON report print it. Blender reads the extension's version
from ``blender_manifest.toml`` only, as a literal, so the manifest holds a copy that this script
writes and ``make dist`` and tests/core/test_version.py check.
"""

import argparse
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The file, and the line (a whole line, at the top level) that holds the version in it.
FILES = {
    "bs_segment/__init__.py": re.compile(r'^__version__ = "([^"\n]*)"$', re.MULTILINE),
    "blender_manifest.toml": re.compile(r'^version = "([^"\n]*)"$', re.MULTILINE),
}
# Blender's extension versions are semantic versions; this project uses plain X.Y.Z.
VERSION = re.compile(r"^(0|[1-9]\d*)\.(0|[1-9]\d*)\.(0|[1-9]\d*)$")


def _version_line(root, name):
    """The file's text and the match of its one version line (ValueError if none, or two)."""
    with open(os.path.join(root, name), encoding="utf-8") as f:
        text = f.read()
    matches = list(FILES[name].finditer(text))
    if len(matches) != 1:
        raise ValueError(f"{name}: expected one version line, found {len(matches)}")
    return text, matches[0]


def read_versions(root=ROOT):
    """``{file: version}`` for the files that hold the version."""
    return {name: _version_line(root, name)[1].group(1) for name in FILES}


def release_version(root=ROOT):
    """The version, or ValueError naming both files when they disagree."""
    versions = read_versions(root)
    if len(set(versions.values())) != 1:
        raise ValueError("the versions disagree: " + ", ".join(f"{k} {v}" for k, v in versions.items()))
    return next(iter(versions.values()))


def set_version(version, root=ROOT):
    """Write ``version`` into every file that holds it (all are checked before any is written)."""
    if not VERSION.match(version):
        raise ValueError(f"version {version!r} is not X.Y.Z (digits, no leading zeros)")
    new_texts = {}
    for name in FILES:
        text, m = _version_line(root, name)
        new_texts[os.path.join(root, name)] = text[:m.start(1)] + version + text[m.end(1):]
    for path, text in new_texts.items():
        with open(path + ".tmp", "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(path + ".tmp", path)


def main(argv=None):
    p = argparse.ArgumentParser(prog="set_version.py", description=__doc__.split("\n\n")[0])
    p.add_argument("version", nargs="?", help="the new version, X.Y.Z")
    p.add_argument("--root", default=ROOT, help="the source tree (default: this repository)")
    args = p.parse_args(argv)
    try:
        if args.version is None:
            print(release_version(args.root))
            return 0
        set_version(args.version, args.root)
        print(release_version(args.root))
        return 0
    except (OSError, ValueError) as exc:
        print(f"set_version: error: {exc}", file=sys.stderr)
        return 2 if args.version is not None else 1


if __name__ == "__main__":
    sys.exit(main())
