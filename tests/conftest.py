"""Shared test helpers: where the project and the shared CMU data are, and a folder's state."""

import hashlib
import os
import stat
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SHARED = Path(os.environ.get("BSSEG_SHARED", ROOT.parent / "shared"))
CMU = SHARED / "data" / "cmu86"


@pytest.fixture
def cmu_dir():
    """The CMU subject 86 folder from ../shared, or skip with the reason."""
    if not (CMU / "86_01.amc").is_file():
        pytest.skip(f"CMU data not found at {CMU} (set BSSEG_SHARED to the shared/ folder)")
    return CMU


def _folder_state(folder):
    """Every entry below ``folder`` by relative path: a link's target; a file's mode and a
    digest of its bytes; any other entry's kind and mode."""
    out = {}
    for p in sorted(folder.rglob("*")):
        st = os.lstat(p)
        if stat.S_ISLNK(st.st_mode):
            entry = ("link", os.readlink(p))
        elif stat.S_ISREG(st.st_mode):
            entry = ("file", stat.S_IMODE(st.st_mode), hashlib.sha256(p.read_bytes()).hexdigest())
        else:
            entry = (stat.S_IFMT(st.st_mode), stat.S_IMODE(st.st_mode))
        out[str(p.relative_to(folder))] = entry
    return out


@pytest.fixture
def folder_state():
    """``folder_state(folder)``: what is in the folder, to compare before and after a call."""
    return _folder_state
