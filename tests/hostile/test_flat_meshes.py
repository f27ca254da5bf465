"""A collision mesh whose points lie on one plane: coal's qhull crashed the process on it.

``buildConvexHull`` segfaults on four or more coplanar points (a flat plate, a quad of two
triangles), where it raises on three; the run is in a child process so that a crash fails
this test instead of ending the test run.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

CHILD = textwrap.dedent(
    """
    import coal, numpy as np
    from wmm_pin.collision_shapes import collision_shape

    thickness = {thickness!r}
    corners = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    turn = np.array([[0.6, 0.8, 0.0], [-0.8, 0.6, 0.0], [0.0, 0.0, 1.0]])
    points = np.array(corners) * (0.05, 0.05, thickness) @ turn + 3.0  # turned and moved
    faces = [(0, 2, 3), (0, 3, 1), (4, 5, 7), (4, 7, 6), (0, 1, 5), (0, 5, 4), (2, 6, 7),
             (2, 7, 3), (0, 4, 6), (0, 6, 2), (1, 3, 7), (1, 7, 5)]
    mesh = coal.BVHModelOBBRSS()
    mesh.beginModel(len(faces), len(points))
    mesh.addVertices(points)
    mesh.addTriangles(np.array(faces))
    mesh.endModel()
    print(type(collision_shape(mesh, "plate")).__name__)
    """
)


@pytest.mark.parametrize(
    ("thickness", "kept"), [(0.0, "BVHModelOBBRSS"), (1e-9, "BVHModelOBBRSS"), (0.01, "Convex")]
)
def test_a_flat_mesh_is_kept_as_its_triangles_and_a_solid_one_becomes_its_hull(thickness, kept):
    child = subprocess.run(
        [sys.executable, "-c", CHILD.format(thickness=thickness)],
        capture_output=True, text=True, timeout=120, check=False,
    )  # fmt: skip
    assert child.returncode == 0, child.stderr[-2000:]
    assert child.stdout.split() == [kept]
