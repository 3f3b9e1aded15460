#!/usr/bin/env python3
"""Validate a ParaView .pvd series of VTK .vtu snapshots written by rheosph.

Why VTK and not meshio: meshio 5.3.5 mislabels point-data arrays of
raw-appended .vtu files such as ours (with 12 fields it returns the arrays
named "pressure" and "gamma_dot" swapped), and it cannot read a valid
0-point file. This script therefore reads every snapshot with VTK's own
vtkXMLUnstructuredGridReader, the reader ParaView uses.

Usage:
    check_vtk.py PVD_FILE [--expect-fields a,b,c] [--expect-points N]
                          [--dump-first FIELD]

The .pvd collection is parsed with xml.etree (times and files); every .vtu it
references is read with vtkXMLUnstructuredGridReader. Checks:
  * the .pvd is a VTK Collection with at least one DataSet;
  * times are finite and strictly increasing;
  * every referenced file exists and VTK reads it without errors;
  * the number of points VTK returns equals the NumberOfPoints in the .vtu
    XML header, and every point-data array has one entry per point;
  * VTK returns exactly the point-data arrays named in the XML header, each
    with the NumberOfComponents given there;
  * --expect-points N: every snapshot has exactly N points;
  * --expect-fields a,b,c: every snapshot has these point-data fields;
  * all coordinates and point-data values are finite;
  * if a snapshot carries FieldData TimeValue, it matches the .pvd time.

--dump-first FIELD prints the first snapshot's FIELD values as JSON on a line
starting with "DUMP " (one number per point, or a list per point for
multi-component arrays), for round-trip tests.

Exit status 0 with a one-line summary on success, 1 with an error message
otherwise. Requires: pip install vtk numpy
"""

import argparse
import json
import math
import os
import re
import sys
import xml.etree.ElementTree as ET

INSTALL_HINT = "pip install vtk numpy"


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


def read_header(vtu_path):
    """Parses the XML part of a .vtu (everything before <AppendedData>).

    Returns (point_count, {point_data_name: number_of_components}), the point
    count summed over <Piece> tags.
    """
    try:
        with open(vtu_path, "rb") as f:
            raw = f.read()
    except OSError as e:
        fail(f"cannot read {vtu_path}: {e}")
    cut = raw.find(b"<AppendedData")
    header = (raw if cut < 0 else raw[:cut]).decode("utf-8", "replace")
    counts = re.findall(r'<Piece\b[^>]*\bNumberOfPoints\s*=\s*"(\d+)"', header)
    if not counts:
        fail(f"{vtu_path}: no <Piece NumberOfPoints=...> in the XML header")
    arrays = {}
    for block in re.findall(r"<PointData\b[^>]*>(.*?)</PointData>", header, re.S):
        for tag in re.findall(r"<DataArray\b[^>]*>", block):
            if not tag.endswith("/>"):
                tag = tag[:-1] + "/>"
            try:
                el = ET.fromstring(tag)  # also unescapes attribute values
            except ET.ParseError as e:
                fail(f"{vtu_path}: malformed point-data tag {tag!r}: {e}")
            name = el.get("Name")
            if name is None:
                fail(f"{vtu_path}: point-data DataArray without Name: {tag!r}")
            arrays[name] = int(el.get("NumberOfComponents", "1"))
    return sum(int(c) for c in counts), arrays


def read_vtu(vtu_path, vtk):
    """Reads a .vtu with vtkXMLUnstructuredGridReader; fails on any VTK error."""
    log = vtk.vtkStringOutputWindow()
    previous = vtk.vtkOutputWindow.GetInstance()
    vtk.vtkOutputWindow.SetInstance(log)
    errors = []
    try:
        reader = vtk.vtkXMLUnstructuredGridReader()
        reader.AddObserver("ErrorEvent", lambda obj, ev: errors.append(ev))
        reader.SetFileName(vtu_path)
        reader.Update()
        code = reader.GetErrorCode()
    finally:
        vtk.vtkOutputWindow.SetInstance(previous)
    text = log.GetOutput().strip()
    if errors or code != 0 or "ERROR" in text:
        detail = text or vtk.vtkErrorCode.GetStringFromErrorCode(code)
        fail(f"VTK cannot read {vtu_path}: {detail}")
    out = reader.GetOutput()
    if out is None:
        fail(f"VTK returned no dataset for {vtu_path}")
    return reader, out


def main():
    ap = argparse.ArgumentParser(description="Validate a .pvd series of .vtu files.")
    ap.add_argument("pvd", metavar="PVD_FILE")
    ap.add_argument("--expect-fields", default="", help="comma-separated point-data names")
    ap.add_argument("--expect-points", type=int, default=None, metavar="N")
    ap.add_argument("--dump-first", default=None, metavar="FIELD")
    args = ap.parse_args()

    try:
        import numpy as np
        import vtk
        from vtk.util.numpy_support import vtk_to_numpy
    except ImportError as e:
        fail(f"cannot import vtk/numpy ({e}); install them with: {INSTALL_HINT}")
    # VTK errors are collected by read_vtu() and reported through fail();
    # keep VTK's logger from printing them a second time.
    vtk.vtkLogger.SetStderrVerbosity(vtk.vtkLogger.VERBOSITY_OFF)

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
        n_header, header_arrays = read_header(path)
        reader, grid = read_vtu(path, vtk)

        n = int(grid.GetNumberOfPoints())
        if n != n_header:
            fail(f"{shown}: VTK read {n} points but the header says {n_header}")
        if args.expect_points is not None and n != args.expect_points:
            fail(f"{shown}: {n} points, expected {args.expect_points}")
        vtk_points = grid.GetPoints()
        if vtk_points is not None and n > 0:
            points = np.array(vtk_to_numpy(vtk_points.GetData()))
            if points.shape[0] != n or not np.all(np.isfinite(points)):
                fail(f"{shown}: bad or non-finite point coordinates")

        pd = grid.GetPointData()
        point_data = {}
        for i in range(pd.GetNumberOfArrays()):
            arr = pd.GetAbstractArray(i)
            name = arr.GetName()
            if name in point_data:
                fail(f"{shown}: duplicate point-data array {name!r}")
            if arr.GetNumberOfTuples() != n:
                fail(f"{shown}: field {name!r} has {arr.GetNumberOfTuples()} tuples for {n} points")
            comps = arr.GetNumberOfComponents()
            if header_arrays.get(name) != comps:
                fail(
                    f"{shown}: VTK returned field {name!r} with {comps} components; "
                    f"the header says {header_arrays.get(name, 'no such field')}"
                )
            # Copy: vtk_to_numpy shares memory with the VTK array.
            values = np.array(vtk_to_numpy(arr)) if n > 0 else np.zeros((0,))
            if values.shape[0] != n:
                fail(f"{shown}: field {name!r} has {values.shape[0]} values for {n} points")
            if values.dtype.kind in "fc" and not np.all(np.isfinite(values)):
                bad = int(np.count_nonzero(~np.isfinite(values)))
                fail(f"{shown}: field {name!r} has {bad} non-finite values")
            point_data[name] = values
        missing_in_vtk = sorted(set(header_arrays) - set(point_data))
        if missing_in_vtk:
            fail(f"{shown}: VTK did not return header fields {missing_in_vtk}")
        for name in expect_fields:
            if name not in point_data:
                have = ", ".join(sorted(point_data)) or "none"
                fail(f"{shown}: missing point-data field {name!r} (has: {have})")

        fd = grid.GetFieldData()
        tv_arr = fd.GetAbstractArray("TimeValue") if fd is not None else None
        if tv_arr is not None:
            tv = np.array(vtk_to_numpy(tv_arr)).ravel()
            if tv.size != 1 or not math.isclose(float(tv[0]), t, rel_tol=1e-12, abs_tol=1e-300):
                fail(f"{shown}: FieldData TimeValue {tv.tolist()} != .pvd time {t!r}")

        if k == 0 and args.dump_first is not None:
            if args.dump_first not in point_data:
                fail(f"{shown}: --dump-first field {args.dump_first!r} not present")
            values = point_data[args.dump_first]
            if values.ndim == 2 and values.shape[1] == 1:
                values = values[:, 0]
            dump = values.tolist()
        counts.append(n)
        del reader, grid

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
