#!/usr/bin/env python3
"""Linear stability of the regular lattice of the cubic spline (Eq. 8) under a uniform
pressure, with and without the artificial pressure of src/artificial_pressure.rs.

For a Bloch displacement e exp(i k.x) of the lattice (spacing 1, smoothing length h), the
stiffness is S(k, e) = sum_j (1 - cos k.r_j) e.H_j.e + s |sum_j sin(k.r_j) e.grad W_j|^2, with
H_j the Hessian of the pair potential (W, or W with the artificial pressure) and s = c0^2 rho /
(2 p) the equation of state's part. Prints the smallest eigenvalue over a grid of k in
[0, pi]^D, in units of W(0). Negative: unstable. Independent of the Rust code (analytic
derivatives); the unit test artificial_pressure::tests checks the Rust linearisation against
the numbers this prints. docs/equations.md "Artificial pressure".

    python3 scripts/lattice_stability.py
"""
import itertools

import numpy as np


def w(q):
    if q < 1:
        return 1 - 1.5 * q * q + 0.75 * q**3
    if q < 2:
        return 0.25 * (2 - q) ** 3
    return 0.0


def dw(q):
    if q < 1:
        return -3 * q + 2.25 * q * q
    if q < 2:
        return -0.75 * (2 - q) ** 2
    return 0.0


def d2w(q):
    if q < 1:
        return -3 + 4.5 * q
    if q < 2:
        return 1.5 * (2 - q)
    return 0.0


def offsets(h, dim):
    m = int(2 * h) + 1
    return [np.array(i, float) for i in itertools.product(range(-m, m + 1), repeat=dim)
            if 0 < np.linalg.norm(i) < 2 * h]


def moment(h, dim, n=4):
    """a_D = sum f^4 r.grad W / sum r.grad W over the lattice."""
    w0 = w(1 / h)
    num = den = 0.0
    for r in offsets(h, dim):
        rn = np.linalg.norm(r)
        x = rn * dw(rn / h) / h
        num += (w(rn / h) / w0) ** n * x
        den += x
    return num / den


def min_stiffness(h, dim, eps, grid, s=98.0, n=4):
    a = moment(h, dim, n)
    w0 = w(1 / h)
    rs, hs, gs, ge = [], [], [], []
    for r in offsets(h, dim):
        rn = np.linalg.norm(r)
        q = rn / h
        e = r / rn
        f = w(q) / w0
        fac = 1 + eps * (f**n - a)
        d1 = dw(q) * fac
        d2 = d2w(q) * fac + eps * n * f ** (n - 1) * dw(q) ** 2 / w0
        proj = np.outer(e, e)
        hs.append(d2 / h**2 * proj + d1 / (h * rn) * (np.eye(dim) - proj))
        gs.append(dw(q) / h * e)
        ge.append(d1 / h * e)
        rs.append(r)
    rs, hs, gs, ge = map(np.array, (rs, hs, gs, ge))
    sigma = 10 / (7 * np.pi * h * h) if dim == 2 else 1 / (np.pi * h**3)
    best = np.inf
    for k in itertools.product(np.linspace(0, np.pi, grid), repeat=dim):
        k = np.array(k)
        if not k.any():
            continue
        ph = rs @ k
        m = np.einsum("j,jab->ab", 1 - np.cos(ph), hs)
        g = np.einsum("j,ja->a", np.sin(ph), gs)
        g_eff = np.einsum("j,ja->a", np.sin(ph), ge)
        kmat = m + s * sigma * np.outer(g_eff, g)
        best = min(best, np.linalg.eigvals(kmat).real.min())
    return best


if __name__ == "__main__":
    print("lattice moment a_D at h/dx 1.3: 2D %.4f, 3D %.4f; 2D at 1.2: %.4f"
          % (moment(1.3, 2), moment(1.3, 3), moment(1.2, 2)))
    print("the unit test's grids (17^2, 9^3), h/dx 1.3, eps 0 and 0.05:")
    for dim, grid in [(2, 17), (3, 9)]:
        print("  %dD: %+.4f -> %+.4f" % (dim, min_stiffness(1.3, dim, 0.0, grid),
                                          min_stiffness(1.3, dim, 0.05, grid)))
    print("without the term (grids 25^2, 13^3):")
    for dim, grid in [(2, 25), (3, 13)]:
        print("  %dD: " % dim + " ".join("%.2f:%+.4f" % (h, min_stiffness(h, dim, 0.0, grid))
                                        for h in [1.1, 1.2, 1.25, 1.3, 1.4, 1.5, 2.0]))
    print("h/dx 1.3 against eps (grids 17^2, 9^3):")
    for dim, grid in [(2, 17), (3, 9)]:
        print("  %dD: " % dim + " ".join("%.2f:%+.4f" % (e, min_stiffness(1.3, dim, e, grid))
                                        for e in [0.0, 0.05, 0.1, 0.15, 0.2]))
