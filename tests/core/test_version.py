"""One version in one place, the licence, the changelog (see scripts/set_version.py)."""

import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import bs_segment as bs

ROOT = Path(__file__).resolve().parents[2]
SET_VERSION = ROOT / "scripts" / "set_version.py"
VERSION_FILES = ("bs_segment/__init__.py", "blender_manifest.toml")


def _toml(name):
    return tomllib.loads((ROOT / name).read_text(encoding="utf-8"))


def test_manifest_pyproject_package_report_and_changelog_agree():
    version = bs.__version__
    assert re.fullmatch(r"\d+\.\d+\.\d+", version)
    assert _toml("blender_manifest.toml")["version"] == version
    pyproject = _toml("pyproject.toml")
    # pyproject.toml holds no number of its own: setuptools reads bs_segment.__version__
    assert "version" not in pyproject["project"] and pyproject["project"]["dynamic"] == ["version"]
    assert pyproject["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "bs_segment.__version__"}
    motion, _ = bs.make_synthetic_take(seed=0, sequence=[0, 1])
    assert bs.to_report(bs.segment(motion), motion)["version"] == version
    r = subprocess.run([sys.executable, "-m", "bs_segment", "--version"], capture_output=True, text=True,
                       cwd=ROOT)
    assert r.returncode == 0 and r.stdout == f"bs_segment {version}\n", r.stderr
    r = subprocess.run([sys.executable, str(SET_VERSION)], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout == f"{version}\n", r.stderr
    # the newest CHANGELOG section is this version's
    headings = re.findall(r"^## (\S+)", (ROOT / "CHANGELOG.md").read_text(encoding="utf-8"), re.MULTILINE)
    assert headings and headings[0] == version, headings


def _copy_version_files(dst):
    for name in VERSION_FILES:
        (dst / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / name, dst / name)


def _set_version(*args):
    return subprocess.run([sys.executable, str(SET_VERSION), *map(str, args)], capture_output=True, text=True)


def test_set_version_writes_both_files_and_only_their_version_line(tmp_path):
    _copy_version_files(tmp_path)
    r = _set_version("12.3.4", "--root", tmp_path)
    assert r.returncode == 0 and r.stdout == "12.3.4\n", r.stderr
    assert tomllib.loads((tmp_path / "blender_manifest.toml").read_text())["version"] == "12.3.4"
    for name in VERSION_FILES:
        old, new = (ROOT / name).read_text().splitlines(), (tmp_path / name).read_text().splitlines()
        changed = [(a, b) for a, b in zip(old, new) if a != b]
        assert len(old) == len(new) and len(changed) == 1 and "12.3.4" in changed[0][1], (name, changed)
    assert _set_version("--root", tmp_path).stdout == "12.3.4\n"


def test_set_version_refuses_a_bad_version_or_files_that_disagree(tmp_path):
    _copy_version_files(tmp_path)
    before = {n: (tmp_path / n).read_bytes() for n in VERSION_FILES}
    for bad in ("1.2", "01.2.3", "1.2.3-beta", "1.2.3\nversion = \"9.9.9\""):
        r = _set_version(bad, "--root", tmp_path)
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and r.stderr.startswith("set_version: error:"), r
        assert {n: (tmp_path / n).read_bytes() for n in VERSION_FILES} == before
    manifest = tmp_path / "blender_manifest.toml"
    manifest.write_text(manifest.read_text().replace(f'version = "{bs.__version__}"', 'version = "9.9.9"'))
    r = _set_version("--root", tmp_path)
    assert r.returncode == 1 and "disagree" in r.stderr and "9.9.9" in r.stderr and bs.__version__ in r.stderr


def test_licence_text_and_manifest_fields():
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.lstrip().startswith("GNU GENERAL PUBLIC LICENSE") and "Version 3, 29 June 2007" in text
    assert "END OF TERMS AND CONDITIONS" in text and len(text) > 30000     # the whole text, not a stub
    manifest = _toml("blender_manifest.toml")
    assert manifest["license"] == ["SPDX:GPL-3.0-or-later"]
    assert re.fullmatch(r"https://[^\s/]+/\S*", manifest["website"]), manifest["website"]
    pyproject = _toml("pyproject.toml")["project"]
    assert pyproject["license"] == "GPL-3.0-or-later" and pyproject["license-files"] == ["LICENSE"]
