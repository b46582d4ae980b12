"""A rigorous, independent reference for the certified motions (docs/model.md 14): python-flint's
arb balls at 200 bits. Every float input is converted exactly; every result is a ball that
contains the exact real value, so a comparison that arb decides (``x < y`` is True only if it
holds for every point of both balls) is a proof.

Nothing here shares code with sgpgrid's kernels: the pose, the rotation (paper Eq. 2, Z-Y-X),
the legs and the Jacobians are written out again from docs/model.md 1-3 and 14.1.
"""

from __future__ import annotations

from flint import arb, arb_mat, ctx

ctx.prec = 200


def exact(x: float) -> arb:
    """The float ``x`` as an exact ball (radius 0)."""
    return arb(float(x))


def pose_at(a, b, t: arb) -> list[arb]:
    """The pose ``a + t (b - a)`` for a ball ``t`` (the exact segment, not a float one)."""
    return [exact(a[k]) + t * (exact(b[k]) - exact(a[k])) for k in range(6)]


def rotation(alpha: arb, beta: arb, gamma: arb) -> list[list[arb]]:
    ca, sa, cb, sb = alpha.cos(), alpha.sin(), beta.cos(), beta.sin()
    cg, sg = gamma.cos(), gamma.sin()
    return [
        [ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg],
        [sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg],
        [-sb, cb * sg, cb * cg],
    ]


def legs_and_arms(base, platform, centre, pose: list[arb]):
    """Leg vectors u_i = p + R m_i - b_i and arms R (m_i - c), as lists of 3 balls."""
    rot = rotation(*pose[3:])
    legs, arms = [], []
    for i in range(6):
        m = [exact(platform[i, k]) for k in range(3)]
        mc = [m[k] - exact(centre[k]) for k in range(3)]
        rm = [sum((rot[r][k] * m[k] for k in range(3)), arb(0)) for r in range(3)]
        legs.append([pose[r] + rm[r] - exact(base[i, r]) for r in range(3)])
        arms.append([sum((rot[r][k] * mc[k] for k in range(3)), arb(0)) for r in range(3)])
    return legs, arms


def cross(u, v):
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def evaluate(base, platform, centre, w, a, b, t: arb) -> dict:
    """Everything at ``t`` (a ball: an exact point, or an interval of t).

    Returns a dict with ``g`` (|u_i|^2, 6 balls), ``k`` (K rows [u, u x R m], docs/model.md
    3.2), ``kn`` (K_n rows [n, (n x R (m - c)) w], 14.1) and ``kt`` (the unscaled rows
    [u, (u x R (m - c)) w]), each a list of 6 rows of 6 balls.
    """
    pose = pose_at(a, b, t)
    legs, arms = legs_and_arms(base, platform, centre, pose)
    wb = exact(w)
    rot = rotation(*pose[3:])
    g, k, kn, kt = [], [], [], []
    for i in range(6):
        u, arm = legs[i], arms[i]
        gi = u[0] * u[0] + u[1] * u[1] + u[2] * u[2]
        g.append(gi)
        rm = [sum((rot[r][c] * exact(platform[i, c]) for c in range(3)), arb(0)) for r in range(3)]
        k.append(u + cross(u, rm))
        mom = [x * wb for x in cross(u, arm)]
        kt.append(u + mom)
        rho = gi.sqrt()
        kn.append([x / rho for x in u + mom])
    return {"g": g, "k": k, "kn": kn, "kt": kt}


def det_sign(rows) -> int:
    """The sign of the determinant of a 6 x 6 ball matrix, or 0 if arb cannot decide it."""
    d = arb_mat(rows).det()
    if d > 0:
        return 1
    if d < 0:
        return -1
    return 0


def margin(rows) -> arb | None:
    """``1 / ||A^-1||_inf`` as a ball, or None if arb cannot prove A regular."""
    try:
        inv = arb_mat(rows).inv()
    except ZeroDivisionError:
        return None
    norms = [sum((abs(inv[i, j]) for j in range(6)), arb(0)) for i in range(6)]
    best = norms[0]
    for n in norms[1:]:
        best = _max(best, n)
    return 1 / best


def _max(x: arb, y: arb) -> arb:
    return (x + y + abs(x - y)) / 2


def legs_state(g, leg_min: float, leg_max: float) -> int:
    """+1 if every leg is proven strictly inside its limits, -1 if one is proven at or
    outside, 0 if arb cannot decide."""
    lo2, hi2 = exact(leg_min) ** 2, exact(leg_max) ** 2
    inside = True
    for gi in g:
        if gi >= hi2 or gi <= lo2:
            return -1
        if not (gi < hi2 and gi > lo2):
            inside = False
    return 1 if inside else 0


def contains(lo: float, hi: float, x: arb) -> bool:
    """Whether the float interval ``[lo, hi]`` contains every point of the ball ``x``."""
    return bool(x >= exact(lo)) and bool(x <= exact(hi))
