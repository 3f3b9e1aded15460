#!/usr/bin/env python3
"""Compare rheosph's .vtu/.pvd files as read by outside clients, array by array.

Run through scripts/client_check.sh, which installs the clients, builds the program, runs a
short case and writes the fixture files of tests/vtk_reader.rs. By hand:

    python client_check.py compare [--pvpython PVPYTHON] INPUT...

INPUT is a .pvd, a .vtu or a folder (searched recursively for both). Every .vtu is read by

  * raw      this script's own parser: the XML header with xml.etree, each appended block read
             at its offset with numpy (the reference; tests/vtk_reader.rs checks that the
             fixture files hold exactly the values written, with a reader of its own);
  * vtk      VTK's vtkXMLUnstructuredGridReader (the reader ParaView uses);
  * pyvista  pyvista.read;
  * meshio   meshio.read;
  * paraview pvpython's XMLUnstructuredGridReader (only with --pvpython; ParaView's own
             Python, run as a separate process in the "pvdump" mode of this script).

and every array (Points, each PointData and FieldData array, the cells' connectivity,
offsets and types) is compared with the reference, bit for bit: same dtype, same shape, same
bits (so NaN, -0.0 and subnormals count; tolerance: none). Each .pvd's times are read by
pyvista's PVDReader (and ParaView's PVDReader) and compared with the timestep attributes and
with each file's own TimeValue (within half a unit of its 15th significant digit, as written).

Normalisations, all lossless: VTK and ParaView return the cell offsets with a leading 0
(dropped); meshio returns cells as blocks of one type (connectivity flattened, types as VTK
ids). Known client limitation, reported and not counted as a difference: meshio 5.3.5 cannot
read a file with 0 cells (IndexError in its vtk_cells_from_data).

Exit status 0 if every reader agrees with the reference on every array, 1 otherwise.
"""

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import warnings
import xml.etree.ElementTree as ET

VTK_DTYPES = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "Int32": "<i4", "UInt8": "u1"}


# ------------------------------------------------------------------------------------------
# The reference: our own parse of the file
# ------------------------------------------------------------------------------------------

def read_raw(path):
    """Parses a raw-appended UInt64-header .vtu; returns {key: numpy array}."""
    import numpy as np

    with open(path, "rb") as f:
        raw = f.read()
    m = re.search(rb"<AppendedData[^>]*>", raw)
    if m is None:
        raise ValueError("no <AppendedData>")
    header = raw[: m.end()].decode("utf-8")
    root = ET.fromstring(header + "</AppendedData></VTKFile>")
    if root.get("header_type") != "UInt64" or root.get("byte_order") != "LittleEndian":
        raise ValueError("expected header_type UInt64, LittleEndian")
    if root.find("AppendedData").get("encoding") != "raw":
        raise ValueError("expected raw appended data")
    start = raw.index(b"_", m.end()) + 1
    piece = root.find("UnstructuredGrid/Piece")
    n_points = int(piece.get("NumberOfPoints"))
    n_cells = int(piece.get("NumberOfCells"))
    out = {}
    sections = [
        ("field", root.find("UnstructuredGrid/FieldData"), None),
        ("point", piece.find("PointData"), n_points),
        ("points", piece.find("Points"), n_points),
        ("cells", piece.find("Cells"), n_cells),
    ]
    for prefix, parent, tuples in sections:
        if parent is None:
            continue
        for da in parent.findall("DataArray"):
            name = da.get("Name")
            if da.get("format") != "appended":
                raise ValueError(f"{name}: format {da.get('format')}")
            comps = int(da.get("NumberOfComponents", "1"))
            n = int(da.get("NumberOfTuples")) if tuples is None else tuples
            dtype = np.dtype(VTK_DTYPES[da.get("type")])
            off = start + int(da.get("offset"))
            size = int(np.frombuffer(raw, "<u8", 1, off)[0])
            if size != n * comps * dtype.itemsize:
                raise ValueError(f"{name}: block of {size} bytes for {n} x {comps} {dtype}")
            values = np.frombuffer(raw, dtype, n * comps, off + 8).astype(dtype.newbyteorder("="))
            key = "points" if prefix == "points" else f"{prefix}/{name}"
            out[key] = values.reshape(n, comps) if comps > 1 or prefix == "points" else values
    return out


def parse_pvd(path):
    """[(timestep text, absolute file)] of a .pvd, with xml.etree."""
    root = ET.parse(path).getroot()
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        raise ValueError(f"{path}: not a VTK Collection")
    base = os.path.dirname(os.path.abspath(path))
    return [(ds.get("timestep"), os.path.join(base, ds.get("file")))
            for ds in root.iter("DataSet")]


# ------------------------------------------------------------------------------------------
# The clients
# ------------------------------------------------------------------------------------------

def vtk_arrays(grid):
    """Every array of a vtkUnstructuredGrid (VTK or ParaView), keyed as read_raw does."""
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy

    def arr(a):
        return np.array(vtk_to_numpy(a))  # a copy: vtk_to_numpy shares VTK's memory

    out = {}
    fd = grid.GetFieldData()
    for i in range(fd.GetNumberOfArrays()):
        a = fd.GetAbstractArray(i)
        out[f"field/{a.GetName()}"] = arr(a)
    pd = grid.GetPointData()
    for i in range(pd.GetNumberOfArrays()):
        a = pd.GetAbstractArray(i)
        out[f"point/{a.GetName()}"] = arr(a)
    n = grid.GetNumberOfPoints()
    if grid.GetPoints() is not None:
        out["points"] = arr(grid.GetPoints().GetData()).reshape(n, 3)
    else:
        out["points"] = np.zeros((0, 3))
    cells = grid.GetCells()
    if cells is not None:
        out["cells/connectivity"] = arr(cells.GetConnectivityArray())
        offsets = arr(cells.GetOffsetsArray())
        out["cells/offsets"] = offsets[1:] if offsets.size and offsets[0] == 0 else offsets
    # GetCellTypesArray() exists in every VTK 9 (deprecated from 9.6 on, where GetCellTypes()
    # with no argument replaces it; before 9.6 GetCellTypes needs an argument).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        types = grid.GetCellTypesArray()
    out["cells/types"] = arr(types) if types is not None else np.zeros(0, "u1")
    return out


def read_vtk(path):
    import vtk

    errors = []
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.AddObserver("ErrorEvent", lambda obj, ev: errors.append(ev))
    reader.SetFileName(path)
    reader.Update()
    if errors or reader.GetErrorCode() != 0:
        raise RuntimeError(f"VTK reported an error reading {path}")
    return vtk_arrays(reader.GetOutput())


def read_pyvista(path):
    import numpy as np
    import pyvista as pv

    mesh = pv.read(path)
    out = {f"field/{k}": np.array(mesh.field_data[k]) for k in mesh.field_data.keys()}
    out.update({f"point/{k}": np.array(mesh.point_data[k]) for k in mesh.point_data.keys()})
    out["points"] = np.array(mesh.points).reshape(-1, 3)
    out["cells/connectivity"] = np.array(mesh.cell_connectivity)
    offsets = np.array(mesh.cell_offsets if hasattr(mesh, "cell_offsets") else mesh.offset)
    out["cells/offsets"] = offsets[1:] if offsets.size and offsets[0] == 0 else offsets
    out["cells/types"] = np.array(mesh.celltypes)
    return out


def read_meshio(path):
    import meshio
    import numpy as np
    from meshio._vtk_common import meshio_to_vtk_type

    mesh = meshio.read(path, file_format="vtu")
    out = {f"field/{k}": np.array(v) for k, v in mesh.field_data.items()}
    out.update({f"point/{k}": np.array(v) for k, v in mesh.point_data.items()})
    out["points"] = np.array(mesh.points)
    conn, types, offsets, end = [], [], [], 0
    for block in mesh.cells:
        data = np.asarray(block.data)
        conn.append(data.ravel())
        types.append(np.full(len(data), meshio_to_vtk_type[block.type], "u1"))
        offsets.append(end + data.shape[1] * np.arange(1, len(data) + 1))
        end += data.size
    out["cells/connectivity"] = np.concatenate(conn) if conn else np.zeros(0, "i8")
    out["cells/offsets"] = np.concatenate(offsets) if offsets else np.zeros(0, "i8")
    out["cells/types"] = np.concatenate(types) if types else np.zeros(0, "u1")
    return out


def pvdump(out_path, files, pvds):
    """Runs under pvpython: reads each file with ParaView and saves its arrays (.npz) and the
    PVD times (.json)."""
    import numpy as np
    from paraview import servermanager, simple

    arrays = {}
    for k, path in enumerate(files):
        reader = simple.XMLUnstructuredGridReader(FileName=[path])
        reader.UpdatePipeline()
        grid = servermanager.Fetch(reader)
        for key, value in vtk_arrays(grid).items():
            arrays[f"{k}|{key}"] = value
        simple.Delete(reader)
    np.savez(out_path + ".npz", **arrays)
    times = {}
    for pvd in pvds:
        reader = simple.PVDReader(FileName=pvd)
        tv = reader.TimestepValues
        times[pvd] = [float(t) for t in tv] if hasattr(tv, "__len__") else [float(tv)]
        simple.Delete(reader)
    with open(out_path + ".json", "w") as f:
        json.dump(times, f)


def read_paraview_all(pvpython, files, pvds):
    """{file: arrays} and {pvd: times} as ParaView reads them, via one pvpython process."""
    import numpy as np

    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "pv")
        cmd = [pvpython, "--no-mpi", os.path.abspath(__file__), "pvdump", out,
               "--files", *files, "--pvds", *pvds]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"pvpython failed ({r.returncode}):\n{r.stdout}\n{r.stderr}")
        data = np.load(out + ".npz")
        per_file = {f: {} for f in files}
        for key in data.files:
            k, name = key.split("|", 1)
            per_file[files[int(k)]][name] = data[key]
        with open(out + ".json") as f:
            times = json.load(f)
    return per_file, times


# ------------------------------------------------------------------------------------------
# Comparison
# ------------------------------------------------------------------------------------------

def differences(ref, got):
    """Keys whose arrays differ (dtype, shape or bits), plus missing and extra keys."""
    import numpy as np

    diffs = []
    for key in sorted(set(ref) | set(got)):
        if key not in got:
            diffs.append(f"{key}: missing")
            continue
        if key not in ref:
            diffs.append(f"{key}: not in the file")
            continue
        a, b = np.asarray(ref[key]), np.asarray(got[key])
        if key.startswith("cells/"):
            # Cell arrays: the values count (VTK may widen the id type).
            same = a.shape == b.shape and np.array_equal(a.astype("i8"), b.astype("i8"))
            why = f"{b.dtype}{b.shape} values differ"
        else:
            bits = np.ascontiguousarray(b).tobytes()
            same_bits = a.dtype == b.dtype and a.size == b.size and a.tobytes() == bits
            same = same_bits and a.shape == b.shape
            problems = []
            if a.dtype != b.dtype:
                problems.append(f"dtype {b.dtype}, file has {a.dtype}")
            if a.shape != b.shape:
                problems.append(f"shape {b.shape}, file has {a.shape}")
            if a.dtype == b.dtype and not same_bits:
                owner = [k for k in ref if k != key and np.asarray(ref[k]).tobytes() == bits]
                problems.append("values differ" + (f" (they are {owner[0]}'s)" if owner else ""))
            why = "; ".join(problems)
        if not same:
            diffs.append(f"{key}: {why}")
    return diffs


def significant_digits(text):
    mant = re.split("[eE]", text)[0]
    return len(re.sub(r"\D", "", mant).lstrip("0").rstrip("0"))


def check_pvd_time(text, time_value):
    """The written time: at most 15 significant digits, within half a unit of the 15th
    significant digit of the file's TimeValue (exact if TimeValue has at most 15)."""
    t = float(text)
    if significant_digits(text) > 15:
        return f"{text}: more than 15 significant digits"
    if time_value == 0.0:
        return None if t == 0.0 else f"{text} for TimeValue 0"
    exp = math.floor(math.log10(abs(time_value)))
    half = 0.5 * 10.0 ** (exp - 14)
    if significant_digits(repr(time_value)) <= 15 and t != time_value:
        return f"{text} != TimeValue {time_value!r}"
    if abs(t - time_value) > half * (1 + 1e-9):
        return f"{text} is {abs(t - time_value):.3g} from TimeValue {time_value!r}"
    return None


def collect(inputs):
    files, pvds = [], []
    for item in inputs:
        if os.path.isdir(item):
            for d, _, names in sorted(os.walk(item)):
                for name in sorted(names):
                    p = os.path.join(d, name)
                    (files if name.endswith(".vtu") else pvds if name.endswith(".pvd") else []).append(p)
        elif item.endswith(".pvd"):
            pvds.append(item)
        else:
            files.append(item)
    for pvd in pvds:
        files.extend(f for _, f in parse_pvd(pvd))
    seen = set()
    files = [os.path.abspath(f) for f in files if not (os.path.abspath(f) in seen or seen.add(os.path.abspath(f)))]
    return files, [os.path.abspath(p) for p in pvds]


def compare(args):
    files, pvds = collect(args.inputs)
    if not files:
        print("client_check: FAIL: no .vtu files found", file=sys.stderr)
        return 1
    readers = {"vtk": read_vtk, "pyvista": read_pyvista, "meshio": read_meshio}
    skipped = []
    paraview, pv_times = None, {}
    if args.pvpython:
        paraview, pv_times = read_paraview_all(args.pvpython, files, pvds)
    else:
        skipped.append("paraview (pvpython not found; Debian: apt-get install paraview)")

    failures, known = [], []
    arrays_compared = 0
    for path in files:
        shown = os.path.relpath(path)
        ref = read_raw(path)
        n = len(ref["points"])
        results = {}
        for name, read in readers.items():
            try:
                results[name] = read(path)
            except Exception as e:  # noqa: BLE001 - any reader failure is reported
                if name == "meshio" and len(ref["cells/types"]) == 0:
                    known.append(f"{shown}: meshio cannot read a file with 0 cells ({type(e).__name__})")
                    continue
                results[name] = None
                failures.append(f"{shown}: {name} failed: {type(e).__name__}: {e}")
        if paraview is not None:
            results["paraview"] = paraview[path]
        line = []
        for name, got in results.items():
            if got is None:
                line.append(f"{name}: ERROR")
                continue
            diffs = differences(ref, got)
            arrays_compared += len(ref)
            if diffs:
                failures.extend(f"{shown}: {name}: {d}" for d in diffs)
            line.append(f"{name}: {'same' if not diffs else f'{len(diffs)} differ'}")
        print(f"{shown}: {n} points, {len(ref)} arrays; " + ", ".join(line))

    for pvd in pvds:
        before = len(failures)
        entries = parse_pvd(pvd)
        shown = os.path.relpath(pvd)
        written = [float(t) for t, _ in entries]
        for text, f in entries:
            tv = read_raw(f).get("field/TimeValue")
            if tv is None:
                failures.append(f"{shown}: {os.path.relpath(f)} has no TimeValue")
                continue
            why = check_pvd_time(text, float(tv[0]))
            if why:
                failures.append(f"{shown}: {why}")
        if any(b <= a for a, b in zip(written, written[1:])):
            failures.append(f"{shown}: times not strictly increasing")
        import pyvista as pv

        got = {"pyvista": [float(t) for t in pv.PVDReader(pvd).time_values]}
        if args.pvpython:
            got["paraview"] = pv_times.get(pvd, [])
        for name, times in got.items():
            if len(times) != len(written) or any(a != b for a, b in zip(times, written)):
                failures.append(f"{shown}: {name} reads times {times[:5]}..., written {written[:5]}...")
        verdict = "same" if len(failures) == before else "DIFFER"
        print(f"{shown}: {len(entries)} times, t = {entries[0][0]} .. {entries[-1][0]}; "
              f"{' and '.join(got)} read them: {verdict}")

    used = ["raw (reference)"] + list(readers) + (["paraview"] if args.pvpython else [])
    print(f"readers: {', '.join(used)}; skipped: {', '.join(skipped) or 'none'}")
    for k in known:
        print(f"known client limitation (not counted): {k}")
    if failures:
        for f in failures:
            print(f"client_check: DIFFERENCE: {f}", file=sys.stderr)
        print(f"client_check: FAIL: {len(failures)} differences", file=sys.stderr)
        return 1
    print(f"client_check: OK: {len(files)} files, {arrays_compared} array reads identical to "
          f"the reference, {len(pvds)} .pvd series")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="mode", required=True)
    c = sub.add_parser("compare")
    c.add_argument("--pvpython", default="")
    c.add_argument("inputs", nargs="+")
    d = sub.add_parser("pvdump")
    d.add_argument("out")
    d.add_argument("--files", nargs="*", default=[])
    d.add_argument("--pvds", nargs="*", default=[])
    args = ap.parse_args()
    if args.mode == "pvdump":
        pvdump(args.out, args.files, args.pvds)
        return 0
    return compare(args)


if __name__ == "__main__":
    sys.exit(main())
