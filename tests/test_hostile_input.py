"""`game` against hostile input: every malformed file and bad argument gets exit 2, one line on stderr
(captured at the file-descriptor level, so open3d's own prints would show), and leaves outputs that
existed before byte for byte as they were; internal errors exit 1 with one line, Ctrl-C 130.
A corpus of malformed files is generated here, plus seeded truncations and byte flips of valid
PLY and PCD files written by open3d."""

from __future__ import annotations

import json
import os
import stat

import numpy as np
import pytest

from pymodel import cli, mapping
from pymodel.apps import io

FAST = ["--k", "2", "--backend", "float", "--km-iters", "1", "--em-iters", "1", "--quiet"]
OLD_MAP = b"old map, must survive\n"
OLD_REPORT = b'{"old": "report"}\n'


@pytest.fixture(scope="module")
def clouds(tmp_path_factory):
    """Valid files (written by open3d, not by our code) and the points in them."""
    import open3d as o3d

    d = tmp_path_factory.mktemp("clouds")
    pts = np.random.default_rng(7).normal(size=(500, 3))
    pc = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts))
    files = {}
    for name, kw in {"bin.ply": dict(write_ascii=False), "asc.ply": dict(write_ascii=True),
                     "bin.pcd": dict(write_ascii=False), "asc.pcd": dict(write_ascii=True)}.items():
        o3d.io.write_point_cloud(str(d / name), pc, **kw)
        files[name] = (d / name).read_bytes()
    files["ok.xyz"] = "".join(f"{x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in pts).encode()
    return files, pts


def run(argv, capfd):
    rc = cli.main(argv)
    out, err = capfd.readouterr()
    return rc, out, err


def with_old_outputs(tmp_path):
    m, r = tmp_path / "old.gmm", tmp_path / "old.json"
    m.write_bytes(OLD_MAP)
    r.write_bytes(OLD_REPORT)
    return m, r


def assert_refused(rc, err, tmp_path, m, r, what):
    lines = err.strip().splitlines()
    assert rc == 2, (what, rc, err)
    assert len(lines) == 1 and lines[0].startswith("game: error:"), (what, err)
    assert m.read_bytes() == OLD_MAP and r.read_bytes() == OLD_REPORT, what
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], what  # no temporary left


def malformed(files: dict) -> dict[str, tuple[str, bytes, list[str]]]:
    """name -> (file name, content, extra arguments)."""
    bply, aply, bpcd, apcd = files["bin.ply"], files["asc.ply"], files["bin.pcd"], files["asc.pcd"]
    hdr_end = bply.index(b"end_header\n") + len(b"end_header\n")
    body = len(bply) - hdr_end
    ahdr = aply.index(b"end_header\n") + len(b"end_header\n")
    arows = aply[ahdr:].split(b"\n")
    phdr = bpcd.index(b"DATA binary\n") + len(b"DATA binary\n")
    xyz = files["ok.xyz"].split(b"\n")
    return {
        "binary PLY cut off mid-body": ("cut.ply", bply[: hdr_end + body // 2], []),
        "binary PLY with its header's count doubled": (
            "double.ply", bply.replace(b"element vertex 500", b"element vertex 1000"), []),
        "binary PLY with its header's count halved (extra body)": (
            "half.ply", bply.replace(b"element vertex 500", b"element vertex 250"), []),
        "ASCII PLY with fewer rows than its header": ("few.ply", aply[:ahdr] + b"\n".join(arows[:250]) + b"\n", []),
        "ASCII PLY with a text row": ("text.ply", aply[:ahdr] + b"1 2 x\n" + b"\n".join(arows[1:]), []),
        "PLY without z": ("noz.ply", aply.replace(b"property double z\n", b""), []),
        "PLY with an unknown format": ("fmt.ply", aply.replace(b"format ascii 1.0", b"format ebcdic 1.0"), []),
        "PLY whose header never ends": ("noend.ply", b"ply\nformat ascii 1.0\nelement vertex 1\n", []),
        "PLY with a bad property type": ("ptype.ply", aply.replace(b"property double x", b"property real x"), []),
        "binary PCD cut off": ("cut.pcd", bpcd[: phdr + (len(bpcd) - phdr) // 3], []),
        "binary PCD with extra bytes": ("extra.pcd", bpcd + b"\0" * 24, []),
        "PCD whose POINTS disagrees with WIDTH x HEIGHT": ("pts.pcd", apcd.replace(b"POINTS 500", b"POINTS 400"), []),
        "ASCII PCD with fewer rows than POINTS": ("few.pcd", b"\n".join(apcd.split(b"\n")[:-100]) + b"\n", []),
        "PCD with an unknown DATA kind": ("data.pcd", apcd.replace(b"DATA ascii", b"DATA zipped"), []),
        "PCD without FIELDS z": ("noz.pcd", apcd.replace(b"FIELDS x y z", b"FIELDS x y w"), []),
        "PCD with SIZE 3 floats": ("size.pcd", apcd.replace(b"SIZE 8 8 8", b"SIZE 3 3 3").replace(
            b"SIZE 4 4 4", b"SIZE 3 3 3"), []),
        ".xyz with a text row": ("text.xyz", b"\n".join(xyz[:10] + [b"hello world again"] + xyz[10:]), []),
        ".xyz with a row of two numbers": ("two.xyz", b"\n".join(xyz[:10] + [b"1.0 2.0"] + xyz[10:]), []),
        ".pts whose count disagrees": ("n.pts", b"600\n" + files["ok.xyz"], []),
        "binary junk as .xyz": ("junk.xyz", bytes(range(256)) * 4, []),
        "an empty file": ("empty.ply", b"", []),
        "NaN points without --drop-invalid": ("nan.xyz", files["ok.xyz"] + b"nan 0 0\n", []),
        "--n 0": ("ok.xyz", files["ok.xyz"], ["--n", "0"]),
        "--n 1 (unreachable)": ("ok.xyz", files["ok.xyz"], ["--n", "1"]),
        "--n 2 (unreachable)": ("ok.xyz", files["ok.xyz"], ["--n", "2"]),
        "--n not a number": ("ok.xyz", files["ok.xyz"], ["--n", "many"]),
        "--tol -1": ("ok.xyz", files["ok.xyz"], ["--tol", "-1"]),
        "--tol nan": ("ok.xyz", files["ok.xyz"], ["--tol", "nan"]),
        "--var-floor inf": ("ok.xyz", files["ok.xyz"], ["--var-floor", "inf"]),
        "--km-iters -1": ("ok.xyz", files["ok.xyz"], ["--km-iters", "-1"]),
        "--clock-mhz 0": ("ok.xyz", files["ok.xyz"], ["--clock-mhz", "0"]),
        "--seed -3": ("ok.xyz", files["ok.xyz"], ["--seed", "-3"]),
        "--max-depth on a point file": ("ok.xyz", files["ok.xyz"], ["--max-depth", "3"]),
        "unknown preset": ("ok.xyz", files["ok.xyz"], ["--preset", "exp9"]),
    }


def test_malformed_files_and_arguments_are_refused(tmp_path, capfd, clouds):
    files, _ = clouds
    m, r = with_old_outputs(tmp_path)
    src = tmp_path / "in"
    src.mkdir()
    for what, (name, data, extra) in malformed(files).items():
        f = src / name
        f.write_bytes(data)
        argv = ["fit", str(f), *FAST, *extra, "--out", str(m), "--report", str(r)]
        if "--preset" in extra:
            argv[argv.index("float")] = "fixed"
        rc, _, err = run(argv, capfd)
        assert_refused(rc, err, tmp_path, m, r, what)


def test_skip_bad_rows_skips_them(tmp_path, capfd, clouds):
    files, pts = clouds
    xyz = files["ok.xyz"].split(b"\n")
    f = tmp_path / "text.xyz"
    f.write_bytes(b"\n".join(xyz[:10] + [b"hello world again", b"1 2"] + xyz[10:]))
    assert io.load_cloud(f, skip_bad_rows=True).shape == (500, 3)
    with pytest.raises(io.InputError, match="line 11"):
        io.load_cloud(f)
    rc, _, err = run(["fit", str(f), *FAST, "--skip-bad-rows"], capfd)
    assert rc == 0, err


def test_valid_files_read_exactly(clouds, tmp_path):
    """The checks let every valid variant through, with every point, in order."""
    files, pts = clouds
    for name in ("bin.ply", "asc.ply", "bin.pcd", "asc.pcd", "ok.xyz"):
        f = tmp_path / name
        f.write_bytes(files[name])
        got = io.load_cloud(f)
        assert got.shape == (500, 3), name
        assert np.allclose(got, pts, atol=1e-5), name


def test_outputs_that_cannot_be_written_are_refused_before_the_fit(tmp_path, capfd, clouds, monkeypatch):
    files, _ = clouds
    src = tmp_path / "c.xyz"
    src.write_bytes(files["ok.xyz"])
    m, r = with_old_outputs(tmp_path)
    called = []
    monkeypatch.setattr(mapping, "fit_with_report", lambda *a, **k: called.append(1))
    ro = tmp_path / "ro.gmm"
    ro.write_bytes(OLD_MAP)
    ro.chmod(0o444)
    (tmp_path / "adir").mkdir()
    (tmp_path / "afile").write_bytes(b"")
    cases = {
        "--out at a read-only file": ["--out", str(ro)],
        "--out at a directory": ["--out", str(tmp_path / "adir")],
        "--report in a folder that is a file": ["--out", str(m), "--report", str(tmp_path / "afile" / "r.json")],
        "--plot in a folder that is a file": ["--report", str(r), "--plot", str(tmp_path / "afile" / "p.png")],
        "the same file twice": ["--out", str(m), "--report", str(m)],
    }
    for what, extra in cases.items():
        rc, _, err = run(["fit", str(src), *FAST, *extra], capfd)
        assert_refused(rc, err, tmp_path, m, r, what)
        assert ro.read_bytes() == OLD_MAP and stat.S_IMODE(ro.stat().st_mode) == 0o444, what
    assert not called  # refused before any work


def test_a_run_that_fails_while_writing_leaves_previous_outputs(tmp_path, capfd, clouds, monkeypatch):
    files, _ = clouds
    src = tmp_path / "c.xyz"
    src.write_bytes(files["ok.xyz"])
    m, r = with_old_outputs(tmp_path)
    from pymodel.apps import plot

    def broken(path, *a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(plot, "plot_map", broken)
    rc, _, err = run(["fit", str(src), *FAST, "--out", str(m), "--report", str(r), "--plot",
                      str(tmp_path / "p.png")], capfd)
    assert rc == 1 and len(err.strip().splitlines()) == 1 and "internal error" in err
    assert m.read_bytes() == OLD_MAP and r.read_bytes() == OLD_REPORT
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.xyz", "old.gmm", "old.json"]


def test_interrupt_and_internal_errors_exit_codes(tmp_path, capfd, clouds, monkeypatch):
    files, _ = clouds
    src = tmp_path / "c.xyz"
    src.write_bytes(files["ok.xyz"])
    m, r = with_old_outputs(tmp_path)

    def interrupt(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(mapping, "fit_with_report", interrupt)
    rc, _, err = run(["fit", str(src), *FAST, "--out", str(m)], capfd)
    assert rc == 130 and err.strip().splitlines() == ["game: error: interrupted (Ctrl-C); outputs left as they were"]

    def bug(*a, **k):
        raise KeyError("a bug, not a user error")

    monkeypatch.setattr(mapping, "fit_with_report", bug)
    rc, _, err = run(["fit", str(src), *FAST, "--out", str(m)], capfd)
    assert rc == 1 and len(err.strip().splitlines()) == 1 and "internal error: KeyError" in err
    with pytest.raises(KeyError):
        cli.main(["fit", str(src), *FAST, "--out", str(m), "--debug"])
    assert m.read_bytes() == OLD_MAP


def test_reports_are_strict_json():
    text = io.json_text({"loglik": [-1.5, float("-inf")], "x": float("nan"), "n": np.int64(3)})
    rep = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    assert rep["loglik"] == [-1.5, None] and rep["x"] is None and rep["n"] == 3
    assert rep["non_finite"]["values"] == {"loglik[1]": "-inf", "x": "nan"}


@pytest.mark.parametrize("name", ["bin.ply", "bin.pcd", "asc.ply"])
def test_fuzzed_files_never_crash_or_lose_outputs(tmp_path, capfd, clouds, name):
    """Seeded truncations and byte flips of a valid file: each is read (exit 0) or refused with one
    line (exit 2); never an internal error, never a lost output."""
    files, _ = clouds
    data = files[name]
    rng = np.random.default_rng(sum(name.encode()))
    m, r = with_old_outputs(tmp_path)
    f = tmp_path / ("fuzz" + os.path.splitext(name)[1])
    variants = [data[: int(c)] for c in rng.integers(1, len(data) - 1, size=12)]
    for pos in rng.integers(0, len(data), size=24):
        b = bytearray(data)
        b[int(pos)] ^= 1 << int(rng.integers(0, 8))
        variants.append(bytes(b))
    seen = set()
    for i, v in enumerate(variants):
        f.write_bytes(v)
        rc, _, err = run(["fit", str(f), *FAST, "--out", str(m), "--report", str(r)], capfd)
        seen.add(rc)
        if rc == 2:
            assert_refused(rc, err, tmp_path, m, r, f"variant {i}")
        else:
            assert rc == 0, (i, err)
            m.write_bytes(OLD_MAP)
            r.write_bytes(OLD_REPORT)
    assert 2 in seen  # the truncations at least are refused


def test_other_subcommands_follow_the_same_rules(tmp_path, capfd, clouds):
    """register reads maps and a transform; the experiments write into a folder: bad input and
    unwritable outputs are refused the same way, before any work."""
    m, r = with_old_outputs(tmp_path)
    good = tmp_path / "good.gmm"
    good.write_text("0,0,0,1e-4,0,0,0,1e-4,0,0,0,1e-4,1\n1,0,0,1e-4,0,0,0,1e-4,0,0,0,1e-4,1\n")
    bad_gmm = tmp_path / "bad.gmm"
    bad_gmm.write_text("1,2,3\n")
    nonpd = tmp_path / "nonpd.gmm"
    nonpd.write_text("0,0,0,-1e-4,0,0,0,1e-4,0,0,0,1e-4,1\n")
    bad_T = tmp_path / "T.txt"
    bad_T.write_text("1 0 0\n0 1 0\n")
    (tmp_path / "afile").write_bytes(b"")
    cases = {
        "register: malformed map": ["register", str(bad_gmm), str(good), "--out", str(m)],
        "register: covariance not positive definite": ["register", str(nonpd), str(good), "--out", str(m)],
        "register: missing map": ["register", str(tmp_path / "nope.gmm"), str(good), "--out", str(m)],
        "register: bad initial transform": ["register", str(good), str(good), "--init", str(bad_T), "--out", str(m)],
        "register: --out at a directory": ["register", str(good), str(good), "--out", str(tmp_path)],
        "navigate: --out-dir is a file": ["navigate", "--quick", "--out-dir", str(tmp_path / "afile")],
        "table1: --out-dir inside a file": ["table1", "--quick", "--out-dir", str(tmp_path / "afile" / "t")],
        "odometry: --k 0": ["odometry", "--quick", "--k", "0", "--out-dir", str(tmp_path / "o")],
        "navigate: unknown preset": ["navigate", "--quick", "--presets", "exp1,exp9", "--out-dir", str(tmp_path / "n")],
        "calibrate: --out at a directory": ["calibrate", "--scene", "blobs", "--n", "500", "--k", "2", "--out",
                                            str(tmp_path)],
    }
    for what, argv in cases.items():
        rc, _, err = run(argv, capfd)
        assert_refused(rc, err, tmp_path, m, r, what)
        assert not (tmp_path / "o").exists() and not (tmp_path / "n").exists(), what
