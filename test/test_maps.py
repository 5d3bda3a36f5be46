"""Map readers: bundled data, Moving AI / scen / text / npy / map_server YAML, metres <-> cells."""

from __future__ import annotations

import hashlib
import math
import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ehaco_ros.core.params import InputError
from ehaco_ros.mapgrid import MapGrid
from ehaco_ros.maps import (
    LoadedMap,
    load_map,
    read_map_server_yaml,
    read_movingai_map,
    read_scen,
    read_text_grid,
)

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "data"
MAPS = REPO / "config" / "maps"
MOVINGAI_MAPS = sorted((DATA / "movingai").rglob("*.map"))
SCENS = sorted((DATA / "movingai").rglob("*.scen"))
CLASSIC = sorted((DATA / "classic").glob("*.txt"))
YAMLS = sorted(MAPS.glob("*.yaml"))


def raises_one_line(fn, *args, match: str | None = None, **kw) -> str:
    """Call fn, expect InputError with a one-line message; return the message."""
    with pytest.raises(InputError) as exc:
        fn(*args, **kw)
    msg = str(exc.value)
    assert "\n" not in msg and msg.strip() == msg and msg
    if match is not None:
        assert re.search(match, msg), msg
    return msg


# --------------------------------------------------------------------------- bundled files


def test_bundled_files_are_present():
    assert len(MOVINGAI_MAPS) == 16
    assert len(SCENS) == 16
    assert [p.name for p in CLASSIC] == [
        "aco_G20_classic.txt",
        "aco_G20_winsleo.txt",
        "aco_G20_winsleo_b.txt",
        "liu2017_fig13.txt",
    ]
    assert {p.name for p in YAMLS} == {
        "depot.yaml",
        "tb3_sandbox.yaml",
        "turtlebot3_world.yaml",
        "warehouse.yaml",
        "willow-2010-02-18-0.10.yaml",
    }


def _attribution_rows(md: Path) -> dict[str, tuple[int, str]]:
    """{file: (bytes, sha256 prefix)} from the first three columns of the markdown tables."""
    rows = {}
    for line in md.read_text(encoding="utf-8").splitlines():
        m = re.match(r"\|\s*`([^`]+)`\s*\|\s*(\d+)\s*\|\s*`([0-9a-f]{16})`\s*\|", line)
        if m:
            rows[m.group(1)] = (int(m.group(2)), m.group(3))
    return rows


@pytest.mark.parametrize(
    "md, root, pattern",
    [(DATA / "ATTRIBUTION.md", DATA, "**/*.*"), (MAPS / "ATTRIBUTION.md", MAPS, "*.*")],
    ids=["data", "config-maps"],
)
def test_attribution_lists_every_file_with_its_size_and_hash(md, root, pattern):
    listed = _attribution_rows(md)
    files = {
        p.relative_to(root).as_posix(): p
        for p in root.glob(pattern)
        if p.is_file() and p.suffix != ".md"
    }
    assert files and set(files) == set(listed)
    for name, (size, sha) in listed.items():
        data = files[name].read_bytes()
        assert len(data) == size, name
        assert hashlib.sha256(data).hexdigest()[:16] == sha, name


@pytest.mark.parametrize("path", MOVINGAI_MAPS, ids=lambda p: p.name)
def test_every_movingai_map_parses(path):
    free = read_movingai_map(path)
    header = path.read_text().split("\n")[:3]
    h = int(header[1].split()[1])
    w = int(header[2].split()[1])
    assert free.dtype == np.bool_ and free.shape == (h, w)
    assert 0 < free.sum() < free.size


@pytest.mark.parametrize("path", SCENS, ids=lambda p: p.name)
def test_every_scen_parses_and_matches_its_map(path):
    scen = read_scen(path)
    assert len(scen) >= 300
    map_path = path.parent / (path.name.split("-random-")[0] + ".map")
    if not map_path.exists():
        map_path = path.with_suffix("")  # foo.map.scen -> foo.map
    free = read_movingai_map(map_path)
    for s in scen:
        assert s.map_basename == map_path.name
        assert (s.height, s.width) == free.shape
        assert free[s.start_cell] and free[s.goal_cell]
        # Bucket is floor(length / 4), or one lower where the printed length was rounded up.
        assert math.floor(s.optimal_length / 4) - s.bucket in (0, 1)
        assert s.optimal_length >= max(
            abs(s.start_xy[0] - s.goal_xy[0]), abs(s.start_xy[1] - s.goal_xy[1])
        )


def test_scen_tab_layout_first_row():
    s = read_scen(DATA / "movingai/room/room-32-32-4-random-1.scen")[0]
    assert (s.bucket, s.map_name, s.width, s.height) == (5, "room-32-32-4.map", 32, 32)
    assert s.start_xy == (21, 14) and s.goal_xy == (9, 0)
    assert s.start_cell == (14, 21) and s.goal_cell == (0, 9)
    assert s.optimal_length == pytest.approx(23.65685425, abs=1e-12)


def test_scen_old_space_layout_first_and_last_row():
    scen = read_scen(DATA / "movingai/game/AR0011SR.map.scen")
    first, last = scen[0], scen[-1]
    assert (first.bucket, first.map_name) == (61, "maps/bgmaps/AR0011SR.map")
    assert first.map_basename == "AR0011SR.map"
    assert (first.width, first.height, first.start_xy, first.goal_xy) == (
        512,
        512,
        (210, 395),
        (87, 201),
    )
    assert first.optimal_length == 244.95
    assert (last.start_xy, last.goal_xy, last.optimal_length) == ((443, 125), (441, 123), 2.83)


def test_scen_hog2_relative_map_name(tmp_path):
    s = read_scen(DATA / "movingai/game/den312d.map.scen")[0]
    assert s.map_name == "maps/dao/den312d.map" and s.map_basename == "den312d.map"
    assert (s.width, s.height) == (65, 81)


def test_scen_synthetic_layouts_agree(tmp_path):
    tab = tmp_path / "a.scen"
    tab.write_text("version 1\n3\tm.map\t8\t4\t1\t2\t7\t3\t6.41421356\n\n")
    old = tmp_path / "b.scen"
    old.write_text("version 1.0\n3   m.map 8 4  1 2 7 3 6.41421356\r\n")
    a, b = read_scen(tab), read_scen(old)
    assert a == b and len(a) == 1
    assert a[0].start_xy == (1, 2) and a[0].goal_xy == (7, 3)


@pytest.mark.parametrize(
    "text, match",
    [
        ("", "line 1 must be"),
        ("version 2\n", "unsupported scenario version"),
        ("0\tm.map\t8\t4\t1\t2\t7\t3\t6.4\n", "line 1 must be"),
        ("version 1\n0\tm.map\t8\t4\t1\t2\t7\t3\n", "line 2 has 8 columns"),
        ("version 1\n0\tm.map\t8\t4\t1\tx\t7\t3\t6.4\n", "line 2: bad number"),
        ("version 1\n0\tm.map\t8\t4\t1\t2\t8\t3\t6.4\n", "goal \\(8, 3\\) is outside 8x4"),
        ("version 1\n0\tm.map\t8\t4\t1\t2\t7\t3\tinf\n", "finite"),
    ],
)
def test_scen_errors(tmp_path, text, match):
    p = tmp_path / "bad.scen"
    p.write_text(text)
    msg = raises_one_line(read_scen, p, match=match)
    assert str(p) in msg


# --------------------------------------------------------------------------- Moving AI .map


def _write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    p = tmp_path / name
    if isinstance(text, bytes):
        p.write_bytes(text)
    else:
        p.write_text(text)
    return p


def test_movingai_terrain_characters(tmp_path):
    p = _write(tmp_path, "t.map", "type octile\nheight 2\nwidth 4\nmap\n.GS@\nOTW.\n")
    free = read_movingai_map(p)
    expected = [[True, True, True, False], [False, False, False, True]]
    assert free.tolist() == expected
    # width before height is accepted too
    q = _write(tmp_path, "u.map", "type octile\nwidth 4\nheight 2\nmap\n.GS@\nOTW.\n")
    assert read_movingai_map(q).tolist() == expected


def test_movingai_row_is_y_col_is_x(tmp_path):
    # A single free cell at x=3, y=1 of a 5-wide, 2-high map.
    p = _write(tmp_path, "t.map", "type octile\nheight 2\nwidth 5\nmap\n@@@@@\n@@@.@\n")
    free = read_movingai_map(p)
    assert free.shape == (2, 5)
    assert np.argwhere(free).tolist() == [[1, 3]]


def test_movingai_crlf_equals_lf(tmp_path):
    src = DATA / "movingai/street/Berlin_0_256.map"
    assert b"\r\n" in src.read_bytes()
    lf = _write(tmp_path, "lf.map", src.read_bytes().replace(b"\r\n", b"\n"))
    assert np.array_equal(read_movingai_map(src), read_movingai_map(lf))


@pytest.mark.parametrize(
    "text, match",
    [
        ("", "truncated header"),
        ("kind octile\nheight 1\nwidth 1\nmap\n.\n", "line 1 must be 'type <name>'"),
        ("type octile\nheight 2\nmap\n..\n..\n", "no 'width' line"),
        ("type octile\nheight x\nwidth 2\nmap\n..\n", "height must be a positive integer"),
        ("type octile\nheight 0\nwidth 2\nmap\n", "height must be a positive integer"),
        ("type octile\nheight 2\nwidth 2\nwidth 2\nmap\n..\n..\n", "line 4: expected"),
        ("type octile\nheight 2\nwidth 2\n", "truncated header"),
        ("type octile\nheight 3\nwidth 2\nmap\n..\n..\n", "has 2 map rows, header says height 3"),
        ("type octile\nheight 2\nwidth 2\nmap\n..\n...\n", "map row 1 has 3 characters"),
        ("type octile\nheight 2\nwidth 2\nmap\n..\n.\n", "map row 1 has 1 characters"),
        ("type octile\nheight 1\nwidth 2\nmap\n..\n..\n", "more than the 1 map rows"),
        (
            "type octile\nheight 1\nwidth 3\nmap\n.x.\n",
            "unknown terrain character 'x' at row 0, col 1",
        ),
    ],
)
def test_movingai_header_and_shape_errors(tmp_path, text, match):
    p = _write(tmp_path, "bad.map", text)
    msg = raises_one_line(read_movingai_map, p, match=match)
    assert str(p) in msg


def test_movingai_trailing_blank_lines_are_fine(tmp_path):
    p = _write(tmp_path, "t.map", "type octile\nheight 1\nwidth 2\nmap\n.@\n\n\n")
    assert read_movingai_map(p).tolist() == [[True, False]]


def test_unreadable_files(tmp_path):
    raises_one_line(read_movingai_map, tmp_path / "missing.map", match="no such file")
    raises_one_line(read_movingai_map, tmp_path, match="is a directory")
    binary = _write(tmp_path, "bin.map", b"type octile\n\xff\xfe\n")
    raises_one_line(read_movingai_map, binary, match="not a text file")
    raises_one_line(read_text_grid, tmp_path / "missing.txt", match="no such file")
    raises_one_line(read_scen, tmp_path / "missing.scen", match="no such file")


# --------------------------------------------------------------------------- text grids


@pytest.mark.parametrize("path", CLASSIC, ids=lambda p: p.name)
def test_classic_grids(path):
    obstacles = {
        "aco_G20_classic.txt": 118,
        "aco_G20_winsleo.txt": 112,
        "aco_G20_winsleo_b.txt": 51,
        "liu2017_fig13.txt": 68,
    }[path.name]
    free = read_text_grid(path)
    assert free.shape == (20, 20) and free.dtype == np.bool_
    assert int((~free).sum()) == obstacles
    assert free[0, 0] and free[19, 19]  # the usual top-left -> bottom-right task


def test_text_grid_row0_is_first_line():
    free = read_text_grid(DATA / "classic/liu2017_fig13.txt")
    first = (DATA / "classic/liu2017_fig13.txt").read_text().splitlines()[1].split()
    assert free[1].tolist() == [c == "0" for c in first]
    assert not free[1, 16]  # "0 ... 1 0 0 0": the obstacle in line 2 is in column 16


def test_text_grid_separators_agree(tmp_path):
    spaced = _write(tmp_path, "a.txt", "0 1 0\n1 0 0\n")
    compact = _write(tmp_path, "b.txt", "# comment\n010\n\n100\n")
    commas = _write(tmp_path, "c.txt", "0,1,0\r\n1, 0 ,0\r\n")
    expected = [[True, False, True], [False, True, True]]
    for p in (spaced, compact, commas):
        assert read_text_grid(p).tolist() == expected


@pytest.mark.parametrize(
    "text, match",
    [
        ("0 1\n0 1 0\n", "line 2 has 3 cells, the first row has 2"),
        ("0 2\n", "line 1: cell '2' is not 0 or 1"),
        ("01a\n", "cell 'a' is not 0 or 1"),
        ("# only a comment\n\n", "no grid rows"),
    ],
)
def test_text_grid_errors(tmp_path, text, match):
    raises_one_line(read_text_grid, _write(tmp_path, "bad.txt", text), match=match)


# --------------------------------------------------------------------------- npy and load_map


def test_load_map_dispatch_and_npy(tmp_path):
    grid = np.array([[True, False], [True, True]])
    np.save(tmp_path / "g.npy", grid)
    m = load_map(tmp_path / "g.npy")
    assert m.kind == "npy" and m.free.tolist() == grid.tolist() and not m.is_metric
    assert load_map(DATA / "classic/liu2017_fig13.txt").kind == "text"
    assert load_map(DATA / "movingai/maze/maze-32-32-2.map").kind == "movingai"
    y = load_map(MAPS / "tb3_sandbox.yaml")
    assert y.kind == "yaml" and y.is_metric and y.map_server.resolution == 0.05
    # the map model carries an OccupancyGrid's float32 resolution, as the node sees it
    assert y.resolution == float(np.float32(0.05)) != 0.05
    assert y.origin == (-10.0, -10.0, 0.0) and y.map_server is not None


def test_load_map_errors(tmp_path):
    np.save(tmp_path / "i.npy", np.zeros((2, 2), dtype=np.int64))
    raises_one_line(load_map, tmp_path / "i.npy", match="must hold a bool array")
    np.save(tmp_path / "v.npy", np.ones(3, dtype=bool))
    raises_one_line(load_map, tmp_path / "v.npy", match="2-D")
    raises_one_line(load_map, _write(tmp_path, "j.npy", b"not npy"), match="not a readable")
    raises_one_line(load_map, DATA / "movingai/game/den312d.map.scen", match="unsupported ext")
    raises_one_line(load_map, tmp_path / "noext", match="unsupported ext")


def test_load_map_yaml_unknown_cells(tmp_path):
    m = read_map_server_yaml(MAPS / "tb3_sandbox.yaml")
    blocked = load_map(MAPS / "tb3_sandbox.yaml")
    open_ = load_map(MAPS / "tb3_sandbox.yaml", allow_unknown=True)
    assert blocked.free.sum() == (m.occupancy == 0).sum() == 7903
    assert open_.free.sum() == 7903 + 138683
    assert not (open_.free & (np.flipud(m.occupancy) == 100)).any()  # rows: origin row first


# --------------------------------------------------------------------------- map_server YAML

# Expected pixel counts under nav2's trinary rule, from config/maps/ATTRIBUTION.md.
YAML_COUNTS = {
    "depot.yaml": ((307, 604), 0.05, (0.0, 0.0, 0.0), 179481, 5947, 0),
    "tb3_sandbox.yaml": ((384, 384), 0.05, (-10.0, -10.0, 0.0), 7903, 870, 138683),
    "warehouse.yaml": ((1674, 1006), 0.03, (-15.1, -25.0, 0.0), 1422292, 30951, 230801),
    "turtlebot3_world.yaml": ((384, 384), 0.05, (-10.0, -10.0, 0.0), 7939, 795, 138722),
    "willow-2010-02-18-0.10.yaml": ((608, 566), 0.1, (0.0, 0.0, 0.0), 109207, 544, 234377),
}


@pytest.mark.parametrize("path", YAMLS, ids=lambda p: p.name)
def test_bundled_yaml_maps(path):
    shape, res, origin, n_free, n_occ, n_unknown = YAML_COUNTS[path.name]
    m = read_map_server_yaml(path)
    assert m.occupancy.dtype == np.int8 and m.occupancy.shape == shape
    assert m.resolution == res and m.origin == origin and m.mode == "trinary"
    assert (m.occupancy == 0).sum() == n_free
    assert (m.occupancy == 100).sum() == n_occ
    assert (m.occupancy == -1).sum() == n_unknown
    assert m.image.exists() and m.image.parent == path.parent


def test_turtlebot3_world_image_key_was_renamed():
    text = (MAPS / "turtlebot3_world.yaml").read_text()
    assert text.splitlines()[0] == "image: turtlebot3_world.pgm"
    assert read_map_server_yaml(MAPS / "turtlebot3_world.yaml").image.name == (
        "turtlebot3_world.pgm"
    )


def test_yaml_occupancy_row0_is_image_top():
    m = read_map_server_yaml(MAPS / "tb3_sandbox.yaml")
    with Image.open(m.image) as img:
        pixels = np.asarray(img)
    assert np.array_equal(m.occupancy == 100, (255 - pixels) / 255 > 0.65)


def _yaml_map(
    tmp_path: Path,
    pixels: np.ndarray,
    mode: str | None = "trinary",
    negate: int = 0,
    occ: float = 0.65,
    free: float = 0.196,
    image_mode: str | None = None,
    fmt: str = "pgm",
    name: str = "m",
) -> Path:
    pixels = np.asarray(pixels)
    # Pillow picks L (uint8) or I;16 (uint16) from the dtype; colour modes are given.
    img = (
        Image.fromarray(pixels, image_mode)
        if image_mode in ("LA", "RGB", "RGBA")
        else (Image.fromarray(pixels))
    )
    img.save(tmp_path / f"{name}.{fmt}")
    lines = [
        f"image: {name}.{fmt}",
        "resolution: 0.5",
        "origin: [1.0, 2.0, 0.0]",
        f"negate: {negate}",
        f"occupied_thresh: {occ}",
        f"free_thresh: {free}",
    ]
    if mode is not None:
        lines.append(f"mode: {mode}")
    p = tmp_path / f"{name}.yaml"
    p.write_text("\n".join(lines) + "\n")
    return p


GREYS = np.array([[0, 100, 128, 200, 205, 254, 255]], dtype=np.uint8)


@pytest.mark.parametrize("fmt", ["pgm", "png"])
def test_yaml_trinary(tmp_path, fmt):
    # p = (255 - v) / 255: 1, .608, .498, .216, .196 (> .196 by a hair), .004, 0
    m = read_map_server_yaml(_yaml_map(tmp_path, GREYS, fmt=fmt))
    assert m.occupancy.tolist() == [[100, -1, -1, -1, -1, 0, 0]]
    # mode absent -> trinary
    assert read_map_server_yaml(_yaml_map(tmp_path, GREYS, mode=None, name="d")).mode == "trinary"


def test_yaml_trinary_negate(tmp_path):
    m = read_map_server_yaml(_yaml_map(tmp_path, GREYS, negate=1))
    # p = v / 255: 0, .392, .502, .784, .804, .996, 1
    assert m.occupancy.tolist() == [[0, -1, -1, 100, 100, 100, 100]]


def test_yaml_scale(tmp_path):
    px = np.array([[0, 50, 128, 153, 191, 200, 255]], dtype=np.uint8)
    m = read_map_server_yaml(_yaml_map(tmp_path, px, mode="scale", occ=0.65, free=0.25))
    # p = 1, .804 -> 100; .498 -> rint(62.0) = 62; .4 -> rint(37.5) = 38; .251 -> rint(0.2)=0;
    # .216 and 0 -> 0 (below free_thresh)
    assert m.occupancy.tolist() == [[100, 100, 62, 38, 0, 0, 0]]


def test_yaml_scale_alpha_not_opaque_is_unknown(tmp_path):
    la = np.zeros((1, 3, 2), dtype=np.uint8)
    la[..., 0] = 255  # white (free)
    la[..., 1] = [255, 254, 0]  # alpha: opaque, almost opaque, transparent
    p = _yaml_map(tmp_path, la, mode="scale", free=0.25, image_mode="LA", fmt="png")
    assert read_map_server_yaml(p).occupancy.tolist() == [[0, -1, -1]]


def test_yaml_trinary_alpha_is_averaged_in_like_nav2(tmp_path):
    rgba = np.zeros((1, 4, 4), dtype=np.uint8)
    rgba[0, :, :3] = [[255] * 3, [255] * 3, [0] * 3, [0] * 3]
    rgba[0, :, 3] = [255, 0, 255, 0]
    # shade = (R + G + B + A) / 4: white opaque 1 -> free; white transparent .75 -> p = .25,
    # unknown; black opaque .25 -> p = .75 occupied; black transparent 0 -> occupied.
    p = _yaml_map(tmp_path, rgba, image_mode="RGBA", fmt="png")
    assert read_map_server_yaml(p).occupancy.tolist() == [[0, -1, 100, 100]]


def test_yaml_rgb_channels_are_averaged(tmp_path):
    rgb = np.zeros((1, 2, 3), dtype=np.uint8)
    rgb[0, 0] = [255, 0, 0]  # shade 1/3 -> p = .667 > .65 -> occupied
    rgb[0, 1] = [255, 255, 254]  # p = .0013 -> free
    p = _yaml_map(tmp_path, rgb, image_mode="RGB", fmt="png")
    assert read_map_server_yaml(p).occupancy.tolist() == [[100, 0]]


def test_yaml_raw(tmp_path):
    px = np.array([[0, 37, 100, 101, 255]], dtype=np.uint8)
    expected = [[0, 37, 100, -1, -1]]
    assert read_map_server_yaml(_yaml_map(tmp_path, px, mode="raw")).occupancy.tolist() == expected
    # raw ignores negate
    p = _yaml_map(tmp_path, px, mode="raw", negate=1, name="n")
    assert read_map_server_yaml(p).occupancy.tolist() == expected


def test_yaml_16bit_png(tmp_path):
    px = np.array([[0, 65535]], dtype=np.uint16)
    p = _yaml_map(tmp_path, px, image_mode="I;16", fmt="png")
    with Image.open(p.with_suffix(".png")) as img:
        assert img.mode.startswith("I")
    assert read_map_server_yaml(p).occupancy.tolist() == [[100, 0]]


def test_yaml_rows_are_image_rows_and_load_map_flips_them_once(tmp_path):
    px = np.full((3, 2), 255, dtype=np.uint8)
    px[0] = 0  # top image row black
    m = read_map_server_yaml(_yaml_map(tmp_path, px))
    assert m.occupancy.tolist() == [[100, 100], [0, 0], [0, 0]]
    lm = load_map(tmp_path / "m.yaml")
    # The MapGrid keeps the OccupancyGrid order: row 0 is the origin (bottom) row.
    assert lm.grid.values.tolist() == [[0, 0], [0, 0], [100, 100]]
    assert lm.free.tolist() == [[True, True], [True, True], [False, False]]
    # The top row is the largest y: origin y 2.0 + 3 rows * 0.5 m; its centre is 0.25 below.
    assert lm.cell_to_point((2, 0)) == (1.25, 3.25)
    assert lm.point_to_cell(1.25, 3.25) == (2, 0)
    assert lm.cell_to_point((0, 0)) == (1.25, 2.25)
    assert not lm.free[lm.point_to_cell(1.9, 3.4)]
    assert lm.free[lm.point_to_cell(1.9, 2.1)]


def test_yaml_image_path_relative_and_absolute(tmp_path):
    sub = tmp_path / "img"
    sub.mkdir()
    Image.fromarray(np.zeros((2, 2), dtype=np.uint8)).save(sub / "a.pgm")
    base = "resolution: 1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"
    rel = _write(tmp_path, "rel.yaml", "image: img/a.pgm\n" + base)
    ab = _write(tmp_path, "abs.yaml", f"image: {sub / 'a.pgm'}\n" + base)
    assert read_map_server_yaml(rel).occupancy.tolist() == [[100, 100], [100, 100]]
    assert read_map_server_yaml(ab).image == sub / "a.pgm"


GOOD_YAML = {
    "image": "m.pgm",
    "resolution": "0.5",
    "origin": "[1.0, 2.0, 0.0]",
    "negate": "0",
    "occupied_thresh": "0.65",
    "free_thresh": "0.196",
}


@pytest.mark.parametrize(
    "change, match",
    [
        ({"image": None}, "'image' must be a non-empty file name"),
        ({"image": "nope.pgm"}, "image .*nope.pgm: no such file"),
        ({"image": "junk.pgm"}, "cannot read image"),
        ({"resolution": None}, "missing key 'resolution'"),
        ({"resolution": "0"}, "'resolution' must be > 0"),
        ({"resolution": "abc"}, "'resolution' must be a finite number"),
        ({"origin": "[1, 2]"}, "'origin' must be \\[x, y, yaw\\]"),
        ({"origin": "[1, 2, x]"}, "'origin' must be"),
        ({"negate": None}, "missing key 'negate'"),
        ({"negate": "maybe"}, "'negate' must be"),
        ({"occupied_thresh": None}, "missing key 'occupied_thresh'"),
        ({"free_thresh": None}, "missing key 'free_thresh'"),
        ({"mode": "fancy"}, "'mode' must be one of trinary, scale, raw"),
        ({"mode": "scale", "free_thresh": "0.9"}, "scale mode needs"),
    ],
)
def test_yaml_errors(tmp_path, change, match):
    Image.fromarray(np.zeros((2, 2), dtype=np.uint8)).save(tmp_path / "m.pgm")
    (tmp_path / "junk.pgm").write_bytes(b"P5\n2 2\n255\n")  # truncated pixel data
    doc = {**GOOD_YAML, **change}
    text = "".join(f"{k}: {v}\n" for k, v in doc.items() if v is not None)
    p = _write(tmp_path, "bad.yaml", text)
    msg = raises_one_line(read_map_server_yaml, p, match=match)
    assert str(p) in msg


def test_yaml_syntax_and_shape_errors(tmp_path):
    raises_one_line(
        read_map_server_yaml, _write(tmp_path, "a.yaml", "image: [unclosed\n"), match="invalid YAML"
    )
    raises_one_line(
        read_map_server_yaml, _write(tmp_path, "b.yaml", "- a\n- b\n"), match="YAML mapping"
    )
    raises_one_line(read_map_server_yaml, tmp_path / "none.yaml", match="no such file")


# --------------------------------------------------------------------------- metres <-> cells


def test_cell_to_world_formula_tb3():
    g = load_map(MAPS / "tb3_sandbox.yaml").grid
    res = float(np.float32(0.05))  # an OccupancyGrid's resolution
    assert g.shape == (384, 384) and (g.resolution, g.origin_x, g.origin_y) == (res, -10, -10)
    (x, y), (x2, y2) = g.cells_to_world(np.array([[0, 0], [383, 383]]))
    assert (x, y) == pytest.approx((-9.975, -9.975))  # bottom-left cell: row 0 = origin row
    assert (x2, y2) == pytest.approx((9.175, 9.175))  # top-right cell
    assert g.world_to_cell(-10.0, -10.0) == (0, 0)
    assert g.world_to_cell(9.21, 9.21) == (384, 384)


@pytest.mark.parametrize("yaw", [0.0, 0.3, -2.0])
def test_world_cell_round_trip(yaw):
    rng = np.random.default_rng(5)
    g = MapGrid(np.zeros((37, 53), dtype=np.int8), 0.07, -1.3, 4.2, yaw, "map")
    cells = np.stack([rng.integers(0, 37, 200), rng.integers(0, 53, 200)], axis=1)
    pts = g.cells_to_world(cells)
    assert [g.world_to_cell(x, y) for x, y in pts] == [tuple(c) for c in cells]
    # Any point strictly inside a cell maps to that cell.
    off = rng.uniform(-0.49, 0.49, (200, 2)) * g.resolution
    c, s = math.cos(yaw), math.sin(yaw)
    moved = pts + np.stack([c * off[:, 0] - s * off[:, 1], s * off[:, 0] + c * off[:, 1]], 1)
    assert [g.world_to_cell(x, y) for x, y in moved] == [tuple(c) for c in cells]


def test_loaded_map_point_conventions():
    free = np.ones((3, 5), dtype=bool)
    grid = LoadedMap(Path("g.txt"), "text", MapGrid.from_free(free), free)
    assert grid.point_to_cell(4, 1) == (1, 4)  # X = column, Y = row
    assert grid.cell_to_point((1, 4)) == (4.0, 1.0)
    assert grid.point_to_cell(4.0, 2.0) == (2, 4)
    assert not grid.in_map(grid.point_to_cell(5, 0))
    raises_one_line(grid.point_to_cell, 1.5, 0, match="whole cell numbers")
    raises_one_line(grid.cells_to_world, np.zeros((1, 2)), match="without a metric frame")
    y = load_map(MAPS / "tb3_sandbox.yaml")
    cells = np.array([[383, 0], [0, 383], [200, 100]])  # rows from the origin row
    pts = y.cells_to_world(cells)
    assert pts.shape == (3, 2)
    assert [y.point_to_cell(px, py) for px, py in pts] == [tuple(c) for c in cells]
