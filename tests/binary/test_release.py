"""The release path with the real binary: `make dist`, a studio's own extension repository, an upgrade.

1. scripts/dist.py (what `make dist` runs) builds the extension zip with the binary's own
   builder, the wheel and sdist (`python -m build` in .venv-dist) and SHA256SUMS; the binary's
   `extension validate` passes on the zip; the wheel installs a working `bs-segment`.
2. scripts/make_repo.py (what `make repo` runs) writes the static repository (server-generate).
   A web server on 127.0.0.1 (a free port, stopped at the end) serves it; a fresh profile adds
   it as a remote repository (`extension repo-add`), installs the extension from it
   (`extension install --sync --enable`) and runs Segment on a generated take.
3. The next version, built by the binary, replaces it in the repository; Blender sees it
   outdated (`extension list --sync`), upgrades (`extension update --sync`), and Segment's
   report names the new version. The same folder, as a shared folder (a file:// URL), installs
   into another fresh profile.
"""
from __future__ import annotations

import hashlib
import http.server
import json
import shutil
import subprocess
import sys
import threading
import urllib.parse
import zipfile
from functools import partial
from pathlib import Path

import numpy as np
import pytest

from bsseg_binary_harness import EXT_ID, HERE, REPO, binary_builder, in_ci

sys.path.insert(0, str(REPO / "scripts"))
import make_repo  # noqa: E402
from set_version import release_version, set_version  # noqa: E402

DIST_PYTHON = REPO / ".venv-dist" / "bin" / "python"
REPO_ID = "studio"
LAYOUT = "A:300,B:240,A:300"            # behaviours and lengths (frames at 30 fps)
CUT_TOLERANCE = 15                      # frames (0.5 s)
# What of the source tree the extension needs (the manifest excludes the rest anyway).
EXTENSION_FILES = ("__init__.py", "blender_manifest.toml", "LICENSE", "operators", "ui", "bs_segment")


def _sha256(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _next_version(version: str) -> str:
    major, minor, patch = version.split(".")
    return f"{major}.{minor}.{int(patch) + 1}"


class Release:
    pass


@pytest.fixture(scope="module")
def release(blender, request) -> Release:
    """scripts/dist.py into a folder the binary sees, then scripts/make_repo.py beside it."""
    if not DIST_PYTHON.is_file():
        msg = f"{DIST_PYTHON} is missing: `make .venv-dist/.done` installs PyPI's build there"
        if in_ci():
            pytest.fail(msg, pytrace=False)
        pytest.skip(msg)
    builder = binary_builder(blender)
    assert builder, "no blender_ext.py in the binary"
    r = Release()
    r.version = release_version(REPO)
    r.work = blender.new_workdir("release")
    r.dist = r.work / "dist"
    left_before = {p.name for p in REPO.iterdir()}
    proc = subprocess.run([sys.executable, str(REPO / "scripts" / "dist.py"), "--out", str(r.dist),
                           "--builder", builder, "--build-python", str(DIST_PYTHON)],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, f"scripts/dist.py failed\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    r.dist_stdout = proc.stdout
    r.left_in_tree = {p.name for p in REPO.iterdir()} - left_before
    r.repo = r.work / "repo"
    proc = subprocess.run([sys.executable, str(REPO / "scripts" / "make_repo.py"), "--dist", str(r.dist),
                           "--repo-dir", str(r.repo), "--builder", builder],
                          capture_output=True, text=True, check=False)
    assert proc.returncode == 0, f"scripts/make_repo.py failed\n{proc.stdout}\n{proc.stderr}"
    yield r
    if request.session.testsfailed:
        print(f"\nkept the release work folder for inspection: {r.work}", file=sys.stderr)
    else:
        shutil.rmtree(r.work, ignore_errors=True)


def test_dist_builds_zip_wheel_sdist_and_checksums(blender, release):
    v = release.version
    names = [f"behavior_string-{v}.zip", f"bs_segment-{v}-py3-none-any.whl", f"bs_segment-{v}.tar.gz"]
    assert sorted(p.name for p in release.dist.iterdir()) == sorted(names + ["SHA256SUMS"])
    assert not release.left_in_tree, f"scripts/dist.py left {release.left_in_tree} in the source tree"
    # it ends by naming what it built
    assert release.dist_stdout.splitlines()[-4:] == [str(release.dist / n) for n in names + ["SHA256SUMS"]]
    # SHA256SUMS is `sha256sum -c` input for exactly the three files
    sums = subprocess.run(["sha256sum", "-c", "SHA256SUMS"], cwd=release.dist, capture_output=True, text=True)
    assert sums.returncode == 0 and sums.stdout.split("\n")[:3] == [f"{n}: OK" for n in names], sums
    assert [line.split("  ")[1] for line in (release.dist / "SHA256SUMS").read_text().splitlines()] == names
    # the zip: this version's manifest, the licence, validated by this Blender
    zip_path = release.dist / names[0]
    with zipfile.ZipFile(zip_path) as z:
        manifest = z.read("blender_manifest.toml").decode()
        assert f'\nversion = "{v}"\n' in manifest and "website = " in manifest
        assert z.read("LICENSE") == (REPO / "LICENSE").read_bytes()
    r = blender.run(["-b", "--factory-startup", "--command", "extension", "validate", blender.inner(zip_path)],
                    profile=release.work)
    assert r.returncode == 0, r.describe()
    # the wheel and the sdist: this version, the licence, the core only
    with zipfile.ZipFile(release.dist / names[1]) as w:
        files = w.namelist()
        assert f"Version: {v}\n" in w.read(f"bs_segment-{v}.dist-info/METADATA").decode()
    assert f"bs_segment-{v}.dist-info/licenses/LICENSE" in files
    assert {f.split("/")[0] for f in files} == {"bs_segment", f"bs_segment-{v}.dist-info"}


def test_wheel_installs_a_working_command(release, tmp_path):
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    wheel = release.dist / f"bs_segment-{release.version}-py3-none-any.whl"
    r = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "--disable-pip-version-check", str(wheel)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    cmd = str(venv / "bin" / "bs-segment")
    r = subprocess.run([cmd, "--help"], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0 and r.stdout.startswith("usage: bs-segment "), r.stdout[:300] + r.stderr
    import bs_segment as bs
    from bs_segment.features import pose_features
    motion, truth = bs.make_synthetic_take(seed=1, sequence=[0, 1])
    np.savetxt(tmp_path / "take.csv", pose_features(motion, rotation="euler")[0], delimiter=",")
    r = subprocess.run([cmd, "segment", "take.csv", "--fps", "120", "--json", "-", "--quiet"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert report["version"] == release.version and len(report["cuts"]) == 1
    assert abs(report["cuts"][0] - truth.cuts[0]) < 60


class _Server:
    """A static web server for one folder on 127.0.0.1 (a free port), with the paths it served."""

    def __init__(self, folder: Path):
        served = self.served = []

        class Handler(http.server.SimpleHTTPRequestHandler):
            def log_message(self, fmt, *args):
                # Blender asks for index.json?platform=...&blender_version=...: the path is the file
                served.append((urllib.parse.urlsplit(self.path).path, args[1] if len(args) > 1 else "?"))

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), partial(Handler, directory=str(folder)))
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def stop(self):
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(timeout=10)


class Studio:
    """A fresh profile whose only remote repository is the studio's."""

    def __init__(self, blender, folder: Path):
        self.blender = blender
        self.folder = folder
        self.profile = folder / "profile"
        self.profile.mkdir()
        self.scripts = folder / "scripts"
        shutil.copytree(HERE / "blender_scripts", self.scripts)

    def run(self, *args, online=False):
        r = self.blender.run(["-b", *(["--online-mode"] if online else []), *args], profile=self.profile)
        assert r.returncode == 0, r.describe()
        return r

    @property
    def installed_manifest(self) -> str:
        return (self.profile / "resources" / "extensions" / REPO_ID / EXT_ID / "blender_manifest.toml").read_text()

    def segment(self, name: str):
        """Generate a take in the binary, run Segment (the batch command, with the profile's
        enabled extensions: no --factory-startup), return the take's truth and report."""
        inner = self.blender.inner
        blend, truth = self.folder / f"{name}.blend", self.folder / f"{name}-truth.json"
        r = self.blender.python(self.scripts / "make_scene.py", [inner(blend), inner(truth), LAYOUT],
                                profile=self.profile)
        assert r.returncode == 0, r.describe()
        out = self.folder / f"{name}.json"
        self.run(inner(blend), "-c", "bs_segment", "--json", inner(out))
        entries = json.loads(out.read_text())["armatures"]
        assert [e["armature"] for e in entries] == ["Rig"], entries
        return json.loads(truth.read_text()), entries[0]["report"]


def _assert_segmented(truth, report):
    for cut in truth["cuts"]:
        assert [c for c in report["cuts"] if abs(c - cut) <= CUT_TOLERANCE], (cut, report["cuts"])
    assert len(report["behaviors"]) == 2, report["behaviors"]


def test_studio_repository_install_segment_and_upgrade(blender, release):
    v1, v2 = release.version, _next_version(release.version)
    index = json.loads((release.repo / "index.json").read_text())
    [entry] = index["data"]
    zip1 = release.repo / f"{EXT_ID}-{v1}.zip"
    assert (entry["id"], entry["version"], entry["archive_url"]) == (EXT_ID, v1, f"./{zip1.name}")
    assert entry["archive_hash"] == f"sha256:{_sha256(release.dist / zip1.name)}" == f"sha256:{_sha256(zip1)}"
    assert (release.repo / "index.html").is_file()

    studio = Studio(blender, blender.new_workdir("studio"))
    server = _Server(release.repo)
    try:
        # No other remote: the default online repository goes before anything syncs.
        # (no --factory-startup where the preferences are written: it would start from the defaults)
        studio.run("--command", "extension", "repo-remove", "blender_org")
        studio.run("--command", "extension", "repo-add", "--name", "Studio",
                   "--url", f"{server.url}/index.json", REPO_ID)
        r = studio.run("--command", "extension", "repo-list")
        assert f'url: "{server.url}/index.json"' in r.stdout and "blender_org" not in r.stdout, r.describe()
        studio.run("--command", "extension", "install", "--sync", "--enable", f"{REPO_ID}.{EXT_ID}", online=True)
        assert f'\nversion = "{v1}"\n' in studio.installed_manifest
        assert ("/index.json", "200") in server.served and (f"/{zip1.name}", "200") in server.served, server.served
        r = studio.run("--command", "extension", "list")
        assert f"{EXT_ID} [installed]" in r.stdout, r.describe()

        truth, report = studio.segment("take-1")
        _assert_segmented(truth, report)
        assert report["version"] == v1

        # The next version, built by this Blender from a copy of the tree, replaces it.
        src = release.work / "src-next"
        src.mkdir()
        for name in EXTENSION_FILES:
            copy = shutil.copytree if (REPO / name).is_dir() else shutil.copy2
            copy(REPO / name, src / name)
        set_version(v2, root=str(src))
        built = release.work / "dist-next"
        built.mkdir()
        studio.run("--factory-startup", "--command", "extension", "build", "--source-dir", blender.inner(src),
                   "--output-dir", blender.inner(built))
        make_repo.stage(str(built), str(release.repo), v2)
        assert sorted(p.name for p in release.repo.glob(f"{EXT_ID}-*.zip")) == [f"{EXT_ID}-{v2}.zip"]
        studio.run("--factory-startup", "--command", "extension", "server-generate",
                   "--repo-dir", blender.inner(release.repo), "--html")
        assert [d["version"] for d in json.loads((release.repo / "index.json").read_text())["data"]] == [v2]

        r = studio.run("--command", "extension", "list", "--sync", online=True)
        assert f"{EXT_ID} [outdated: {v1} -> {v2}]" in r.stdout, r.describe()
        studio.run("--command", "extension", "update", "--sync", online=True)
        assert f'\nversion = "{v2}"\n' in studio.installed_manifest
        assert (f"/{EXT_ID}-{v2}.zip", "200") in server.served, server.served
        r = studio.run("--command", "extension", "list")
        assert f"{EXT_ID} [installed]" in r.stdout, r.describe()

        truth, report = studio.segment("take-2")
        _assert_segmented(truth, report)
        assert report["version"] == v2        # the upgraded code ran, not a cached module
    finally:
        server.stop()
    assert not server.thread.is_alive()
    shutil.rmtree(studio.folder, ignore_errors=True)

    # The same folder as a shared folder: a file:// URL, no web server (Blender 4.3 still asks for
    # --online-mode to sync it).
    shared = Studio(blender, blender.new_workdir("shared-folder"))
    shared.run("--command", "extension", "repo-remove", "blender_org")
    shared.run("--command", "extension", "repo-add", "--name", "Studio",
               "--url", f"file://{blender.inner(release.repo)}/index.json", REPO_ID)
    shared.run("--command", "extension", "install", "--sync", "--enable", f"{REPO_ID}.{EXT_ID}", online=True)
    assert f'\nversion = "{v2}"\n' in shared.installed_manifest
    shutil.rmtree(shared.folder, ignore_errors=True)
