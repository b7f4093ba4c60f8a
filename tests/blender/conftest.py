"""Headless Blender tests with the pip ``bpy`` module.

No ``bpy``: every test here skips with the reason, unless ``BSSEG_REQUIRE_BPY=1``, then
they fail. Blender's user folders point into a temporary directory (before ``bpy`` is
imported), preferences are never saved, and the extension is built with Blender's own
builder and installed from the zip into a temporary local repository, once per session.
"""

import os
import shutil
import subprocess
import sys
import tempfile

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXT_ID = "behavior_string"
REPO_MODULE = "bsseg_test"
_TMP = tempfile.mkdtemp(prefix="bsseg-blender-")
os.environ.setdefault("BLENDER_USER_RESOURCES", os.path.join(_TMP, "user"))

try:
    import bpy as _bpy
    _BPY_ERROR = None
except ImportError as exc:      # pragma: no cover - depends on the environment
    _bpy = None
    _BPY_ERROR = f"the 'bpy' module is not importable ({exc}); install bpy==5.0.1 (Python 3.11)"


def require_bpy():
    if _bpy is None:
        if os.environ.get("BSSEG_REQUIRE_BPY") == "1":
            pytest.fail(f"BSSEG_REQUIRE_BPY=1 but {_BPY_ERROR}", pytrace=False)
        pytest.skip(_BPY_ERROR)
    return _bpy


@pytest.fixture(scope="session")
def bpy():
    return require_bpy()


@pytest.fixture(scope="session")
def ext_zip(bpy):
    """The zip built by scripts/build_extension.py (Blender's blender_ext.py)."""
    out = os.path.join(_TMP, "dist")
    proc = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "build_extension.py"),
                           "--validate", "--output-dir", out], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    path = proc.stdout.strip().splitlines()[-1]
    assert path.endswith(".zip") and os.path.isfile(path), proc.stdout
    return path


@pytest.fixture(scope="session")
def ext(bpy, ext_zip):
    """The extension installed through Blender's Install from Disk and enabled."""
    bpy.context.preferences.use_preferences_save = False
    repo_dir = os.path.join(_TMP, REPO_MODULE)
    assert bpy.ops.preferences.extension_repo_add(
        name=REPO_MODULE, type='LOCAL', use_custom_directory=True, custom_directory=repo_dir) == {'FINISHED'}
    repo = next(r for r in bpy.context.preferences.extensions.repos if r.directory == repo_dir)
    assert bpy.ops.extensions.package_install_files(
        filepath=ext_zip, repo=repo.module, enable_on_install=True) == {'FINISHED'}
    module = f"bl_ext.{repo.module}.{EXT_ID}"
    assert module in {a.module for a in bpy.context.preferences.addons}
    assert os.path.isfile(os.path.join(repo_dir, EXT_ID, "blender_manifest.toml"))
    yield sys.modules[module]


@pytest.fixture
def fresh(bpy, ext):
    """An empty file (the extension stays enabled: preferences are not reloaded)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy


def pytest_sessionfinish(session, exitstatus):
    shutil.rmtree(_TMP, ignore_errors=True)
    _release_bpy_at_exit()


def _release_bpy_at_exit():
    """Let the ``bpy`` module be freed when Python exits, so Blender shuts down before Python.

    ``typing``'s caches outlive Python's module teardown, and the glTF exporter's annotations
    (``typing.List[Keyframe]``) put classes into them whose methods' globals hold ``bpy``: the
    module is then never freed, Blender's exit never runs, and bpy 4.2 crashes in its static
    destructors after Python is gone (a segmentation fault after every test passed). Clearing
    the caches (what CPython's own test runner does between tests) breaks that chain.
    """
    import typing

    for clear in getattr(typing, "_cleanups", ()):
        clear()


@pytest.fixture(scope="module")
def ia(bpy, ext):
    """operators.import_acclaim of the installed extension (which registers its operator)."""
    import importlib
    mod = importlib.import_module(f"{ext.__name__}.operators.import_acclaim")
    assert hasattr(bpy.types, "BSSEG_OT_import_acclaim"), "the extension did not register the importer"
    return mod
