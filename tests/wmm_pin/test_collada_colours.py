"""Colours of COLLADA meshes on their lighter display copies (wmm_pin.viz.collada_colours).

The truth is the file itself and coal's own reading of it: a box written here with its top and
bottom red and its sides grey (so a triangle's colour follows from its normal), and the makers'
Panda and UR5 meshes of example-robot-data, whose materials' areas are summed from the file.
"""

from __future__ import annotations

import coal
import numpy as np
import pytest
from scipy.spatial import cKDTree

from wmm_pin import WMM
from wmm_pin.viz.collada_colours import coloured_mesh, file_triangles
from wmm_pin.viz.display_mesh import DISPLAY_TRIANGLES, display_mesh, mesh_arrays
from wmm_pin.viz.drawn_robot import mesh_material, visual_geometry

RED, GREY = (0.9, 0.1, 0.1), (0.3, 0.3, 0.3)
CORNERS = [(x, y, z) for x in (-0.05, 0.05) for y in (-0.05, 0.05) for z in (-0.05, 0.05)]
TOP_BOTTOM = [[1, 5, 7, 3], [0, 2, 6, 4]]
SIDES = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6]]


def _primitive(kind: str, material: str, quads: list[list[int]], source: str) -> str:
    if kind == "polylist":
        p = " ".join(str(i) for q in quads for i in q)
        counts = " ".join("4" for _ in quads)
        return (f'<polylist material="{material}-sym" count="{len(quads)}">'
                f'<input semantic="VERTEX" source="#{source}-v" offset="0"/>'
                f"<vcount>{counts}</vcount><p>{p}</p></polylist>")  # fmt: skip
    # triangles with a second input (normal indices, all 0): stride 2, the vertex at offset 0
    p = " ".join(f"{i} 0" for q in quads for t in ((0, 1, 2), (0, 2, 3)) for i in (q[k] for k in t))
    return (f'<triangles material="{material}-sym" count="{2 * len(quads)}">'
            f'<input semantic="VERTEX" source="#{source}-v" offset="0"/>'
            f'<input semantic="NORMAL" source="#{source}-n" offset="1"/>'
            f"<p>{p}</p></triangles>")  # fmt: skip


def _geometry(name: str, kind: str, material: str, quads: list[list[int]]) -> str:
    positions = " ".join(f"{c:g}" for corner in CORNERS for c in corner)
    return f"""<geometry id="{name}"><mesh>
<source id="{name}-p"><float_array id="{name}-pa" count="24">{positions}</float_array>
<technique_common><accessor source="#{name}-pa" count="8" stride="3"><param name="X"
type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor>
</technique_common></source>
<source id="{name}-n"><float_array id="{name}-na" count="3">0 0 1</float_array>
<technique_common><accessor source="#{name}-na" count="1" stride="3"/></technique_common></source>
<vertices id="{name}-v"><input semantic="POSITION" source="#{name}-p"/></vertices>
{_primitive(kind, material, quads, name)}</mesh></geometry>"""


def _instance(name: str, material: str) -> str:
    return (f'<instance_geometry url="#{name}"><bind_material><technique_common>'
            f'<instance_material symbol="{material}-sym" target="#{material}"/>'
            "</technique_common></bind_material></instance_geometry>")  # fmt: skip


def box_dae(kind: str = "polylist", transform: str = "", extra: str = "") -> str:
    """A 0.1 m box, top and bottom red, sides grey, under a node with ``transform``.

    Each colour is a geometry of its own, as the makers' exports have them: coal misplaces the
    triangles of a second primitive of one geometry (see the UR5 case below).
    """
    effects = "".join(
        f'<effect id="{name}-fx"><profile_COMMON><technique sid="t"><phong><diffuse><color>'
        f"{' '.join(map(str, rgb))} 1</color></diffuse></phong></technique>"
        "</profile_COMMON></effect>"
        for name, rgb in (("red", RED), ("grey", GREY))
    )
    return f"""<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<asset><unit meter="1"/><up_axis>Z_UP</up_axis></asset>
<library_effects>{effects}</library_effects>
<library_materials><material id="red"><instance_effect url="#red-fx"/></material>
<material id="grey"><instance_effect url="#grey-fx"/></material></library_materials>
<library_geometries>{_geometry("caps", kind, "red", TOP_BOTTOM)}
{_geometry("sides", kind, "grey", SIDES)}</library_geometries>
<library_visual_scenes><visual_scene id="s"><node id="outer">{transform}<node id="n">
<rotate>1 0 0 0</rotate>{_instance("caps", "red")}</node><node id="m">
{_instance("sides", "grey")}</node>{extra}</node>
</visual_scene></library_visual_scenes><scene><instance_visual_scene url="#s"/></scene>
</COLLADA>"""


def coal_mesh(path, scale=(1.0, 1.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    mesh = coal.MeshLoader().load(str(path), np.asarray(scale, dtype=float))
    vertices = np.asarray(mesh.vertices(), dtype=float).reshape(-1, 3)
    faces = np.array([[mesh.tri_indices(i)[k] for k in range(3)] for i in range(mesh.num_tris)])
    return vertices, faces


def normals_z(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    return np.abs(n[:, 2]) / np.linalg.norm(n, axis=1)


@pytest.mark.parametrize("kind", ["polylist", "triangles"])
@pytest.mark.parametrize(
    "transform",
    [
        "",
        "<translate>0.1 0 0</translate><rotate>0 0 1 90</rotate><scale>1 2 1</scale>",
        "<matrix>0 -1 0 0.2 1 0 0 0 0 0 1 0.05 0 0 0 1</matrix>",
        "<rotate>1 0 0 90</rotate>",  # the top and bottom turned to face y: their normals show it
    ],
)
def test_each_of_coals_triangles_gets_its_faces_colour(tmp_path, kind, transform, scale=(2, 1, 1)):
    path = tmp_path / "box.dae"
    path.write_text(box_dae(kind, transform))
    vertices, faces = coal_mesh(path, scale)
    assert len(vertices) == 16
    assert len(faces) == 12
    mesh = coloured_mesh(path, np.array(scale, dtype=float), vertices, faces)
    assert mesh.vertices is vertices and mesh.faces is faces  # coal's, every triangle a twin
    colours = mesh.palette[mesh.groups]
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    # the red faces' normal is the box's z axis, wherever the node put it (scale along x aside)
    axis = np.array([0.0, -1.0, 0.0]) if "1 0 0 90" in transform else np.array([0.0, 0.0, 1.0])
    red = np.abs(normal @ axis) > 0.99
    assert red.sum() == 4
    np.testing.assert_allclose(colours[red], np.tile(RED, (4, 1)))
    np.testing.assert_allclose(colours[~red], np.tile(GREY, (8, 1)))


def test_a_file_placed_otherwise_than_coal_placed_it_gives_no_colours(tmp_path):
    """The check: the URDF's scale given wrong, or triangles this reader cannot place (an
    ``instance_node``), leave the copy in one colour rather than painting it at random."""
    path = tmp_path / "box.dae"
    path.write_text(box_dae())
    vertices, faces = coal_mesh(path, (2, 1, 1))
    assert coloured_mesh(path, np.array([1.0, 1.0, 1.0]), vertices, faces) is None
    assert coloured_mesh(path, np.array([2.0, 1.0, 1.0]), vertices, faces) is not None
    moved = vertices + np.array([0.03, 0.0, 0.0])
    assert coloured_mesh(path, np.array([2.0, 1.0, 1.0]), moved, faces) is None


@pytest.mark.parametrize(
    "change",
    [
        lambda t: t[: len(t) // 2],  # cut off: not XML
        lambda t: t.replace("0.05 0.05 0.05", "nan 0.05 0.05"),
        lambda t: t.replace("<p>1 5 7 3", "<p>1 5 7 -3"),
        lambda t: t.replace("<p>1 5 7 3", "<p>1 5 7 99"),  # no such vertex
        lambda t: t.replace("<p>1 5 7 3", "<p>1 5 7 99999999999999999999"),
        lambda t: t.replace("<vcount>4 4</vcount>", "<vcount>4 40</vcount>"),
        lambda t: t.replace('stride="3"><param name="X"', 'stride="2"><param name="X"'),
        lambda t: t.replace("<rotate>1 0 0 0</rotate>", "<matrix>1 0 0</matrix>"),
        lambda t: t.replace('url="#caps"', 'url="#nothing"'),
        lambda t: t.replace('<node id="n">', '<node id="n">' + "<node>" * 100).replace(
            "</node>", "</node>" * 101, 1
        ),
    ],
)
def test_a_broken_file_gives_no_colours_and_no_error(tmp_path, change):
    path = tmp_path / "broken.dae"
    path.write_text(change(box_dae()))
    vertices = np.array(CORNERS, dtype=float)
    faces = np.array([[0, 1, 3]])
    assert coloured_mesh(path, np.ones(3), vertices, faces) is None


def _material_areas(path, scale) -> dict[tuple, float]:
    """Each colour's share of the file's area, summed from the file alone."""
    read = file_triangles(path)
    corners, code, palette = read.triangles, read.groups, read.palette
    corners = corners * scale
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0],
                                         corners[:, 2] - corners[:, 0]), axis=1)  # fmt: skip
    return {tuple(palette[k]): area[code == k].sum() / area.sum() for k in range(len(palette))}


@pytest.mark.parametrize("link", ["panda_link0_0", "panda_link6_0"])
def test_a_makers_mesh_keeps_its_colours_shares_on_the_lighter_copy(link):
    geometry = visual_geometry(WMM.mount("panda"), [])
    obj = next(o for o in geometry.geometryObjects if o.name == link)
    scale = np.asarray(obj.meshScale, dtype=float)
    expected = _material_areas(obj.meshPath, scale)
    assert len(expected) >= 2
    vertices, faces = mesh_arrays(obj.geometry)
    assert len(faces) > DISPLAY_TRIANGLES
    mesh = display_mesh(obj)
    assert mesh is not None and mesh.colours is not None
    assert len(mesh.faces) <= DISPLAY_TRIANGLES and mesh.colours.shape == mesh.vertices.shape
    corners = mesh.vertices[mesh.faces].astype(float)
    area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0],
                                         corners[:, 2] - corners[:, 0]), axis=1)  # fmt: skip
    face_colour = mesh.colours[mesh.faces[:, 0]]
    for colour, share in expected.items():
        if share < 0.05:
            continue  # a small part (a logo) may lose or gain a few triangles to the grid
        drawn = area[np.all(np.abs(face_colour - colour) < 1e-6, axis=1)].sum() / area.sum()
        assert abs(drawn - share) < 0.05, (colour, share, drawn)
    # the three corners of every face share their colour (a vertex has one)
    assert np.all(mesh.colours[mesh.faces[:, 1]] == face_colour)
    assert np.all(mesh.colours[mesh.faces[:, 2]] == face_colour)
    lowered = mesh.lower({})
    assert "color" in lowered["data"]["attributes"]
    assert mesh_material(obj, True).lower({})["vertexColors"]


@pytest.mark.parametrize("link", ["shoulder_link_0", "wrist_1_link_0"])
def test_where_coal_misreads_a_mesh_the_copy_is_made_of_the_files_triangles(link):
    """Coal 3.0.3's mesh of the UR5's shoulder and wrists: the second primitive of a geometry
    indexes the first one's vertices (135 and 2,919 triangles of coal's have no twin in the
    file). The copy is made of the file's triangles, each with its own material's colour."""
    geometry = visual_geometry(WMM.mount("ur5"), [])
    obj = next(o for o in geometry.geometryObjects if o.name == link)
    vertices, faces = mesh_arrays(obj.geometry)
    read = file_triangles(obj.meshPath)
    corners, code, palette = read.triangles, read.groups, read.palette
    assert read.candidates is read.triangles or np.array_equal(read.candidates, read.triangles)
    corners = corners * np.asarray(obj.meshScale, dtype=float)
    tolerance = 1e-6  # [m]: float32 round-off of a 0.1 m part is below 1e-8
    distance, _ = cKDTree(corners.mean(axis=1)).query(vertices[faces].mean(axis=1))
    assert 100 < (distance > tolerance).sum() < 0.25 * len(faces)  # coal's misread triangles
    mesh = coloured_mesh(obj.meshPath, obj.meshScale, vertices, faces)
    assert len(mesh.faces) == len(corners)
    np.testing.assert_allclose(mesh.vertices[mesh.faces], corners, atol=1e-12)
    np.testing.assert_array_equal(mesh.groups, code)
    np.testing.assert_array_equal(mesh.palette, palette)
    copy = display_mesh(obj)
    assert copy is not None and copy.colours is not None and len(copy.faces) <= DISPLAY_TRIANGLES


def test_a_file_of_too_many_candidate_triangles_is_refused_before_they_are_made(tmp_path):
    """100 000 octagons (a 1.7 MB file) are 5.6 million corner triples, past the 2 million
    allowed: 280 MB of corners were made before the count was checked (838 MB for 300 000)."""
    import tracemalloc

    counts = "<vcount>" + "8 " * 100_000 + "</vcount>"
    corners = "<p>" + "0 1 2 3 4 5 6 7 " * 100_000 + "</p>"
    text = box_dae().replace("<vcount>4 4</vcount>", counts)
    path = tmp_path / "octagons.dae"
    path.write_text(text.replace("<p>1 5 7 3 0 2 6 4</p>", corners))
    tracemalloc.start()
    try:
        assert file_triangles(path) is None
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 100e6  # the parsed text and its indices (15 MB), no triangle


def test_a_mesh_coal_misread_in_most_places_is_drawn_from_the_file():
    """The Go2's hip (example-robot-data): 57 % of coal's triangles have no twin in the file,
    yet every vertex of coal's is a corner of the file's: the file's triangles are drawn."""
    from example_robot_data import getModelPath

    path = f"{getModelPath('go2_description/urdf/go2.urdf')}/go2_description/visuals/hip.dae"
    vertices, faces = coal_mesh(path)
    corners = file_triangles(path).triangles
    distance, _ = cKDTree(corners.mean(axis=1)).query(vertices[faces].mean(axis=1))
    assert (distance > 1e-6).mean() > 0.5
    mesh = coloured_mesh(path, np.ones(3), vertices, faces)
    assert len(mesh.faces) == len(corners) and len(mesh.palette) >= 2
    np.testing.assert_allclose(mesh.vertices[mesh.faces], corners, atol=1e-12)


def test_a_urdf_material_replaces_the_files_colours_as_on_the_light_meshes():
    """Pinocchio's viewer draws a light ``.dae`` in the URDF's colour when the visual names a
    material (``overrideMaterial``); a heavy one's copy does the same."""
    geometry = visual_geometry(WMM.mount("panda"), [])
    obj = next(o for o in geometry.geometryObjects if o.name == "panda_link6_0").copy()
    assert display_mesh(obj).colours is not None
    obj.overrideMaterial = True
    obj.meshColor = np.array([1.0, 0.5, 0.0, 1.0])
    assert display_mesh(obj).colours is None
    assert mesh_material(obj).lower({})["color"] == 0xFF7F00


def test_a_primitive_without_positions_is_skipped(tmp_path):
    """A ``<triangles count="0">`` with a normal input only (coal loads the file): the reader
    stopped on a bare ``StopIteration``, a traceback of ``wmm track --html``."""
    empty = (
        '<triangles count="0"><input semantic="NORMAL" source="#caps-n" offset="0"/></triangles>'
    )
    path = tmp_path / "box.dae"
    path.write_text(box_dae().replace("</mesh></geometry>", empty + "</mesh></geometry>", 1))
    vertices, faces = coal_mesh(path)
    mesh = coloured_mesh(path, np.ones(3), vertices, faces)
    red = normals_z(vertices, faces) > 0.99
    np.testing.assert_allclose(mesh.palette[mesh.groups][red], np.tile(RED, (4, 1)))


def test_parts_this_reader_does_not_read_leave_the_copy_in_one_colour(tmp_path):
    """The caps as ``<tristrips>`` (coal reads them): the sides alone were read and the caps
    took the sides' colour. A vertex of coal's that is no corner of the file's now gives none."""
    strips = (
        '<tristrips material="red-sym" count="2"><input semantic="VERTEX" source="#caps-v" '
        'offset="0"/><p>1 5 3 7</p><p>0 2 4 6</p></tristrips>'
    )
    text = box_dae()
    start = text.index('<polylist material="red-sym"')
    end = text.index("</polylist>", start) + len("</polylist>")
    path = tmp_path / "strips.dae"
    path.write_text(text[:start] + strips + text[end:])
    vertices, faces = coal_mesh(path)
    assert len(faces) == 12  # coal has the caps
    assert coloured_mesh(path, np.ones(3), vertices, faces) is None


def test_an_accessor_offset_and_a_small_part_far_out_are_read(tmp_path):
    """Positions that start 3 floats into their array, and a 1 mm box 0.3 m from its origin
    (assimp's float32 round-off, 1.9e-8 m, was over the tolerance of 1e-8 m: no colours)."""
    text = box_dae(transform="<translate>0.3 0 0</translate><scale>0.01 0.01 0.01</scale>")
    text = text.replace('count="24">', 'count="27">9 9 9 ').replace(
        'count="8" stride="3">', 'offset="3" count="8" stride="3">'
    )
    path = tmp_path / "offset.dae"
    path.write_text(text)
    vertices, faces = coal_mesh(path)
    mesh = coloured_mesh(path, np.ones(3), vertices, faces)
    red = normals_z(vertices, faces) > 0.99
    np.testing.assert_allclose(mesh.palette[mesh.groups][red], np.tile(RED, (4, 1)))
    np.testing.assert_allclose(mesh.palette[mesh.groups][~red], np.tile(GREY, (8, 1)))


def test_clustering_by_colour_keeps_each_colours_vertices_on_its_side():
    """A sphere red above z = 3 cm and grey below: clustered together, a cell across the line
    merges vertices of both, and red corners reach 3.8 mm below the lowest red vertex;
    clustered by colour, each corner is a mean of its own colour's vertices."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from test_camera import uv_sphere

    from wmm_pin.viz.display_mesh import cluster

    vertices, faces = uv_sphere(0.1, 100, 120)
    groups = (vertices[faces].mean(axis=1)[:, 2] < 0.031).astype(np.int64)  # 0 red, 1 grey
    lowest_red = vertices[faces[groups == 0]][..., 2].min()
    highest_grey = vertices[faces[groups == 1]][..., 2].max()
    together, kept, origin = cluster(vertices, faces, 1500)
    assert together[kept[groups[origin] == 0]][..., 2].min() < lowest_red - 1e-3
    apart, kept, origin = cluster(vertices, faces, 1500, groups)
    assert len(kept) <= 1500
    red = groups[origin] == 0
    assert apart[kept[red]][..., 2].min() >= lowest_red - 1e-12
    assert apart[kept[~red]][..., 2].max() <= highest_grey + 1e-12
