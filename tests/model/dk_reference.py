"""Plain-numpy references for the DK tests: the paper's mechanism, ik, and a 1-D circle scan.

docs/model.md, section 10.1 (the DK of Nanua, Waldron & Murthy 1990 and Innocenti &
Parenti-Castelli 1990). The scan is independent of that elimination: nothing here imports the
kernels (``dk_total`` only calls the public API). The anchors are the test's own reading of the
paper, not ``sgpgrid.paper``'s (test_dk.py checks that both agree).
"""

import numpy as np

from sgpgrid.model.direct_kinematics import direct_kinematics

R4 = 3**0.25
T1, T2, T3, T4 = 1 / R4, R4, 3 / (5 * R4), 3 * R4 / 5
OA, OB, OC = (-T1, T2, 0.0), (0.0, 0.0, 0.0), (T1, T2, 0.0)
MA, MB, MC = (T3, T4, 0.0), (0.0, 0.0, 0.0), (2 * T3, 0.0, 0.0)
BASE = np.array([OA, OA, OB, OB, OC, OC])
PLAT = np.array([MA, MB, MB, MC, MC, MA])
# vertex -> (leg, base index) twice; the test's own reading of the paper's pairing
PAPER_VERTICES = (((0, 0), (5, 2)), ((1, 0), (2, 1)), ((3, 1), (4, 2)))  # MA, MB, MC
PAPER_BASE = np.array([OA, OB, OC])
PAPER_PLAT = np.array([MA, MB, MC])
PX1 = np.array([0.30, 0.90, 0.40, *np.radians([-90.0, -45.0, 45.0])])
PX2 = np.array([0.30, 0.90, 0.41, *np.radians([-87.6, -43.9, -47.6])])
LEG_MIN, LEG_MAX = 0.917823, 2.134458


def rot(a, b, g):
    """Rz(a) @ Ry(b) @ Rx(g)."""
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    rz = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rx = np.array([[1, 0, 0], [0, cg, -sg], [0, sg, cg]])
    return rz @ ry @ rx


def ik(x, base=BASE, plat=PLAT):
    """Leg lengths of pose x."""
    return np.linalg.norm(x[:3] + plat @ rot(*x[3:]).T - base, axis=1)


def min_singular(x, base=BASE, plat=PLAT, h=1e-6):
    """Smallest singular value of d(ik)/d(pose) by central differences."""
    jac = np.array([(ik(x + h * e, base, plat) - ik(x - h * e, base, plat)) / (2 * h)
                    for e in np.eye(6)])  # fmt: skip
    return np.linalg.svd(jac, compute_uv=False)[-1]


def pose_dist(a, b):
    """Max-norm pose difference, angles modulo 2 pi."""
    d = np.abs(a - b)
    d[3:] = np.minimum(d[3:], 2 * np.pi - d[3:])
    return d.max()


def random_33(seed):
    """A random tilted 3-3 geometry (base not in z = 0, {M} origin off the platform plane)."""
    rng = np.random.default_rng(seed)
    b, m = rng.normal(size=(3, 3)), 0.6 * rng.normal(size=(3, 3))
    pairs = [(0, 0, 0), (0, 1, 1), (1, 1, 2), (1, 2, 3), (2, 2, 4), (2, 0, 5)]
    perm = rng.permutation(6)  # legs in shuffled order
    base, plat = np.empty((6, 3)), np.empty((6, 3))
    verts = [[], [], []]
    for leg, k in enumerate(perm):
        j, bi, _ = pairs[k]
        base[leg], plat[leg] = b[bi], m[j]
        verts[j].append((leg, bi))
    normal = np.cross(b[1] - b[0], b[2] - b[0])
    normal *= np.sign(normal[2]) / np.linalg.norm(normal)
    return base, plat, tuple(map(tuple, verts)), b, m, normal


# -- the independent reference: a dense scan of the circle parametrisation ------------------
def _circles(legs, verts, bpts):
    out = []
    for (la, ba), (lb, bb) in verts:
        a, b = bpts[ba], bpts[bb]
        dist = np.linalg.norm(b - a)
        u = (b - a) / dist
        s = (legs[la] ** 2 - legs[lb] ** 2 + dist**2) / (2 * dist)
        r2 = legs[la] ** 2 - s**2
        if r2 <= 0:
            return None
        e1 = np.cross(u, [0.3, -0.5, 0.8])  # any basis normal to the axis will do
        e1 /= np.linalg.norm(e1)
        out.append((a + s * u, e1, np.cross(u, e1), np.sqrt(r2)))
    return out


def _on_circle(circ, th):
    c, e1, e2, r = circ
    return c + r * (np.cos(th)[:, None] * e1 + np.sin(th)[:, None] * e2)


def _meet(circ, p, d):
    """The two angle branches of circle points at distance d from points p (NaN if none)."""
    c, e1, e2, r = circ
    w = p - c
    a, b = w @ e1, w @ e2
    kappa = (np.sum(w * w, axis=1) + r * r - d * d) / (2 * r * np.hypot(a, b))
    with np.errstate(invalid="ignore"):
        delta = np.arccos(kappa)  # NaN where |kappa| > 1
    phi = np.arctan2(b, a)
    return (phi + delta, phi - delta), kappa


def branch_points(circ, d, th1):
    """V1 and, on branch b = 2 s2 + s3, V2 and V3 (NaN where a branch does not exist)."""
    v1 = _on_circle(circ[0], th1)
    th2s, k2 = _meet(circ[1], v1, d[0])
    v2, v3 = [], []
    for th2 in th2s:
        p2 = _on_circle(circ[1], th2)
        for th3 in _meet(circ[2], p2, d[1])[0]:
            v2.append(p2)
            v3.append(_on_circle(circ[2], th3))
    return v1, v2, v3, np.abs(k2) <= 1


def scan_branches(legs, verts, bpts, mpts, n):
    """g = |V3 - V1|^2 - d31^2 on the 4 branches of (th2, th3) over an n-point th1 grid."""
    circ = _circles(legs, verts, bpts)
    if circ is None:
        return None
    d = [np.linalg.norm(mpts[j] - mpts[(j + 1) % 3]) for j in range(3)]
    th1 = np.linspace(0, 2 * np.pi, n, endpoint=False)
    v1, _, v3, ok2 = branch_points(circ, d, th1)
    g = np.array([np.sum((v - v1) ** 2, axis=1) - d[2] ** 2 for v in v3])
    return g, ok2, d[2] ** 2


def scan_roots(legs, verts, bpts, mpts, n=20000):
    """Vertex triples (3, 3) at the sign changes inside branches, refined by bisection."""
    circ = _circles(legs, verts, bpts)
    d = [np.linalg.norm(mpts[j] - mpts[(j + 1) % 3]) for j in range(3)]
    g, _, _ = scan_branches(legs, verts, bpts, mpts, n)
    gn = np.roll(g, -1, axis=1)
    out = []
    for b, k in zip(*np.nonzero(np.isfinite(g) & np.isfinite(gn) & (g * gn < 0)), strict=True):
        lo, hi = 2 * np.pi * np.array([k, k + 1]) / n
        for _ in range(45):
            mid = 0.5 * (lo + hi)
            v1, _, v3, _ = branch_points(circ, d, np.array([lo, mid]))
            gg = np.sum((v3[b] - v1) ** 2, axis=1) - d[2] ** 2
            lo, hi = (lo, mid) if gg[0] * gg[1] <= 0 else (mid, hi)
        v1, v2, v3, _ = branch_points(circ, d, np.array([lo]))
        out.append(np.array([v1[0], v2[b][0], v3[b][0]]))
    return out


def vertices_of(pose, mpts):
    return pose[:3] + mpts @ rot(*pose[3:]).T


def scan_count(legs, verts, bpts, mpts, n=20000):
    """Number of real solutions by sign changes along the branches; None if ambiguous.

    A branch ends where a circle meets a sphere tangentially (a fold); the two branch ends
    left on one side of a grid step join there, and a sign difference between them is one root
    near the fold. Ambiguous (None): an odd number of ends on one side of a step, or a local
    minimum of |g| whose parabola dips through zero (two roots within one step: near-tangent
    legs); callers skip those leg vectors, which are rare at n = 20000.
    """
    res = scan_branches(legs, verts, bpts, mpts, n)
    if res is None:
        return 0
    g, ok2, scale = res
    fin = np.isfinite(g)
    gn, fn = np.roll(g, -1, axis=1), np.roll(fin, -1, axis=1)
    count = int(np.sum(fin & fn & (np.sign(g) != np.sign(gn))))
    fold2 = ok2 != np.roll(ok2, -1)
    for k in np.flatnonzero(np.any(fin != fn, axis=0)):
        for side, ends in ((k, fin[:, k] & ~fn[:, k]), ((k + 1) % n, ~fin[:, k] & fn[:, k])):
            ends = np.flatnonzero(ends)
            if len(ends) == 2:
                pairs = [ends]
            elif len(ends) == 4:  # both circles' branch pairs end: pair by the circle folding
                pairs = [(0, 2), (1, 3)] if fold2[k] else [(0, 1), (2, 3)]
            elif len(ends) == 0:
                continue
            else:
                return None
            count += sum(int(np.sign(g[a, side]) != np.sign(g[b, side])) for a, b in pairs)
    return None if _near_double(g, fin, scale) else count


def _near_double(g, fin, scale):
    gp, gn = np.roll(g, 1, axis=1), np.roll(g, -1, axis=1)
    ok = fin & np.roll(fin, 1, axis=1) & np.roll(fin, -1, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        loc = ok & (np.abs(g) < np.abs(gp)) & (np.abs(g) < np.abs(gn)) & (g * gp > 0) & (g * gn > 0)
        curv = gn - 2 * g + gp
        vertex = g - (gn - gp) ** 2 / (8 * curv)
    return bool(np.any(loc & ((vertex * g <= 0) | (np.abs(vertex) < 1e-9 * scale))))


def dk_total(legs, base=BASE, plat=PLAT):
    """All DK solutions (both sides of the base plane) and the two counts."""
    sols, (nu, nl) = direct_kinematics(base, plat, legs, include_lower=True, return_counts=True)
    assert len(sols) == nu + nl
    return sols, nu, nl


def random_poses(rng, n):
    return np.column_stack([rng.uniform(-1.5, 1.5, (n, 2)), rng.uniform(0.3, 1.8, n),
                            np.radians(rng.uniform(-60, 60, (n, 3)))])  # fmt: skip


def random_66(seed):
    rng = np.random.default_rng(seed)
    ang_b = np.sort(rng.uniform(0, 2 * np.pi, 6))
    ang_p = np.sort(rng.uniform(0, 2 * np.pi, 6))
    base = np.column_stack([np.cos(ang_b), np.sin(ang_b), 0.1 * rng.normal(size=6)])
    plat = np.column_stack([0.5 * np.cos(ang_p), 0.5 * np.sin(ang_p), 0.1 * rng.normal(size=6)])
    return base, plat
