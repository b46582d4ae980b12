"""The 3-3 (octahedral) closed form of det K (docs/model.md, section 5). Arrays and scalars only.

For a mechanism whose six legs meet in pairs at three platform vertices and three base
points, det K is a constant multiple of a 4 x 4 determinant of four planes: the platform's
and the three leg-pair planes. The constant depends on the geometry only; it is calibrated
once per mechanism (:mod:`sgpgrid.model.octahedral`).
"""

from __future__ import annotations

import numpy as np

from sgpgrid._jit import inlined, serial


@serial
def det4(m):
    """Determinant of a 4 x 4 matrix by 2 x 2 minors (Laplace expansion on two rows)."""
    return det4_of(
        m[0, 0], m[0, 1], m[0, 2], m[0, 3], m[1, 0], m[1, 1], m[1, 2], m[1, 3],
        m[2, 0], m[2, 1], m[2, 2], m[2, 3], m[3, 0], m[3, 1], m[3, 2], m[3, 3],
    )  # fmt: skip


@inlined
def det4_of(a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23, a30, a31, a32, a33):
    """:func:`det4` of the matrix given entry by entry (row-major), in registers."""
    s0 = a00 * a11 - a10 * a01
    s1 = a00 * a12 - a10 * a02
    s2 = a00 * a13 - a10 * a03
    s3 = a01 * a12 - a11 * a02
    s4 = a01 * a13 - a11 * a03
    s5 = a02 * a13 - a12 * a03
    c5 = a22 * a33 - a32 * a23
    c4 = a21 * a33 - a31 * a23
    c3 = a21 * a32 - a31 * a22
    c2 = a20 * a33 - a30 * a23
    c1 = a20 * a32 - a30 * a22
    c0 = a20 * a31 - a30 * a21
    return s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0


@serial
def _cross_into(ax, ay, az, bx, by, bz, out, row):
    out[row, 0] = ay * bz - az * by
    out[row, 1] = az * bx - ax * bz
    out[row, 2] = ax * by - ay * bx


@serial
def det_k_octahedral(px, py, pz, rm, base, tri_vertex, tri_legs, m4):
    """det K / scale of a 3-3 (octahedral) mechanism by the 4 x 4 closed form (model.md 5).

    ``tri_vertex[j]`` is a leg whose platform anchor is vertex j; ``tri_legs[j]`` are the two
    legs meeting at vertex j (their base anchors span the vertex's leg-pair plane).
    """
    return det_k_octahedral_into(px, py, pz, rm, base, tri_vertex, tri_legs, m4, np.empty((3, 3)))


@serial
def det_k_octahedral_into(px, py, pz, rm, base, tri_vertex, tri_legs, m4, v):
    """:func:`det_k_octahedral` with the platform vertices' scratch ``v`` (3 x 3) given: the
    evaluation kernel calls it for every node inside the legs, where an allocation per call
    was a fifth of the time."""
    for j in range(3):
        leg = tri_vertex[j]
        v[j, 0] = px + rm[leg, 0]
        v[j, 1] = py + rm[leg, 1]
        v[j, 2] = pz + rm[leg, 2]
    _cross_into(
        v[1, 0] - v[0, 0],
        v[1, 1] - v[0, 1],
        v[1, 2] - v[0, 2],
        v[2, 0] - v[0, 0],
        v[2, 1] - v[0, 1],
        v[2, 2] - v[0, 2],
        m4,
        0,
    )
    m4[0, 3] = -(m4[0, 0] * v[0, 0] + m4[0, 1] * v[0, 1] + m4[0, 2] * v[0, 2])
    for j in range(3):
        a = tri_legs[j, 0]
        b = tri_legs[j, 1]
        _cross_into(
            base[a, 0] - v[j, 0],
            base[a, 1] - v[j, 1],
            base[a, 2] - v[j, 2],
            base[b, 0] - v[j, 0],
            base[b, 1] - v[j, 1],
            base[b, 2] - v[j, 2],
            m4,
            j + 1,
        )
        m4[j + 1, 3] = -(m4[j + 1, 0] * v[j, 0] + m4[j + 1, 1] * v[j, 1] + m4[j + 1, 2] * v[j, 2])
    return det4(m4)


@serial
def _plane(ax, ay, az, bx, by, bz, vx, vy, vz):
    """The plane through ``v`` with normal ``a x b``: ``(n, -n . v)``, as ``_cross_into``
    and the rows of :func:`det_k_octahedral_into` compute it (the same operations)."""
    nx = ay * bz - az * by
    ny = az * bx - ax * bz
    nz = ax * by - ay * bx
    return nx, ny, nz, -(nx * vx + ny * vy + nz * vz)


@serial
def det_k_octahedral_scalar(px, py, pz, rm, base, tri_vertex, tri_legs):
    """:func:`det_k_octahedral_into` in registers: the same floating-point operations in
    the same order (so the same bits), without the 4 x 4 and vertex scratch arrays, whose
    stores and loads were a third of the evaluation kernel's determinant time."""
    l0, l1, l2 = tri_vertex[0], tri_vertex[1], tri_vertex[2]
    v0x, v0y, v0z = px + rm[l0, 0], py + rm[l0, 1], pz + rm[l0, 2]
    v1x, v1y, v1z = px + rm[l1, 0], py + rm[l1, 1], pz + rm[l1, 2]
    v2x, v2y, v2z = px + rm[l2, 0], py + rm[l2, 1], pz + rm[l2, 2]
    a00, a01, a02, a03 = _plane(
        v1x - v0x, v1y - v0y, v1z - v0z, v2x - v0x, v2y - v0y, v2z - v0z, v0x, v0y, v0z
    )
    a10, a11, a12, a13 = _leg_pair_plane(base, tri_legs, 0, v0x, v0y, v0z)
    a20, a21, a22, a23 = _leg_pair_plane(base, tri_legs, 1, v1x, v1y, v1z)
    a30, a31, a32, a33 = _leg_pair_plane(base, tri_legs, 2, v2x, v2y, v2z)
    return det4_of(a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23, a30, a31, a32, a33)


@serial
def _leg_pair_plane(base, tri_legs, j, vx, vy, vz):
    a = tri_legs[j, 0]
    b = tri_legs[j, 1]
    return _plane(
        base[a, 0] - vx,
        base[a, 1] - vy,
        base[a, 2] - vz,
        base[b, 0] - vx,
        base[b, 1] - vy,
        base[b, 2] - vz,
        vx,
        vy,
        vz,
    )
