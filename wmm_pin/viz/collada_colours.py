"""A COLLADA (``.dae``) mesh with the colour of each triangle, for the lighter display copies.

A maker's ``.dae`` colours its parts by material (a Panda link: white shells, dark grey rings,
a red or black cap), and the browser draws a light mesh straight from the file with them. The
clustered copies of :mod:`wmm_pin.viz.display_mesh` are made from the triangles coal loaded,
which carry no colour, so they came out in one colour. This module reads each triangle of the
file with its material's diffuse colour, places it as the file's node tree does, and gives each
of coal's triangles the colour of the file triangle with the same centroid.

Coal 3.0.3 misreads a geometry of several primitives: the triangles of the second and later
index the first one's vertices (the UR5's wrists: 2,919 of 14,072 triangles cut across the
part; the shoulder: 135 of 13,488). When some of coal's triangles have no twin in the file,
the file holds triangles only and at least as many as coal's, and every vertex of coal's is a
corner of the file's, the copy is made from the file's own triangles instead. Otherwise
nothing is given (a unit or an axis convention this reader does not apply, a part it does not
read, such as ``<tristrips>``: coloured by guess, a part would take its neighbour's colour),
and the copy is coal's mesh in the one colour of the URDF.

Only what the colours need is read: ``<triangles>``, ``<polylist>`` and ``<polygons>`` (every
triple of a polygon's corners a candidate for coal's cut), node ``<matrix>``, ``<translate>``,
``<rotate>`` and ``<scale>``, and the materials' ``<diffuse><color>`` (a textured diffuse reads
as white). The file is one the mesh checks of :mod:`wmm_pin.meshes` let through, and coal has
already read it; anything this reader does not
understand, or finds inconsistent, gives ``None``.
"""

from __future__ import annotations

import itertools
import math
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import NamedTuple

import numpy as np
from scipy.spatial import cKDTree

#: Most triangles read from one file (the heaviest makers' meshes have about 10^5).
MAX_TRIANGLES = 2_000_000
#: How far a coal triangle's centroid may lie from its file triangle's, as a share of the
#: mesh's extent (both are the same floats in float32 and float64).
MATCH_TOLERANCE = 1e-5
#: Largest polygon whose every corner triple is a candidate triangle (56 for an octagon).
MAX_CORNERS = 8


class ColouredMesh(NamedTuple):
    """A triangle mesh with a colour per triangle.

    Attributes:
        vertices: Shape (N, 3) [m].
        faces: Shape (M, 3), indices into ``vertices``.
        groups: Each triangle's index into ``palette``, shape (M,).
        palette: RGB colours in [0, 1], shape (P, 3).
    """

    vertices: np.ndarray
    faces: np.ndarray
    groups: np.ndarray
    palette: np.ndarray


def coloured_mesh(path: str | Path, scale: np.ndarray, vertices: np.ndarray,
                  faces: np.ndarray) -> ColouredMesh | None:  # fmt: skip
    """Coal's mesh of the file ``path`` with its triangles' colours (or the file's triangles).

    Args:
        path: The ``.dae`` file.
        scale: The URDF's mesh scale, shape (3,).
        vertices: Coal's vertices of the mesh, scale applied, shape (N, 3) [m].
        faces: Coal's triangles, shape (M, 3).

    Returns:
        Coal's vertices and faces with their colours, or the file's when coal misread some (see
        the module docstring); ``None`` when the file cannot be read or coal placed it otherwise.
    """
    read = file_triangles(path)
    if read is None or len(faces) == 0:
        return None
    corners = read.candidates * np.asarray(scale, dtype=float)
    code, palette = read.candidate_groups, read.palette
    extent = float(np.max(np.ptp(vertices, axis=0))) if len(vertices) else 0.0
    size = float(np.max(np.abs(vertices))) if len(vertices) else 0.0
    # assimp places the vertices in float32: round-off grows with the coordinates' size
    tolerance = MATCH_TOLERANCE * max(extent, 1e-9) + 8.0 * float(np.finfo(np.float32).eps) * size
    distance, index = cKDTree(corners.mean(axis=1)).query(vertices[faces].mean(axis=1))
    twins = distance <= tolerance
    if twins.all():
        return ColouredMesh(vertices, faces, code[index], palette)
    # coal misread the file, or this reader missed a part: coal's vertices are the file's
    # corners in both cases, but where coal misread it, the file holds as many triangles
    drawn = read.triangles * np.asarray(scale, dtype=float)
    if len(drawn) >= len(faces):
        on_corners = cKDTree(drawn.reshape(-1, 3)).query(vertices)[0] <= tolerance
        if on_corners.all():  # the file holds all of coal's mesh: draw the file's triangles
            own, welded = np.unique(drawn.reshape(-1, 3), axis=0, return_inverse=True)
            return ColouredMesh(own, welded.reshape(-1, 3), read.groups, palette)
    return None  # placed otherwise than coal placed them, or parts this reader does not read


class FileMesh(NamedTuple):
    """The triangles of a file's scene, placed, with their colours.

    Attributes:
        candidates: Corners (K, 3, 3) of every triangle coal may have cut the polygons into
            (a triangle itself, every triple of a polygon's corners).
        candidate_groups: Each candidate's index into ``palette``, shape (K,).
        triangles: Corners (L, 3, 3) of a mesh to draw (polygons cut into fans).
        groups: Each triangle's index into ``palette``, shape (L,).
        palette: RGB colours in [0, 1], shape (P, 3).
    """

    candidates: np.ndarray
    candidate_groups: np.ndarray
    triangles: np.ndarray
    groups: np.ndarray
    palette: np.ndarray


def file_triangles(path: str | Path) -> FileMesh | None:
    """Every triangle of the file's scene, placed, with its colour (``None``: unreadable)."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError, ValueError):
        return None
    ns = root.tag[: root.tag.index("}") + 1] if root.tag.startswith("{") else ""
    try:
        return _Reader(root, ns).scene()
    except (ValueError, KeyError, IndexError, TypeError, AttributeError, OverflowError):
        return None


class _Reader:
    """One parsed file: its materials, geometries and scene (see the module docstring)."""

    def __init__(self, root: ET.Element, ns: str) -> None:
        self.root, self.ns = root, ns
        self.ids = {e.get("id"): e for e in root.iter() if e.get("id")}
        self.parts: list[tuple[np.ndarray, np.ndarray, int]] = []  # (candidates, fans, colour)
        self.palette: dict[tuple[float, ...], int] = {}
        self.count = 0

    def tag(self, name: str) -> str:
        return self.ns + name

    def scene(self) -> FileMesh | None:
        scenes = self.root.find(f"{self.tag('library_visual_scenes')}")
        if scenes is None:
            return None
        chosen = self.root.find(f"{self.tag('scene')}/{self.tag('instance_visual_scene')}")
        scene = self.ids.get(_local_url(chosen.get("url"))) if chosen is not None else None
        if scene is None:
            scene = scenes.find(self.tag("visual_scene"))
        if scene is None:
            return None
        for node in scene.findall(self.tag("node")):
            self.node(node, np.eye(4), depth=0)
        if not self.parts:
            return None
        palette = np.array(list(self.palette), dtype=float).reshape(-1, 3)
        candidates, fans, colours = zip(*self.parts, strict=True)
        return FileMesh(
            np.concatenate(candidates),
            np.repeat(colours, [len(c) for c in candidates]),
            np.concatenate(fans),
            np.repeat(colours, [len(f) for f in fans]),
            palette,
        )

    def node(self, node: ET.Element, parent: np.ndarray, depth: int) -> None:
        if depth > 64:
            raise ValueError("nodes nested too deep")
        matrix = parent @ self.transform(node)
        for instance in node.findall(self.tag("instance_geometry")):
            geometry = self.ids[_local_url(instance.get("url"))]
            bound = {
                m.get("symbol"): _local_url(m.get("target"))
                for m in instance.iter(self.tag("instance_material"))
            }
            for symbol, candidates, fans in self.primitives(geometry):
                rotation, offset = matrix[:3, :3].T, matrix[:3, 3]
                colour = tuple(self.material_colour(bound.get(symbol, symbol)).tolist())
                code = self.palette.setdefault(colour, len(self.palette))
                placed = candidates @ rotation + offset
                drawn = placed if fans is candidates else fans @ rotation + offset
                self.parts.append((placed, drawn, code))
        for child in node.findall(self.tag("node")):
            self.node(child, matrix, depth + 1)

    def transform(self, node: ET.Element) -> np.ndarray:
        """The node's own transform: its transform elements multiplied in order."""
        matrix = np.eye(4)
        for element in node:
            name = element.tag[len(self.ns) :]
            if name not in ("matrix", "translate", "rotate", "scale"):
                continue
            values = _floats(element.text)
            local = np.eye(4)
            if name == "matrix":
                local = values.reshape(4, 4)
            elif name == "translate":
                local[:3, 3] = values.reshape(3)
            elif name == "scale":
                local[:3, :3] = np.diag(values.reshape(3))
            else:
                local[:3, :3] = _rotation(values.reshape(4))
            matrix = matrix @ local
        if not np.all(np.isfinite(matrix)):
            raise ValueError("a non-finite transform")
        return matrix

    def primitives(self, geometry: ET.Element) -> list[tuple[str | None, np.ndarray, np.ndarray]]:
        """(material symbol, candidates, fans) of each primitive of a ``<geometry>``.

        The candidates and the fans are corners (K, 3, 3), the same array when every polygon
        is a triangle (see :class:`FileMesh`).
        """
        mesh = geometry.find(self.tag("mesh"))
        if mesh is None:
            return []
        found = []
        for primitive in mesh:
            kind = primitive.tag[len(self.ns) :]
            if kind not in ("triangles", "polylist", "polygons"):
                continue
            read = self.vertex_input(primitive)
            if read is None:
                continue
            positions, offset, stride = read
            if kind == "polygons":
                rings = [_ints(p.text)[offset::stride] for p in primitive.findall(self.tag("p"))]
                indices = np.concatenate(rings) if rings else np.zeros(0, dtype=np.int64)
                counts = np.array([len(r) for r in rings], dtype=np.int64)
            else:
                indices = _ints(primitive.findtext(self.tag("p")))[offset::stride]
                counts = (
                    _ints(primitive.findtext(self.tag("vcount")))
                    if kind == "polylist"
                    else np.full(len(indices) // 3, 3)
                )
            candidates = positions[_fans(indices, counts, MAX_TRIANGLES - self.count)]
            self.count += len(candidates)
            fans = candidates
            if np.any(counts != 3):
                fans = positions[_fans(indices, counts, len(candidates), every=False)]
            found.append((primitive.get("material"), candidates, fans))
        return found

    def vertex_input(self, primitive: ET.Element) -> tuple[np.ndarray, int, int] | None:
        """The positions a primitive indexes, its VERTEX input's offset and its index stride.

        ``None`` for a primitive without positions (it has no triangle to draw either).
        """
        inputs = primitive.findall(self.tag("input"))
        stride = 1 + max((int(i.get("offset", "0")) for i in inputs), default=0)
        vertex = _input(inputs, "VERTEX")
        if vertex is None:
            return None
        vertices = self.ids[_local_url(vertex.get("source"))]
        position = _input(vertices.findall(self.tag("input")), "POSITION")
        if position is None:
            return None
        source = self.ids[_local_url(position.get("source"))]
        values = _floats(source.findtext(self.tag("float_array")))
        accessor = source.find(f"{self.tag('technique_common')}/{self.tag('accessor')}")
        step, start, count = 3, 0, None
        if accessor is not None:
            step, start = int(accessor.get("stride", "3")), int(accessor.get("offset", "0"))
            written = accessor.get("count")
            count = int(written) if written is not None else None
        if step < 3 or start < 0:
            raise ValueError("positions of another stride")
        values = values[start:]
        if count is not None:
            values = values[: count * step]
        if len(values) % step:
            raise ValueError("positions of another stride")
        positions = values.reshape(-1, step)[:, :3]
        return positions, int(vertex.get("offset", "0")), stride

    def material_colour(self, material_id: str | None) -> np.ndarray:
        """The diffuse RGB of a material (white when it has none, or a texture)."""
        white = np.ones(3)
        material = self.ids.get(material_id)
        if material is None:
            return white
        effect_ref = material.find(self.tag("instance_effect"))
        effect = self.ids.get(_local_url(effect_ref.get("url"))) if effect_ref is not None else None
        if effect is None:
            return white
        colour = effect.find(f".//{self.tag('diffuse')}/{self.tag('color')}")
        if colour is None:
            return white
        rgba = _floats(colour.text)
        if len(rgba) < 3:
            return white
        return np.clip(rgba[:3], 0.0, 1.0)


def _local_url(url: str | None) -> str | None:
    """The id a ``#id`` reference names (other references name nothing here)."""
    return url[1:] if url and url.startswith("#") else None


def _input(inputs: list[ET.Element], semantic: str) -> ET.Element | None:
    """The ``<input>`` of ``semantic``, if any."""
    return next((element for element in inputs if element.get("semantic") == semantic), None)


def _numbers(text: str | None, dtype: type) -> np.ndarray:
    """The numbers of a COLLADA array's text, parsed in C; not all numbers: a ``ValueError``.

    (A list of the split words took about ten times the text's size.)
    """
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy warns, and stops, at the first word not a number
        try:
            return np.fromstring(text or "", dtype=dtype, sep=" ")
        except (DeprecationWarning, RuntimeWarning) as exc:
            raise ValueError("not numbers") from exc


def _floats(text: str | None) -> np.ndarray:
    values = _numbers(text, float)
    if not np.all(np.isfinite(values)):
        raise ValueError("a non-finite number")
    return values


def _ints(text: str | None) -> np.ndarray:
    values = _numbers(text, np.int64)
    if np.any(values < 0):
        raise ValueError("a negative index")
    return values


def _fans(indices: np.ndarray, counts: np.ndarray, room: int, every: bool = True) -> np.ndarray:
    """Triangles (K, 3) of polygons of ``counts`` corners each.

    ``indices`` holds the polygons' corners one after the other. A triangle is itself. With
    ``every``, a polygon of up to :data:`MAX_CORNERS` corners gives every triple of its
    corners, so the triangles coal cut it into are among them whichever diagonals it chose;
    otherwise (and for a larger polygon) its fan from the first corner. More than ``room``
    triangles is a ``ValueError``, raised before they are made.
    """
    if int(counts.sum()) != len(indices):
        raise ValueError("polygon sizes that do not add up to the indices")
    starts = np.cumsum(counts) - counts
    found = [np.zeros((0, 3), dtype=np.int64)]
    for n in np.unique(counts):
        first = starts[counts == n]
        if n < 3:
            continue
        each = math.comb(int(n), 3) if every and n <= MAX_CORNERS else int(n) - 2
        room -= each * len(first)
        if room < 0:
            raise ValueError("too many triangles")
        if every and n <= MAX_CORNERS:
            triples = np.array(list(itertools.combinations(range(int(n)), 3)), dtype=np.int64)
        else:
            triples = np.column_stack(
                [np.zeros(n - 2, np.int64), np.arange(1, n - 1), np.arange(2, n)]
            )
        found.append(indices[(first[:, None, None] + triples[None]).reshape(-1, 3)])
    return np.concatenate(found)


def _rotation(axis_angle: np.ndarray) -> np.ndarray:
    """The rotation of a ``<rotate>`` element: an axis and an angle in degrees."""
    axis, angle = axis_angle[:3], math.radians(float(axis_angle[3]))
    norm = float(np.linalg.norm(axis))
    if norm == 0.0:
        return np.eye(3)
    x, y, z = axis / norm
    c, s = math.cos(angle), math.sin(angle)
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)
