#!/usr/bin/env python3
"""Writes an ASCII STL of a quarter cylinder (x >= 0, y >= 0, 0 <= z <= H, radius R about the
z axis), closed and outward, for the `[[fluid_shape]] shape = "mesh"` fill of the slump cases
(a quarter of a released cylinder between two free-slip symmetry planes).

    python3 scripts/quarter_cylinder_stl.py R_M H_M N_SEGMENTS OUT.stl
"""
import math
import sys


def main():
    r, h, n, out = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    c0, c1 = (0.0, 0.0, 0.0), (0.0, 0.0, h)
    b = [(r * math.cos(0.5 * math.pi * k / n), r * math.sin(0.5 * math.pi * k / n), 0.0) for k in range(n + 1)]
    # Exact zeros on the planes (cos(pi/2) is 6e-17).
    b[n] = (0.0, r, 0.0)
    t = [(x, y, h) for (x, y, _) in b]
    tris = []
    for k in range(n):
        tris.append((c0, b[k + 1], b[k]))  # bottom, -z
        tris.append((c1, t[k], t[k + 1]))  # top, +z
        tris.append((b[k], b[k + 1], t[k + 1]))  # side, outward
        tris.append((b[k], t[k + 1], t[k]))
    tris.append((c0, b[0], t[0]))  # y = 0 plane, -y
    tris.append((c0, t[0], c1))
    tris.append((c0, t[n], b[n]))  # x = 0 plane, -x
    tris.append((c0, c1, t[n]))
    with open(out, "w") as f:
        f.write("solid quarter_cylinder\n")
        for tri in tris:
            f.write("  facet normal 0 0 0\n    outer loop\n")
            for v in tri:
                f.write("      vertex %.9g %.9g %.9g\n" % v)
            f.write("    endloop\n  endfacet\n")
        f.write("endsolid quarter_cylinder\n")


if __name__ == "__main__":
    main()
