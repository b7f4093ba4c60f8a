"""Harness for the real-binary tests: a real `blender` (>= 4.2) run through subprocess.

The binary comes from scripts/setup_blender_binary.sh: either a native `blender` on PATH or
Debian 13's package inside a debootstrap root, called as `chroot ROOT blender ...`. Files the
binary must see are put in a work folder under ROOT/tmp (chroot) and named by their path as
seen from inside the root.

No binary: the tests skip with the reason, unless CI=true, where they fail.
"""
from __future__ import annotations

import glob
import json
import os
import shutil
import subprocess
import tempfile
import uuid
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
ENV_FILE = Path(os.environ.get("BSSEG_BLENDER_ENV", REPO / ".cache" / "blender.env"))
DEFAULT_ROOT = Path("/opt/bsseg-trixie")
EXT_ID = "behavior_string"
EXT_MODULE = f"bl_ext.user_default.{EXT_ID}"
#: The real-window session and the module of what it measures, copied side by side
WINDOW_SESSION = ("window_session.py", "window_measures.py")


def copy_window_session(folder) -> Path:
    """Copy the real-window session's files into ``folder``; the path of the script to run."""
    for name in WINDOW_SESSION:
        shutil.copy2(HERE / "blender_scripts" / name, Path(folder) / name)
    return Path(folder) / WINDOW_SESSION[0]
# A safety net against a hung binary, not a performance assertion.
RUN_TIMEOUT_S = float(os.environ.get("BSSEG_BLENDER_TIMEOUT", "900"))


def in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() == "true"


def unavailable(reason: str):
    """Skip locally, fail in CI (where a missing binary is a broken setup, not an excuse)."""
    if in_ci():
        pytest.fail(f"{reason} (CI=true: the real-binary test must run; see scripts/setup_blender_binary.sh)",
                    pytrace=False)
    pytest.skip(f"{reason}; run scripts/setup_blender_binary.sh (as root) to set it up")


def _read_env_file() -> dict[str, str]:
    out: dict[str, str] = {}
    if ENV_FILE.is_file():
        for line in ENV_FILE.read_text().splitlines():
            if "=" in line:
                k, v = line.split("=", 1)
                out[k.strip()] = v.strip()
    return out


@dataclass
class Result:
    args: list[str]
    returncode: int
    stdout: str
    stderr: str

    def describe(self) -> str:
        return (f"blender {' '.join(self.args)}\n-> exit {self.returncode}\n"
                f"--- stdout (tail) ---\n{self.stdout[-4000:]}\n--- stderr (tail) ---\n{self.stderr[-4000:]}")

    def json_after(self, tag: str):
        """The JSON printed by a helper script on a line `TAG {json}` (last one wins)."""
        found = None
        for line in self.stdout.splitlines():
            if line.startswith(tag + " "):
                found = json.loads(line[len(tag) + 1:])
        assert found is not None, f"no {tag} line in the output\n{self.describe()}"
        return found


class RealBlender:
    """One real Blender binary; `run()` calls it with a clean environment."""

    def __init__(self, mode: str, root: Path | None, version: str):
        self.mode = mode            # "native" or "chroot"
        self.root = root            # the Debian root (chroot mode)
        self.version = version

    # -- paths ------------------------------------------------------------------------------
    def new_workdir(self, name: str) -> Path:
        """A fresh folder the binary can read and write; returns its host path."""
        if self.mode == "chroot":
            base = self.root / "tmp"
            base.mkdir(exist_ok=True)
            d = base / f"bsseg-{name}-{uuid.uuid4().hex[:8]}"
            d.mkdir()
            return d
        return Path(tempfile.mkdtemp(prefix=f"bsseg-{name}-"))

    def inner(self, host_path: Path | str) -> str:
        """The path the binary sees for a host path inside a work folder."""
        p = Path(host_path).resolve()
        if self.mode == "chroot":
            return "/" + str(p.relative_to(self.root.resolve()))
        return str(p)

    # -- running ----------------------------------------------------------------------------
    def run(self, args: list[str], *, profile: Path, cwd: Path | None = None) -> Result:
        """Run `blender ARGS` with the user profile (config, scripts, extensions) in `profile`."""
        env = {
            "PATH": "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin",
            "HOME": self.inner(profile),
            "LANG": "C.UTF-8",
            "TMPDIR": self.inner(profile),
            "BLENDER_USER_RESOURCES": self.inner(profile / "resources"),
        }
        if self.mode == "chroot":
            inner_cwd = self.inner(cwd) if cwd else "/"
            # `env -i` inside the root: nothing of the host's (venv, PYTHONPATH) leaks into Blender.
            cmd = ["chroot", str(self.root), "/usr/bin/env", "-i",
                   *[f"{k}={v}" for k, v in env.items()],
                   "sh", "-c", 'cd "$0" && exec blender "$@"', inner_cwd, *args]
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT_S,
                                  stdin=subprocess.DEVNULL, check=False)
        else:
            proc = subprocess.run(["blender", *args], capture_output=True, text=True, env=env,
                                  cwd=str(cwd) if cwd else None, timeout=RUN_TIMEOUT_S,
                                  stdin=subprocess.DEVNULL, check=False)
        return Result(args, proc.returncode, proc.stdout, proc.stderr)

    # -- a real window (Xvfb) ------------------------------------------------------------------
    GUI_TOOLS = ("usr/bin/Xvfb", "usr/bin/import", "usr/bin/convert")

    def gui_missing(self) -> str | None:
        """Why a windowed run is impossible here (None: Xvfb and ImageMagick are there)."""
        base = self.root if self.mode == "chroot" else Path("/")
        missing = [t for t in self.GUI_TOOLS if not os.path.lexists(base / t)]   # links into the root
        if missing:
            return (f"no {', '.join('/' + m for m in missing)}{' in ' + str(self.root) if self.root else ''} "
                    "(Debian's xvfb and imagemagick: scripts/setup_blender_binary.sh installs them)")
        return None

    def run_windowed(self, args: list[str], *, profile: Path, size=(1600, 900), display: int = 0) -> Result:
        """`blender ARGS` with a window: an Xvfb server (software OpenGL) started for the run."""
        display = display or 90 + os.getpid() % 9
        w, h = size
        script = ('Xvfb :$D -screen 0 ${W}x${H}x24 -nolisten tcp >"$HOME/xvfb.log" 2>&1 & xpid=$!; '
                  'i=0; while [ ! -e /tmp/.X11-unix/X$D ] && [ $i -lt 100 ]; do sleep 0.1; i=$((i+1)); done; '
                  'DISPLAY=:$D blender "$@"; rc=$?; kill $xpid 2>/dev/null; wait $xpid 2>/dev/null; exit $rc')
        env = {"PATH": "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin", "HOME": self.inner(profile),
               "LANG": "C.UTF-8", "TMPDIR": self.inner(profile), "BLENDER_USER_RESOURCES": self.inner(profile / "resources"),
               "D": str(display), "W": str(w), "H": str(h), "LIBGL_ALWAYS_SOFTWARE": "1"}
        if self.mode == "chroot":
            cmd = ["chroot", str(self.root), "/usr/bin/env", "-i", *[f"{k}={v}" for k, v in env.items()],
                   "sh", "-c", script, "blender-window", *args]
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT_S,
                                  stdin=subprocess.DEVNULL, check=False)
        else:
            proc = subprocess.run(["sh", "-c", script, "blender-window", *args], capture_output=True, text=True,
                                  env=env, timeout=RUN_TIMEOUT_S, stdin=subprocess.DEVNULL, check=False)
        return Result(args, proc.returncode, proc.stdout, proc.stderr)

    def python(self, script: Path, script_args: list[str], *, profile: Path, blend: Path | None = None,
               extension: bool = False) -> Result:
        """`blender -b --factory-startup [--addons EXT] [BLEND] --python SCRIPT -- ARGS`."""
        args = ["-b", "--factory-startup"]
        if extension:
            args += ["--addons", EXT_MODULE]
        if blend is not None:
            args.append(self.inner(blend))
        args += ["--python-exit-code", "17", "--python", self.inner(script), "--", *script_args]
        return self.run(args, profile=profile)


def binary_builder(blender: RealBlender) -> str | None:
    """blender_ext.py of the real binary itself (a stdlib-only script: build, validate,
    server-generate), as a host path."""
    tail = "scripts/addons_core/bl_pkg/cli/blender_ext.py"
    if blender.mode == "chroot":
        patterns = [f"{blender.root}/usr/share/blender/{tail}", f"{blender.root}/usr/share/blender/*/{tail}"]
    else:   # a distribution package, or an official build (<dir>/blender + <dir>/<version>/scripts)
        exe = os.path.realpath(shutil.which("blender") or "/usr/bin/blender")
        patterns = [f"/usr/share/blender/{tail}", f"/usr/share/blender/*/{tail}", f"{os.path.dirname(exe)}/*/{tail}"]
    hits = sorted(h for p in patterns for h in glob.glob(p))
    return hits[-1] if hits else None


def resolve_blender() -> RealBlender | str:
    """The configured binary, or the reason there is none."""
    env = _read_env_file()
    mode = env.get("BSSEG_BLENDER_MODE", "")
    root_s = os.environ.get("BSSEG_BLENDER_ROOT") or env.get("BSSEG_BLENDER_ROOT") or ""
    if mode == "native":
        if shutil.which("blender") is None:
            return f"{ENV_FILE} says native but there is no `blender` on PATH"
        return RealBlender("native", None, env.get("BSSEG_BLENDER_VERSION", "?"))
    root = Path(root_s) if root_s else DEFAULT_ROOT
    if not (root / ".bsseg-ready").is_file():
        return f"no Blender binary set up (no {root}/.bsseg-ready, no native entry in {ENV_FILE})"
    if os.geteuid() != 0:
        return f"Blender root {root} needs root to chroot into; this test runs as uid {os.geteuid()}"
    return RealBlender("chroot", root, env.get("BSSEG_BLENDER_VERSION", "?"))
