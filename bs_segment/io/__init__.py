"""Readers for motion files: Acclaim ASF/AMC, BVH and plain arrays."""

from __future__ import annotations

import os

from ..errors import MotionError, MotionFileError
from ..motion import check_fps
from .amc import CMU_FPS, read_amc
from .array import read_array
from .asf import Bone, Skeleton, read_asf
from ._text import hash_reads
from .bvh import read_bvh

__all__ = ["read_motion", "input_files", "hash_reads", "read_amc", "read_asf", "read_bvh", "read_array", "Skeleton", "Bone", "CMU_FPS"]


def read_motion(path, *, asf=None, fps=None):
    """Read any supported motion file by its extension.

    Parameters
    ----------
    path : path-like
        ``.amc``, ``.bvh``, ``.npy`` or ``.csv``.
    asf : path-like, optional
        Skeleton for an AMC file. When omitted, a single ``.asf`` beside the AMC file
        whose name is the AMC's subject prefix (``86.asf`` for ``86_01.amc``) is used.
    fps : float, optional
        Frame rate: required for arrays; for AMC it defaults to CMU's 120; BVH has its own.
    """
    p = os.fspath(path)
    ext = os.path.splitext(p)[1].lower()
    if fps is not None:
        try:
            fps = check_fps(fps)
        except MotionError as exc:
            raise MotionFileError(p, str(exc)) from None
    if ext == ".amc":
        if asf is None:
            asf = _sibling_asf(p)
        return read_amc(p, asf=asf, fps=CMU_FPS if fps is None else fps)
    if ext == ".bvh":
        m = read_bvh(p)
        if fps is not None:
            m.fps = float(fps)
        return m
    if ext in (".npy", ".csv"):
        return read_array(p, fps=fps)
    raise MotionFileError(p, f"unsupported file type {ext or '(none)'!r}: use .amc, .bvh, .npy or .csv")


def input_files(path, *, asf=None):
    """The files :func:`read_motion` reads for ``path`` (the motion, and an AMC's skeleton)."""
    p = os.fspath(path)
    files = [p]
    if os.path.splitext(p)[1].lower() == ".amc":
        skel = asf if asf is not None else _sibling_asf(p)
        if skel is not None and not hasattr(skel, "bones"):
            files.append(os.fspath(skel))
    return files


def _sibling_asf(amc_path):
    folder = os.path.dirname(os.path.abspath(amc_path))
    stem = os.path.basename(amc_path).rsplit(".", 1)[0]
    subject = stem.split("_", 1)[0]
    cand = os.path.join(folder, subject + ".asf")
    return cand if os.path.isfile(cand) else None
