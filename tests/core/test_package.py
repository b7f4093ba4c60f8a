"""`pip install .` gives the core package and the `bs-segment` command, nothing of the Blender extension."""

import shutil
import subprocess
import sys
from pathlib import Path

import bs_segment

ROOT = Path(__file__).resolve().parents[2]


def test_pip_install_gives_the_core_and_the_command(tmp_path):
    # Built from a copy: pip builds in the source tree and would leave build/ and egg-info there.
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "bs_segment", src / "bs_segment", ignore=shutil.ignore_patterns("__pycache__"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py, cmd = venv / "bin" / "python", venv / "bin" / "bs-segment"
    r = subprocess.run([str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check", str(src)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    r = subprocess.run([str(cmd), "--version"], capture_output=True, text=True, cwd=elsewhere)
    assert r.returncode == 0 and r.stdout.strip() == f"bs_segment {bs_segment.__version__}", r.stderr
    r = subprocess.run([str(cmd), "library", "--help"], capture_output=True, text=True, cwd=elsewhere)
    assert r.returncode == 0 and "--dask" in r.stdout
    # the command names itself as it was called: the console script, or the module
    assert r.stdout.startswith("usage: bs-segment library "), r.stdout[:200]
    r = subprocess.run([str(cmd), "--help"], capture_output=True, text=True, cwd=elsewhere)
    assert r.returncode == 0 and r.stdout.startswith("usage: bs-segment "), r.stdout[:200]
    r = subprocess.run([str(py), "-m", "bs_segment", "--help"], capture_output=True, text=True, cwd=elsewhere)
    assert r.returncode == 0 and r.stdout.startswith("usage: python -m bs_segment "), r.stdout[:200]
    r = subprocess.run([str(cmd), "segment"], capture_output=True, text=True, cwd=elsewhere)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and r.stderr.startswith("error: "), r.stderr
    r = subprocess.run([str(cmd), "library", str(elsewhere), "--out", str(tmp_path / "out")],
                       capture_output=True, text=True, cwd=elsewhere)
    assert r.returncode == 2 and r.stderr.startswith("error: no takes")
    code = ("import importlib.metadata as md, importlib.util as u, bs_segment, bs_segment.io;"
            "print(bs_segment.__file__);"
            "print(sorted(r.split(';')[0].strip() for r in md.requires('bs_segment')));"
            "print([m for m in ('operators', 'ui', 'dask') if u.find_spec(m)])")
    r = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=elsewhere)
    assert r.returncode == 0, r.stderr
    where, requires, extension = r.stdout.splitlines()
    assert str(venv) in where
    # numpy is the only runtime dependency; dask comes only with the [dask] extra
    assert requires == "['dask[distributed]>=2023.1', 'numpy>=1.24']"
    assert extension == "[]"
