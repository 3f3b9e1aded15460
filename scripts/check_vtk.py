#!/usr/bin/env python3
"""Validate a ParaView .pvd series of VTK .vtu snapshots written by rheosph.

Usage:
    check_vtk.py PVD_FILE [--expect-fields a,b,c] [--expect-points N]
                          [--dump-first FIELD]

The .pvd collection is parsed with xml.etree (times and files); every .vtu it
references is read with meshio. Checks:
  * the .pvd is a VTK Collection with at least one DataSet;
  * times are finite and strictly increasing;
  * every referenced file exists and meshio can read it;
  * the number of points meshio returns equals the NumberOfPoints in the
    .vtu XML header, and every point-data array has one entry per point;
  * --expect-points N: every snapshot has exactly N points;
  * --expect-fields a,b,c: every snapshot has these point-data fields;
  * all coordinates and point-data values are finite;
  * if a snapshot carries FieldData TimeValue, it matches the .pvd time.

--dump-first FIELD prints the first snapshot's FIELD values as JSON on a line
starting with "DUMP " (one number per point, or a list per point for
multi-component arrays), for round-trip tests.

Exit status 0 with a one-line summary on success, 1 with an error message
otherwise. Requires: pip install meshio numpy
"""

import argparse
import json
import math
import os
import re
import sys
import xml.etree.ElementTree as ET

INSTALL_HINT = "pip install meshio numpy"


def fail(msg):
    print(f"check_vtk: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def parse_pvd(pvd_path):
    """Returns [(time, absolute_file_path, file_as_written)] from a .pvd."""
    try:
        root = ET.parse(pvd_path).getroot()
    except (OSError, ET.ParseError) as e:
        fail(f"cannot parse {pvd_path}: {e}")
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        fail(f"{pvd_path}: not a VTK Collection (root <{root.tag} type={root.get('type')!r}>)")
    coll = root.find("Collection")
    if coll is None:
        fail(f"{pvd_path}: no <Collection> element")
    base = os.path.dirname(os.path.abspath(pvd_path))
    entries = []
    for i, ds in enumerate(coll.findall("DataSet")):
        t_txt, f_txt = ds.get("timestep"), ds.get("file")
        if t_txt is None or f_txt is None:
            fail(f"{pvd_path}: DataSet #{i} lacks timestep or file attribute")
        try:
            t = float(t_txt)
        except ValueError:
            fail(f"{pvd_path}: DataSet #{i} has non-numeric timestep {t_txt!r}")
        entries.append((t, os.path.join(base, f_txt), f_txt))
    if not entries:
        fail(f"{pvd_path}: collection has no DataSet entries")
    return entries


def header_point_count(vtu_path):
    """Sum of NumberOfPoints over <Piece> tags in the XML part of a .vtu."""
    with open(vtu_path, "rb") as f:
        raw = f.read()
    cut = raw.find(b"<AppendedData")
    header = raw if cut < 0 else raw[:cut]
    counts = re.findall(rb'<Piece\b[^>]*\bNumberOfPoints\s*=\s*"(\d+)"', header)
    if not counts:
        fail(f"{vtu_path}: no <Piece NumberOfPoints=...> in the XML header")
    return sum(int(c) for c in counts)


class _EmptyMesh:
    """Stand-in for a meshio.Mesh of a 0-point snapshot."""

    def __init__(self, points, point_data, field_data):
        self.points, self.point_data, self.field_data = points, point_data, field_data


def empty_mesh_from_header(vtu_path, np):
    """Builds an empty mesh whose point-data names come from the XML header."""
    with open(vtu_path, "rb") as f:
        raw = f.read()
    cut = raw.find(b"<AppendedData")
    header = (raw if cut < 0 else raw[:cut]).decode("utf-8", "replace")
    m = re.search(r"<PointData\b[^>]*>(.*?)</PointData>", header, re.S)
    names = re.findall(r'<DataArray\b[^>]*\bName="([^"]*)"', m.group(1)) if m else []
    names = [ET.fromstring(f'<a n="{x}"/>').get("n") for x in names]  # unescape
    return _EmptyMesh(np.zeros((0, 3)), {x: np.zeros((0,)) for x in names}, {})


def as_per_point(arr, np):
    """Squeezes (n, 1) arrays to (n,) so scalars dump as flat lists."""
    arr = np.asarray(arr)
    if arr.ndim == 2 and arr.shape[1] == 1:
        arr = arr[:, 0]
    return arr


def main():
    ap = argparse.ArgumentParser(description="Validate a .pvd series of .vtu files.")
    ap.add_argument("pvd", metavar="PVD_FILE")
    ap.add_argument("--expect-fields", default="", help="comma-separated point-data names")
    ap.add_argument("--expect-points", type=int, default=None, metavar="N")
    ap.add_argument("--dump-first", default=None, metavar="FIELD")
    args = ap.parse_args()

    try:
        import meshio
        import numpy as np
    except ImportError as e:
        fail(f"cannot import meshio/numpy ({e}); install them with: {INSTALL_HINT}")

    expect_fields = [s.strip() for s in args.expect_fields.split(",") if s.strip()]
    entries = parse_pvd(args.pvd)

    prev = None
    for t, _, shown in entries:
        if not math.isfinite(t):
            fail(f"non-finite time {t} for {shown}")
        if prev is not None and not t > prev:
            fail(f"times not strictly increasing: {prev!r} then {t!r} ({shown})")
        prev = t

    counts = []
    dump = None
    for k, (t, path, shown) in enumerate(entries):
        if not os.path.isfile(path):
            fail(f"{shown} (t={t!r}) referenced by the .pvd does not exist: {path}")
        n_header = header_point_count(path)
        try:
            mesh = meshio.read(path)
        except Exception as e:  # meshio raises many different types
            if n_header != 0:
                fail(f"meshio cannot read {shown}: {type(e).__name__}: {e}")
            # meshio 5 cannot read a valid 0-point file (VTK/ParaView can);
            # take the array names from the XML header instead.
            mesh = empty_mesh_from_header(path, np)
        n = int(mesh.points.shape[0])
        if n != n_header:
            fail(f"{shown}: meshio read {n} points but the header says {n_header}")
        if args.expect_points is not None and n != args.expect_points:
            fail(f"{shown}: {n} points, expected {args.expect_points}")
        if not np.all(np.isfinite(mesh.points)):
            fail(f"{shown}: non-finite point coordinates")
        for name in expect_fields:
            if name not in mesh.point_data:
                have = ", ".join(sorted(mesh.point_data)) or "none"
                fail(f"{shown}: missing point-data field {name!r} (has: {have})")
        for name, arr in mesh.point_data.items():
            arr = np.asarray(arr)
            if arr.shape[0] != n:
                fail(f"{shown}: field {name!r} has {arr.shape[0]} tuples for {n} points")
            if arr.dtype.kind in "fc" and not np.all(np.isfinite(arr)):
                bad = int(np.count_nonzero(~np.isfinite(arr)))
                fail(f"{shown}: field {name!r} has {bad} non-finite values")
        tv = mesh.field_data.get("TimeValue")
        if tv is not None:
            tv = np.asarray(tv).ravel()
            if tv.size != 1 or not math.isclose(float(tv[0]), t, rel_tol=1e-12, abs_tol=1e-300):
                fail(f"{shown}: FieldData TimeValue {tv.tolist()} != .pvd time {t!r}")
        if k == 0 and args.dump_first is not None:
            if args.dump_first not in mesh.point_data:
                fail(f"{shown}: --dump-first field {args.dump_first!r} not present")
            dump = as_per_point(mesh.point_data[args.dump_first], np).tolist()
        counts.append(n)

    if dump is not None:
        print("DUMP " + json.dumps(dump))
    fields_txt = ",".join(expect_fields) if expect_fields else "(none requested)"
    print(
        f"check_vtk: OK: {len(entries)} snapshots in {args.pvd}, "
        f"t=[{entries[0][0]!r}, {entries[-1][0]!r}], "
        f"points {min(counts)}..{max(counts)}, fields {fields_txt} present, all values finite"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
