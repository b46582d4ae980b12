"""Jitted eigenvalues of a companion matrix (the DK's univariate polynomial).

docs/model.md, section 10.1: the degree-8 polynomial of the 3-3 direct kinematics (Nanua,
Waldron & Murthy 1990; Innocenti & Parenti-Castelli 1990) is solved as an eigenvalue problem.

EISPACK's balanc and hqr (Francis double-shift QR in real arithmetic, as in Numerical Recipes,
section 11.6), 1-based like the originals so the translation can be checked line by line.
Numba's ``np.linalg.eigvals`` would need complex input to return complex eigenvalues (zgeev),
a LAPACK call per leg vector; real arithmetic on the 8 x 8 companion matrix avoids it.
"""

from __future__ import annotations

import math

import numpy as np

from sgpgrid._jit import serial


@serial
def companion_roots(c, deg, wr, wi):
    """Roots of ``sum c[i] x^i`` (degree ``deg``) as eigenvalues of its companion matrix."""
    a = np.zeros((deg + 1, deg + 1))  # 1-based, as hqr
    for i in range(1, deg + 1):
        a[1, i] = -c[deg - i] / c[deg]
        if i > 1:
            a[i, i - 1] = 1.0
    balance(a, deg)
    return hqr(a, deg, wr, wi)


@serial
def balance(a, n):
    """Balance ``a[1:n+1, 1:n+1]`` in place by powers of 2 (EISPACK balanc; Hessenberg kept).

    Companion matrices have rows of wildly different size; balancing makes the eigenvalues
    as accurate as the polynomial's coefficients allow.
    """
    done = False
    while not done:
        done = True
        for i in range(1, n + 1):
            c, r = 0.0, 0.0
            for j in range(1, n + 1):
                if j != i:
                    c += abs(a[j, i])
                    r += abs(a[i, j])
            if c == 0.0 or r == 0.0:
                continue
            g, f, s = r / 2.0, 1.0, c + r
            while c < g:
                f *= 2.0
                c *= 4.0
            g = r * 2.0
            while c > g:
                f /= 2.0
                c /= 4.0
            if (c + r) / f < 0.95 * s:
                done = False
                a[i, 1 : n + 1] /= f
                a[1 : n + 1, i] *= f


@serial
def hqr(a, n, wr, wi):
    """Eigenvalues of the upper Hessenberg ``a[1:n+1, 1:n+1]`` (1-based, destroyed).

    Francis double-shift QR in real arithmetic (EISPACK hqr, as in Numerical Recipes 11.6).
    Fills ``wr[1:], wi[1:]``; returns False if it did not converge.
    """
    anorm = 0.0
    for i in range(1, n + 1):
        for j in range(max(i - 1, 1), n + 1):
            anorm += abs(a[i, j])
    nn, t = n, 0.0
    while nn >= 1:
        its = 0
        while True:
            low = small_subdiagonal(a, nn, anorm)
            x = a[nn, nn]
            if low == nn:  # one root found
                wr[nn], wi[nn] = x + t, 0.0
                nn -= 1
                break
            y, w = a[nn - 1, nn - 1], a[nn, nn - 1] * a[nn - 1, nn]
            if low == nn - 1:  # two roots found
                two_roots(x, y, w, t, nn, wr, wi)
                nn -= 2
                break
            if its == 60:
                return False
            if its == 10 or its == 20 or its == 40:  # exceptional shift
                t += x
                for i in range(1, nn + 1):
                    a[i, i] -= x
                s = abs(a[nn, nn - 1]) + abs(a[nn - 1, nn - 2])
                x = y = 0.75 * s
                w = -0.4375 * s * s
            its += 1
            qr_sweep(a, nn, low, x, y, w)
    return True


@serial
def small_subdiagonal(a, nn, anorm):
    """Largest low <= nn whose subdiagonal a[low, low-1] is negligible (zeroed); 1 if none."""
    for low in range(nn, 1, -1):
        s = abs(a[low - 1, low - 1]) + abs(a[low, low])
        if s == 0.0:
            s = anorm
        if abs(a[low, low - 1]) + s == s:
            a[low, low - 1] = 0.0
            return low
    return 1


@serial
def two_roots(x, y, w, t, nn, wr, wi):
    """Eigenvalues of the trailing 2 x 2 block [[y, .], [., x]] (product of off-diagonals w)."""
    p = 0.5 * (y - x)
    q = p * p + w
    z = math.sqrt(abs(q))
    x += t
    if q >= 0.0:
        z = p + math.copysign(z, p)
        wr[nn - 1] = wr[nn] = x + z
        if z != 0.0:
            wr[nn] = x - w / z
        wi[nn - 1] = wi[nn] = 0.0
    else:
        wr[nn - 1] = wr[nn] = x + p
        wi[nn] = z
        wi[nn - 1] = -z


@serial
def qr_sweep(a, nn, low, x, y, w):
    """One Francis double-shift sweep on rows/columns low..nn (shifts from x, y, w)."""
    m = nn - 2
    while m >= low:  # look for two consecutive small subdiagonals
        z = a[m, m]
        r, s = x - z, y - z
        p = (r * s - w) / a[m + 1, m] + a[m, m + 1]
        q = a[m + 1, m + 1] - z - r - s
        r = a[m + 2, m + 1]
        s = abs(p) + abs(q) + abs(r)
        p, q, r = p / s, q / s, r / s
        if m == low:
            break
        u = abs(a[m, m - 1]) * (abs(q) + abs(r))
        v = abs(p) * (abs(a[m - 1, m - 1]) + abs(z) + abs(a[m + 1, m + 1]))
        if u + v == v:
            break
        m -= 1
    for i in range(m + 2, nn + 1):
        a[i, i - 2] = 0.0
        if i != m + 2:
            a[i, i - 3] = 0.0
    for k in range(m, nn):
        if k != m:
            p, q = a[k, k - 1], a[k + 1, k - 1]
            r = a[k + 2, k - 1] if k != nn - 1 else 0.0
            x = abs(p) + abs(q) + abs(r)
            if x != 0.0:
                p, q, r = p / x, q / x, r / x
        s = math.copysign(math.sqrt(p * p + q * q + r * r), p)
        if s == 0.0:
            continue
        if k == m:
            if low != m:
                a[k, k - 1] = -a[k, k - 1]
        else:
            a[k, k - 1] = -s * x
        householder3(a, k, nn, low, p + s, q, r, s)


@serial
def householder3(a, k, nn, low, p, q, r, s):
    """Apply the 3-row reflector of one bulge-chasing step (rows k..k+2, then columns)."""
    x, y, z = p / s, q / s, r / s
    q, r = q / p, r / p
    for j in range(k, nn + 1):
        p = a[k, j] + q * a[k + 1, j]
        if k != nn - 1:
            p += r * a[k + 2, j]
            a[k + 2, j] -= p * z
        a[k + 1, j] -= p * y
        a[k, j] -= p * x
    for i in range(low, min(nn, k + 3) + 1):
        p = x * a[i, k] + y * a[i, k + 1]
        if k != nn - 1:
            p += z * a[i, k + 2]
            a[i, k + 2] -= p * r
        a[i, k + 1] -= p * q
        a[i, k] -= p
