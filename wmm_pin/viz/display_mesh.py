"""Lighter copies of heavy meshes, for display only: vertex clustering to a triangle budget.

A maker's visual mesh often has 10-50 thousand triangles per link (a Panda has 135 thousand);
a browser drawing three such robots in software stalls. :func:`display_mesh` keeps a mesh under
:data:`DISPLAY_TRIANGLES` by clustering its vertices on a regular grid (each cell's vertices
merged into their mean, triangles that collapse dropped), the grid coarsened until the budget
holds. Kinematics and collision never see these copies: they come from the geometry Pinocchio
already loaded (the mesh file named by the URDF, read once), mesh scale included. A ``.dae``'s
colours are kept: each triangle kept has the colour of its material in the file, drawn as
vertex colours (:mod:`wmm_pin.viz.collada_colours`, which also gives the file's own triangles
where coal misread some).
"""

from __future__ import annotations

import math
from typing import Any

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin

from wmm_pin.viz.collada_colours import coloured_mesh

#: Largest number of triangles a mesh is drawn with; heavier meshes are clustered down.
DISPLAY_TRIANGLES = 2000
#: Edges sharper than this [rad] are drawn sharp (their vertices get the faces' normals).
CREASE_ANGLE = math.radians(50.0)

_CACHE: dict[tuple, DisplayMesh] = {}


class DisplayMesh(mg.Geometry):
    """A triangle mesh with per-vertex normals, and colours if any (three.js ``BufferGeometry``).

    Args:
        vertices: Shape (N, 3) [m].
        faces: Shape (M, 3), indices into ``vertices``.
        normals: Shape (N, 3), unit vectors.
        colours: RGB in [0, 1] per vertex, shape (N, 3), or ``None`` (the material's colour).
    """

    def __init__(
        self,
        vertices: np.ndarray,
        faces: np.ndarray,
        normals: np.ndarray,
        colours: np.ndarray | None = None,
    ) -> None:
        """Keep float32 vertices, normals and colours, uint32 faces."""
        super().__init__()
        self.vertices = np.ascontiguousarray(vertices, dtype=np.float32)
        self.faces = np.ascontiguousarray(faces, dtype=np.uint32)
        self.normals = np.ascontiguousarray(normals, dtype=np.float32)
        self.colours = None if colours is None else np.ascontiguousarray(colours, np.float32)

    def lower(self, object_data: object) -> dict:
        """The three.js JSON of the geometry."""
        attributes = {
            "position": mg.pack_numpy_array(self.vertices.T),
            "normal": mg.pack_numpy_array(self.normals.T),
        }
        if self.colours is not None:
            attributes["color"] = mg.pack_numpy_array(self.colours.T)
        return {
            "uuid": self.uuid,
            "type": "BufferGeometry",
            "data": {"attributes": attributes, "index": mg.pack_numpy_array(self.faces.T)},
        }


def mesh_arrays(geometry: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """(vertices (N, 3) [m], faces (M, 3)) of a coal triangle mesh, or ``None`` for a shape."""
    if not (hasattr(geometry, "num_tris") and hasattr(geometry, "vertices")):
        return None
    vertices = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
    faces = np.empty((int(geometry.num_tris), 3), dtype=np.int64)
    for i in range(faces.shape[0]):
        triangle = geometry.tri_indices(i)
        faces[i] = (triangle[0], triangle[1], triangle[2])
    return vertices, faces


def cluster(
    vertices: np.ndarray, faces: np.ndarray, budget: int, groups: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge vertices on a grid until at most ``budget`` triangles remain.

    Args:
        vertices: Shape (N, 3) [m].
        faces: Shape (M, 3).
        budget: Largest number of triangles kept (at least 4).
        groups: A group per face (its colour), shape (M,): each group is merged on its own
            (a cell holds a vertex per group), so no kept triangle mixes groups' corners.

    Returns:
        (vertices (n, 3), faces (m, 3), the index in ``faces`` each kept triangle comes from
        (m,)) with m <= ``budget`` (unless the coarsest grid, four cells a side, still has more).
    """
    label = np.zeros(len(vertices), dtype=np.int64)
    if groups is not None and len(faces):  # a vertex of each group its faces belong to
        count = int(groups.max()) + 1
        split, faces = np.unique(faces * count + groups[:, None], return_inverse=True)
        faces = faces.reshape(-1, 3)
        vertices, label = vertices[split // count], split % count
    lo = vertices.min(axis=0)
    extent = float(np.max(vertices.max(axis=0) - lo))
    if extent <= 0 or len(faces) <= budget:
        return vertices, faces, np.arange(len(faces))
    cells = 4.0 * math.sqrt(budget)
    for _ in range(12):
        merged, kept, origin = _cluster_once(vertices, faces, label, lo, extent / cells)
        if len(kept) <= budget or cells <= 4:
            break
        cells = max(4.0, cells * 0.95 * math.sqrt(budget / len(kept)))
    return merged, kept, origin


def _cluster_once(
    vertices: np.ndarray, faces: np.ndarray, label: np.ndarray, lo: np.ndarray, size: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    cell = np.floor((vertices - lo) / size).astype(np.int64)
    side = int(cell.max()) + 1
    key = ((cell[:, 0] * side + cell[:, 1]) * side + cell[:, 2]) * (int(label.max()) + 1) + label
    _, index = np.unique(key, return_inverse=True)
    index = index.reshape(-1)
    count = np.bincount(index)
    merged = np.column_stack([np.bincount(index, weights=vertices[:, k]) / count for k in range(3)])
    tri = index[faces]
    origin = np.flatnonzero(
        (tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])
    )
    tri = tri[origin]
    ordered = np.sort(tri, axis=1)
    n = len(merged)
    _, first = np.unique((ordered[:, 0] * n + ordered[:, 1]) * n + ordered[:, 2], return_index=True)
    first = np.sort(first)
    tri, origin = tri[first], origin[first]
    used = np.unique(tri)
    remap = np.full(len(merged), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    return merged[used], remap[tri], origin


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit normals at the vertices, shape (N, 3) (+z where undefined)."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    face_normals = np.cross(b - a, c - a)
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, faces[:, k], face_normals)
    norms = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(norms > 0, normals / np.where(norms > 0, norms, 1.0), 0.0)
    normals[norms[:, 0] == 0] = (0.0, 0.0, 1.0)
    return normals


def creased(
    vertices: np.ndarray, faces: np.ndarray, crease: float = CREASE_ANGLE
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices, faces and normals where edges sharper than ``crease`` [rad] stay sharp.

    A face corner takes its vertex's smooth normal (:func:`vertex_normals`) when that is within
    ``crease`` of the face's own normal, else the face normal on a vertex of its own.
    """
    smooth = vertex_normals(vertices, faces)
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    flat = np.cross(b - a, c - a)
    flat /= np.maximum(np.linalg.norm(flat, axis=1, keepdims=True), 1e-300)
    sharp = np.einsum("fkj,fj->fk", smooth[faces], flat) < math.cos(crease)
    corner_ids = len(vertices) + np.arange(faces.size).reshape(faces.shape)
    keys = np.where(sharp, corner_ids, faces)
    used, new_faces = np.unique(keys, return_inverse=True)
    new_faces = new_faces.reshape(faces.shape)
    is_corner = used >= len(vertices)
    corner = np.clip(used - len(vertices), 0, faces.size - 1)
    source = np.where(is_corner, faces.reshape(-1)[corner], used)
    normals = np.where(is_corner[:, None], np.repeat(flat, 3, axis=0)[corner], smooth[source])
    return vertices[source], new_faces, normals


def display_mesh(obj: pin.GeometryObject, budget: int = DISPLAY_TRIANGLES) -> DisplayMesh | None:
    """A copy of ``obj``'s mesh with at most ``budget`` triangles, or ``None`` if it is lighter.

    The vertices are in the geometry's frame with ``obj.meshScale`` applied (as Pinocchio
    loads them), so the copy is placed without scaling. Copies are cached by mesh file,
    scale and budget: a team of identical robots clusters each mesh once.
    """
    geometry = obj.geometry
    if int(getattr(geometry, "num_tris", 0) or 0) <= budget:
        return None
    key = (obj.meshPath, tuple(np.round(obj.meshScale, 9)), int(geometry.num_tris), budget,
           bool(obj.overrideMaterial))  # fmt: skip
    cached = _CACHE.get(key)
    if cached is not None:
        return cached
    arrays = mesh_arrays(geometry)
    if arrays is None:
        return None
    coloured = None
    if str(obj.meshPath).lower().endswith(".dae") and not obj.overrideMaterial:
        # (a URDF material replaces the file's, as on the meshes the browser draws)
        coloured = coloured_mesh(obj.meshPath, obj.meshScale, *arrays)
    if coloured is None:
        mesh = DisplayMesh(*creased(*cluster(*arrays, budget)[:2]))
    else:
        groups, palette = coloured.groups, coloured.palette
        vertices, faces, origin = cluster(coloured.vertices, coloured.faces, budget, groups)
        group = groups[origin]
        vertices, faces, normals = creased(vertices, faces)  # (cluster split the groups' vertices)
        per_vertex = np.ones((len(vertices), 3))
        per_vertex[faces] = palette[group][:, None, :]  # the corners of a face share its colour
        mesh = DisplayMesh(vertices, faces, normals, per_vertex)
    _CACHE[key] = mesh
    return mesh
