"""The OBJ reader's fast path (io/meshes.py ``_FaceLines``: "f" lines of one per-corner
form parsed together) reads exactly what the line-by-line path reads, and fails as it does."""

import numpy as np
import pytest

from ombrage.errors import MeshError
from ombrage.io.meshes import _unique_corners, load_mesh


def _grid_obj(n: int, form: str, relative: bool) -> str:
    """An n x n grid of quads, as OBJ with per-corner indices in ``form``; ``relative``:
    negative indices (which only the line-by-line path reads)."""
    rng = np.random.default_rng(n)
    lines = ["v " + " ".join(map(repr, row)) for row in rng.random(((n + 1) ** 2, 3)).tolist()]
    lines += ["vt " + " ".join(map(repr, row)) for row in rng.random(((n + 1) ** 2, 2)).tolist()]
    lines += ["vn " + " ".join(map(repr, row)) for row in (rng.random(((n + 1) ** 2, 3)) + 0.1).tolist()]
    total = (n + 1) ** 2
    for i in range(n):
        for j in range(n):
            a = i * (n + 1) + j
            quad = [a, a + 1, a + n + 2, a + n + 1]
            t = [(4 * a + c) % total for c in range(4)]             # a vt of each corner's own: vertices split
            ids = [(k - total if relative else k + 1, m - total if relative else m + 1) for k, m in zip(quad, t)]
            corner = {"v/vt/vn": "{0}/{1}/{0}", "v//vn": "{0}//{0}", "v/vt": "{0}/{1}"}[form]
            lines.append("f " + " ".join(corner.format(*c) for c in ids))
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("form", ["v/vt/vn", "v//vn", "v/vt"])
def test_the_fast_path_reads_what_the_line_by_line_path_reads(tmp_path, form):
    fast, slow = tmp_path / "fast.obj", tmp_path / "slow.obj"
    fast.write_text(_grid_obj(70, form, relative=False))               # 4900 lines: more than one batch
    slow.write_text(_grid_obj(70, form, relative=True))
    a, b = load_mesh(fast)[0], load_mesh(slow)[0]
    assert len(a.faces) == 2 * 70 * 70 and (len(a.positions) > 71 * 71) == ("vt" in form)
    for key in ("positions", "faces", "normals", "uvs"):
        x, y = getattr(a, key), getattr(b, key)
        assert (x is None) == (y is None) and (x is None or np.array_equal(x, y)), key
    assert (a.uvs is not None) == ("vt" in form) and (a.normals is not None) == ("vn" in form)


def test_forms_mixed_line_by_line_keep_the_file_order(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 1\n" + \
        "f 1/1 2/2 3/1\nf 2/2 4/1 3/-1\nf 1/1 2/1 4/2\n"                # fast, line by line, fast
    part = load_mesh(_write(tmp_path / "m.obj", text))[0]
    p = part.positions[part.faces]
    assert p.tolist() == [[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 0], [0, 1, 0]],
                          [[0, 0, 0], [1, 0, 0], [1, 1, 0]]]
    uv = part.uvs[part.faces]
    assert uv.tolist() == [[[0, 0], [1, 1], [0, 0]], [[1, 1], [0, 0], [1, 1]], [[0, 0], [0, 0], [1, 1]]]


def _write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize("face, words", [("f 1/1/1 2/2/2 3/9/3", "texture coordinate index 9 out of range"),
                                         ("f 1/1/1 2/2/2 99999999999/1/1", "an index too large"),
                                         ("f 1/1/1 2/2/2 3/3", "mix the v, v/vt, v//vn forms")])
def test_a_bad_corner_names_its_line(tmp_path, face, words):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\n" + \
        "f 1/1/1 2/2/2 3/3/3\n" + face + "\n"
    with pytest.raises(MeshError) as err:
        load_mesh(_write(tmp_path / "m.obj", text))
    assert err.value.where == "line 11" and words in err.value.what, err.value.line()


def test_unique_corners_is_numpys_unique_over_rows():
    rng = np.random.default_rng(0)
    for sizes in ([50, 7], [1000, 3, 9], [5, 1, 1], [2 ** 31 - 1] * 3):
        columns = [rng.integers(0, s, 5000) for s in sizes]
        got = _unique_corners(columns, sizes)
        want = np.unique(np.stack(columns, axis=1), axis=0, return_inverse=True)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1].reshape(-1), want[1].reshape(-1))
