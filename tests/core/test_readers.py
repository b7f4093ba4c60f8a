"""Readers: CRLF files, channel layout, and one clear error per kind of malformed file."""

import numpy as np
import pytest

from bs_segment import MotionFileError, read_motion
from bs_segment.io import read_amc, read_asf, read_bvh

ASF = """# test skeleton
:version 1.10
:name test
:units
  mass 1.0
  length 0.45
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name hip
     direction 0 -1 0
     length 5
     axis 0 0 20  XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
     id 2
     name knee
     direction 0 -1 0
     length 4
     axis 0 0 0  XYZ
    dof rx
    limits (0 170)
  end
  begin
     id 3
     name hand
     direction 1 0 0
     length 2
     axis 0 0 0  XYZ
  end
:hierarchy
  begin
    root hip hand
    hip knee
  end
"""


def amc_text(frames=3):
    out = ["#!OML:ASF test.asf", ":FULLY-SPECIFIED", ":DEGREES"]
    for f in range(1, frames + 1):
        out += [str(f), f"root 1 2 {f} 10 20 30", f"hip {f} {2 * f} {3 * f}", f"knee {10 * f}"]
    return "\r\n".join(out) + "\r\n"


@pytest.fixture
def files(tmp_path):
    asf = tmp_path / "t.asf"
    asf.write_bytes(ASF.replace("\n", "\r\n").encode())
    amc = tmp_path / "t_01.amc"
    amc.write_bytes(amc_text().encode())
    return asf, amc


def test_asf_skeleton(files):
    skel = read_asf(files[0])
    assert skel.dof_bones() == ["root", "hip", "knee"]
    assert skel.bones["hip"].dofs == ("rx", "ry", "rz")
    assert skel.bones["hip"].axis.tolist() == [0, 0, 20]
    assert skel.bones["knee"].parent == "hip" and skel.bones["hand"].parent == "root"
    assert skel.bones["hip"].limits[1] == (-70.0, 70.0)
    assert skel.length_to_m == pytest.approx(0.0254 / 0.45)


def test_amc_with_skeleton_crlf(files):
    m = read_amc(files[1], asf=files[0])
    assert m.values.shape == (3, 10)
    assert m.frame_start == 1
    assert m.channels[:6] == ["root.tx", "root.ty", "root.tz", "root.rx", "root.ry", "root.rz"]
    assert m.values[1, 6:].tolist() == [2, 4, 6, 20]
    hip = next(j for j in m.joints if j.name == "hip")
    assert hip.kind == "euler" and hip.order == "XYZ" and hip.channels == (6, 7, 8)
    assert [j.name for j in m.joints if j.is_root] == ["root.position", "root"]


def test_amc_without_skeleton_takes_first_frame_layout(files):
    m = read_amc(files[1])
    assert m.values.shape == (3, 10)
    assert m.channels[6:] == ["hip.rx", "hip.ry", "hip.rz", "knee.rx"]


def test_read_motion_finds_subject_asf(tmp_path, files):
    (tmp_path / "t.asf").rename(tmp_path / "t.asf")
    m = read_motion(files[1])
    assert m.meta["skeleton"].endswith("t.asf")


def test_radians_are_converted(tmp_path, files):
    amc = tmp_path / "r_01.amc"
    amc.write_text(amc_text().replace(":DEGREES", ":RADIANS"))
    m = read_amc(amc, asf=files[0])
    assert m.values[0, 6] == pytest.approx(np.degrees(1.0))
    assert m.values[0, 0] == 1.0  # translations are not angles


@pytest.mark.parametrize("edit, message, line", [
    (lambda t: t.replace("knee 30\r\n", ""), "truncated", 12),  # the frame's number line
    (lambda t: t.replace("hip 2 4 6", "hip 2 4"), "has 2 values, expected 3", 10),
    (lambda t: t.replace("hip 2 4 6", "hip 2 x 6"), "'x' is not a number", 10),
    (lambda t: t.replace("knee 20", "elbow 20"), "unknown bone 'elbow'", 11),
    (lambda t: t.replace("\r\n3\r\n", "\r\n5\r\n"), "frame 5 follows frame 2", 12),
    (lambda t: "", "empty file", None),
    (lambda t: t.replace("\r\n3\r\n", "\r\n\u00b3\r\n"), "'\u00b3' is not a frame number (digits 0-9)", 12),
])
def test_malformed_amc(tmp_path, files, edit, message, line):
    bad = tmp_path / "bad.amc"
    bad.write_bytes(edit(amc_text()).encode())
    with pytest.raises(MotionFileError) as err:
        read_amc(bad, asf=files[0])
    assert message in str(err.value)
    assert err.value.line == line
    assert str(bad) in str(err.value)


def test_missing_file():
    with pytest.raises(MotionFileError, match="no such file"):
        read_motion("/nonexistent/x.amc")


def test_unsupported_extension(tmp_path):
    p = tmp_path / "x.fbx"
    p.write_text("x")
    with pytest.raises(MotionFileError, match="unsupported file type"):
        read_motion(p)


BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 5 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
  JOINT Leg
  {
    OFFSET 1 0 0
    CHANNELS 3 Xrotation Yrotation Zrotation
    End Site
    {
      OFFSET 0 -5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 1 2 3 4 5 10 20 30 40 50 60
0 1 2 3 4 5 11 21 31 41 51 61
"""


def test_bvh_channel_order(tmp_path):
    p = tmp_path / "a.bvh"
    p.write_bytes(BVH.replace("\n", "\r\n").encode())
    m = read_bvh(p)
    assert m.values.shape == (2, 12)
    assert m.fps == pytest.approx(30.0, rel=1e-4)
    spine = next(j for j in m.joints if j.name == "Spine")
    # listed Z X Y means R = Rz Rx Ry: Y is applied first
    assert spine.order == "YXZ" and spine.channels == (8, 7, 6)
    leg = next(j for j in m.joints if j.name == "Leg")
    assert leg.order == "ZYX"
    assert [j.name for j in m.joints if j.is_root] == ["Hips.position", "Hips"]


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("Frames: 2", "Frames: 3"), "truncated"),
    (lambda t: t.replace("11 21 31", "11 21"), "expected 12"),
    (lambda t: t.replace("11 21 31", "11 abc 31"), "text where numbers belong"),
    (lambda t: t.replace("Zrotation Xrotation Yrotation\n    End", "Zrotation Xrotation Wrotation\n    End"),
     "unknown channel"),
    (lambda t: t.split("MOTION")[0], "no MOTION"),
])
def test_malformed_bvh(tmp_path, edit, message):
    p = tmp_path / "bad.bvh"
    p.write_text(edit(BVH))
    with pytest.raises(MotionFileError, match=message):
        read_bvh(p)


def test_csv_and_npy(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("frame,a,b\r\n10,1,2\r\n11,3,4\r\n")
    m = read_motion(p, fps=30)
    assert m.frame_start == 10 and m.channels == ["a", "b"] and m.values.tolist() == [[1, 2], [3, 4]]
    q = tmp_path / "a.npy"
    np.save(q, np.arange(6.0).reshape(3, 2))
    assert read_motion(q, fps=60).values.shape == (3, 2)
    with pytest.raises(MotionFileError, match="no frame rate"):
        read_motion(q)
    bad = tmp_path / "b.csv"
    bad.write_text("1,2\n3,oops\n")
    with pytest.raises(MotionFileError, match="'oops' is not a number") as err:
        read_motion(bad, fps=30)
    assert err.value.line == 2


def test_cmu_trial_layout(cmu_dir):
    m = read_motion(cmu_dir / "86_01.amc")
    assert m.values.shape == (4579, 62) and m.frame_start == 1 and m.fps == 120.0
    from bs_segment.features import pose_features
    X, names = pose_features(m, rotation="euler")
    assert X.shape == (4579, 56)  # the paper's 56 joint angles, root excluded


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("    hip knee\n", "    hip knee\n    knee hip\n"), "two parents"),
    (lambda t: t.replace("    root hip hand\n    hip knee\n", "    root hand\n    hip knee\n    knee hip\n"), "a loop"),
    (lambda t: t.replace("    root hip hand\n", "    root hand\n"), "not in the :hierarchy"),
    (lambda t: t.replace("name knee", "name knee\n     bogus 1"), "unknown bone keyword"),
])
def test_malformed_asf(tmp_path, edit, message):
    p = tmp_path / "bad.asf"
    p.write_text(edit(ASF))
    with pytest.raises(MotionFileError, match=message):
        read_asf(p)


def test_amc_values_for_a_bone_without_dofs(tmp_path, files):
    bad = tmp_path / "bad.amc"
    bad.write_bytes(amc_text().replace("knee 10\r\n", "knee 10\r\nhand 1\r\n").encode())
    with pytest.raises(MotionFileError, match="'hand' has no dof"):
        read_amc(bad, asf=files[0])


# -- the one-pass reader (amc._read_fast) against the line-by-line one (amc._read_lines) --------

def _both_readers(path, asf, monkeypatch):
    """What read_amc gives (values or the error text), with the one-pass reader and without it."""
    from bs_segment.io import amc

    def outcome():
        try:
            m = read_amc(path, asf=asf)
        except MotionFileError as exc:
            return str(exc)
        return m.values.tolist(), m.channels, m.frame_start
    fast = outcome()
    with monkeypatch.context() as mp:
        mp.setattr(amc, "_CHUNK_FRAMES", 2)                 # frames checked and parsed in pieces
        assert outcome() == fast
        mp.setattr(amc, "_read_fast", lambda *args: None)
        slow = outcome()
    return fast, slow


def test_one_pass_reader_reads_a_plain_file(files, monkeypatch):
    from bs_segment.io import amc
    expected = read_amc(files[1], asf=files[0])
    monkeypatch.setattr(amc, "_read_lines", lambda *args: pytest.fail("the plain file went line by line"))
    for asf in (files[0], None):
        m = read_amc(files[1], asf=asf)
        assert m.values.tolist() == expected.values.tolist() and m.frame_start == 1


@pytest.mark.parametrize("edit", [
    lambda t: t,
    lambda t: t.replace("\r\n", "\n"),                                  # LF
    lambda t: t.replace("\r\n", "\n").rstrip("\n"),                     # no newline at the end
    lambda t: t.replace("hip 2 4 6", "  hip\t2   4 6  "),                # spaces and tabs
    lambda t: t.replace("\r\n1\r\n", "\r\n0041\r\n").replace("\r\n2\r\n", "\r\n42\r\n").replace("\r\n3\r\n", "\r\n43\r\n"),
    lambda t: t.replace("hip 2 4 6", "hip 2e0 +4.0 6.").replace("knee 30", "knee -.3E2"),
    lambda t: t.replace(":DEGREES", ":RADIANS"),
    lambda t: t.replace(":DEGREES", "# a comment\r\n\r\n:DEGREES"),
    lambda t: t.replace("knee 20\r\n", "knee 20\r\n# between frames\r\n"),  # comment in the frames
    lambda t: t.replace("knee 20\r\n", "knee 20\r\n\r\n"),                 # blank line in the frames
    lambda t: t.replace("hip 2 4 6\r\nknee 20", "knee 20\r\nhip 2 4 6"),   # bones in another order
    lambda t: t.replace("root 1 2 1", "hip 1 2 3\r\nroot 1 2 1").replace("hip 1 2 3\r\nknee 10", "knee 10"),
    lambda t: t.replace("hip 2 4 6", "hip 2 4\r\n6"),                    # a line break moved
    lambda t: t.replace("hip 2 4 6\r\nknee 20", "hip 2 4\r\n6 knee 20"),
    lambda t: t.replace("hip 2 4 6\r\nknee 20", "hip 2 4 6 knee\r\n20"),
    lambda t: t.replace("hip 2 4 6", "hip2 4 6 1"),
    lambda t: t.replace("hip 2 4 6", "hi p 2 4 6"),
    lambda t: t.replace("hip 2 4 6", "hipx 2 4 6"),
    lambda t: t.replace("hip 2 4 6", "hip 2 4 6\x0c"),
    lambda t: t.replace("hip 2 4 6", "hip 2 4\x0c6"),                    # a form feed ends a line
    lambda t: t.replace("hip 2 4 6", "hip 2 4\r6"),                      # so does a lone CR
    lambda t: t.replace("hip 2 4 6", "hip 2 4\u00a06"),
    lambda t: t.replace("hip 2 4 6", "hip 2 1_0 6"),
    lambda t: t.replace("hip 2 4 6", "hip 2 0x1 6"),
    lambda t: t.replace("hip 2 4 6", "hip 2 nan 6"),
    lambda t: t.replace("hip 2 4 6", "hip 2 4 6;"),
    lambda t: t.replace("\r\n2\r\n", "\r\n+2\r\n"),
    lambda t: t.replace("\r\n2\r\n", "\r\n2.0\r\n"),
    lambda t: t.replace("\r\n2\r\n", "\r\n\u00b2\r\n"),                  # superscript two
    lambda t: t.replace("\r\n3\r\n", "\r\n3 \r\n4\r\n"),
    lambda t: t.replace("\r\n1\r\n", "\r\n1\r\nroot 1 2 3 4 5 6\r\n", 1),  # a bone twice
    lambda t: t.replace("knee 10\r\n", ""),
    lambda t: t + "4\r\n",
    lambda t: t.replace(":FULLY-SPECIFIED", "root 1 2 3 4 5 6"),
], ids=lambda e: "")
def test_one_pass_and_line_readers_agree(tmp_path, files, monkeypatch, edit):
    p = tmp_path / "e_01.amc"
    p.write_bytes(edit(amc_text()).encode())
    for asf in (files[0], None):
        fast, slow = _both_readers(p, asf, monkeypatch)
        assert fast == slow


def test_one_pass_and_line_readers_agree_on_random_damage(tmp_path, files, monkeypatch):
    """300 seeded one-byte edits (changed, inserted, deleted) of a valid file: the same
    values or the same error, with the skeleton and without."""
    rng = np.random.default_rng(7)
    good = amc_text(6).encode()
    alphabet = b"0123456789 .-+eE\r\n\txhiprootkne#:\xc2\xb3"
    p = tmp_path / "f_01.amc"
    for _ in range(300):
        data = bytearray(good)
        at = int(rng.integers(len(data)))
        how = rng.integers(3)
        byte = alphabet[int(rng.integers(len(alphabet)))]
        if how == 0:
            data[at] = byte
        elif how == 1:
            data.insert(at, byte)
        else:
            del data[at]
        p.write_bytes(bytes(data))
        for asf in (files[0], None):
            fast, slow = _both_readers(p, asf, monkeypatch)
            assert fast == slow, bytes(data)


def test_asf_units_length_must_be_positive_and_bone_length_not_negative(tmp_path):
    p = tmp_path / "u.asf"
    p.write_text(ASF.replace("  length 0.45", "  length 0"))
    with pytest.raises(MotionFileError, match=":units length must be a positive number, got 0") as err:
        read_asf(p)
    assert err.value.line == 6
    p.write_text(ASF.replace("length 5", "length -5"))
    with pytest.raises(MotionFileError, match="bone length must be 0 or more, got -5") as err:
        read_asf(p)
    assert err.value.line == 18
    p.write_text(ASF.replace("length 5", "length 0"))     # a joint without extent is legal
    assert read_asf(p).bones["hip"].length == 0.0
