#!/usr/bin/env python3
"""Value-based regression net for refactors: record what the shipped cases and short study runs
produce, and compare a later build against it within a stated tolerance.

    python3 scripts/regression.py record  FILE.json [--bin BIN] [--only SUBSTR]
    python3 scripts/regression.py compare scripts/regression-2f4b1b5.json   # against commit 2f4b1b5
    python3 scripts/regression.py compare FILE.json [--bin BIN] [--only SUBSTR] [--rtol R]

What is run (BIN defaults to target/release/rheosph; build it first with cargo build --release):

  * every shipped case (cases/*.toml, cases/lflow/, cases/lflow_3d/, cases/flow_table/) for about
    STEPS first time steps (as `rheosph check` reports the first step; end times are taken from the
    recorded file on compare, so both sides run the same cases), with 1 and 2 threads;
  * short study runs with their summary.json and report tables (STUDIES below): `rheosph lflow
    --dx 0.01` (all nine cases, 1.5 s of flow), `rheosph flowtable --dx 0.0075 --only
    series2_vgm` (0.5 s of the lift), and two that end on a stop rule: the L-flow's end wall (a
    0.2 m channel) and the flow table's end of the drops (one fast drop cycle, 0.5 s).

What is stored for each run: every number of timeseries.csv (by column), every number of
summary.json (flattened keys), the numbers of every table row of report.md, and for the last
particle .vtu every point array (count, min, max, sum, sum of squares, and every 37th value), with
the SHA-256 of the files.

Compare: a file whose SHA-256 is unchanged is reported `identical`. Otherwise each number is
compared with `|a - b| <= rtol * max(|a|, |b|, scale)`, where `scale` is the largest magnitude of
that column or array (so values near zero of a field are judged on the field's own scale).
`rtol` defaults to 1e-9: the size of a floating-point summation-order change after ~100 steps is
well below that for the 2D cases (measured: 0, since they are byte-identical between 1 and 2
threads); pass `--rtol` to accept a stated larger change, and say it. Exit status 1 on any
difference beyond the tolerance, on a new or missing run or column, or on a changed exit code.
Text (stop messages, report prose) is compared exactly and reported, never failed on: a message
may be reworded.
"""

import argparse
import glob
import hashlib
import json
import math
import os
import re
import struct
import subprocess
import sys
import tempfile

STEPS = 120
# summary.json keys that differ from run to run of the same build (timings, paths).
VOLATILE = r"(^|\.)(wall_time_s|particle_steps_per_s|particle_force_evaluations_per_s|elapsed_s)$|path|out_dir"
SAMPLE = 37
# summary.json keys added since a recording may have been made (key: when), reported as notes.
ADDED_KEYS = {"moved": "2026-12-24", "stop_message": "2026-12-24"}
# stop_reason's codes (2026-12-24; before, the stop rule's sentence or null at the end time).
STOP_CODES = {"flow_stop", "end_wall", "at_rest", "end_of_drops", "end_time"}


def cases():
    out = sorted(glob.glob("cases/*.toml"))
    for sub in ("lflow", "lflow_3d", "flow_table"):
        out += sorted(glob.glob(f"cases/{sub}/*.toml"))
    return out


STUDIES = {
    "study:lflow": ["lflow", "--dx", "0.01", "--end-time", "1.5", "--jobs", "2"],
    "study:flowtable": ["flowtable", "--dx", "0.0075", "--only", "series2_vgm", "--end-time", "0.5"],
    # Stop rules: the end wall of a short channel, and the end of one fast drop cycle (0.5 s).
    "study:lflow-end-wall": ["lflow", "--dx", "0.01", "--only", "series3_vgm", "--only", "series3_bingham",
                             "--set", "lflow.channel_length_m=0.2", "--end-time", "3", "--jobs", "2"],
    "study:flowtable-drops": ["flowtable", "--dx", "0.01", "--only", "series2_vgm", "--end-time", "0.6",
                              "--set", "flow_table.lift_speed_m_s=0.5", "--set", "flow_table.drops=1",
                              "--set", "flow_table.drop_rise_s=0.1", "--set", "flow_table.drop_period_s=0.3"],
}


def sha(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def first_dt(bin_, case):
    r = subprocess.run([bin_, "check", case], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"rheosph check {case} failed: {r.stderr}")
    m = re.search(r"first time step: ([0-9.eE+-]+) s", r.stdout)
    return float(m.group(1))


def num(s):
    try:
        v = float(s)
    except ValueError:
        return None
    return v


def read_csv(path):
    with open(path) as f:
        lines = [l.rstrip("\n") for l in f if l.strip() and not l.startswith("#")]
    head = lines[0].split(",")
    cols = {h: [] for h in head}
    for line in lines[1:]:
        for h, cell in zip(head, line.split(",")):
            v = num(cell)
            cols[h].append(v if v is not None else cell)
    return cols


def flatten(obj, prefix, out):
    if isinstance(obj, dict):
        for k, v in obj.items():
            flatten(v, f"{prefix}.{k}" if prefix else k, out)
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            flatten(v, f"{prefix}[{i}]", out)
    else:
        out[prefix] = obj
    return out


def report_rows(path):
    """Numbers of each table row of a markdown report, keyed by the row's first cell. Tables whose
    header names a timing (wall time, particle-steps/s) are left out: they are not results."""
    rows = {}
    header = None
    with open(path) as f:
        for line in f:
            if not line.startswith("|"):
                header = None
                continue
            if set(line.strip()) <= set("|-: "):
                continue
            if header is None:
                header = line
                continue
            if re.search(r"wall time|particle-steps|time to solution", header, re.I):
                continue
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            nums = [float(x) for c in cells[1:] for x in re.findall(r"[-+]?\d+\.?\d*(?:[eE][-+]?\d+)?", c)]
            key = cells[0]
            while key in rows:
                key += "'"
            rows[key] = {"numbers": nums, "text": " | ".join(cells[1:])}
    return rows


def read_vtu(path):
    """Point arrays of a raw-appended, UInt64-header .vtu as written by rheosph (io/vtk.rs)."""
    with open(path, "rb") as f:
        raw = f.read()
    m = re.search(rb"<AppendedData[^>]*>\s*_", raw)
    base = m.end()
    arrays = {}
    sizes = {"Float64": ("d", 8), "Int32": ("i", 4), "Int64": ("q", 8), "UInt8": ("B", 1)}
    for a in re.finditer(rb"<DataArray ([^>]*)/>", raw[: m.start()]):
        attrs = dict(re.findall(rb'(\w+)="([^"]*)"', a.group(1)))
        name = attrs[b"Name"].decode()
        code, width = sizes[attrs[b"type"].decode()]
        off = base + int(attrs[b"offset"])
        (nbytes,) = struct.unpack_from("<Q", raw, off)
        vals = struct.unpack_from(f"<{nbytes // width}{code}", raw, off + 8)
        arrays[name] = vals
    return arrays


def vtu_summary(path):
    out = {}
    for name, vals in read_vtu(path).items():
        if name in ("connectivity", "offsets", "types"):
            continue
        fin = [v for v in vals if math.isfinite(v)]
        out[name] = {
            "n": len(vals),
            "min": min(fin) if fin else None,
            "max": max(fin) if fin else None,
            "sum": math.fsum(fin),
            "sumsq": math.fsum(v * v for v in fin),
            "sample": [vals[i] for i in range(0, len(vals), SAMPLE)],
        }
    return out


def collect(folder):
    """Everything this net stores of one run folder (a run or a study's run)."""
    res = {}
    ts = os.path.join(folder, "timeseries.csv")
    if os.path.exists(ts):
        res["timeseries.csv"] = {"sha256": sha(ts), "columns": read_csv(ts)}
    sj = os.path.join(folder, "summary.json")
    if os.path.exists(sj):
        with open(sj) as f:
            flat = flatten(json.load(f), "", {})
        # Wall-clock figures and paths differ from run to run: not results.
        flat = {k: v for k, v in flat.items() if not re.search(VOLATILE, k)}
        res["summary.json"] = flat
    vtus = sorted(f for f in glob.glob(os.path.join(folder, "**", "*.vtu"), recursive=True)
                  if "wall" not in os.path.basename(f))
    if vtus:
        res["last_vtu"] = {"file": os.path.relpath(vtus[-1], folder), "sha256": sha(vtus[-1]),
                           "arrays": vtu_summary(vtus[-1])}
    return res


def run_case(bin_, case, end, threads, tmp):
    out = os.path.join(tmp, f"{os.path.basename(case)}.{threads}")
    cmd = [bin_, "run", case, "--out", out, "--quiet", "--threads", str(threads), "--end-time", repr(end)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    res = {"rc": r.returncode}
    res.update(collect(out))
    return res


def run_study(bin_, args, tmp, name):
    out = os.path.join(tmp, name.replace(":", "_"))
    r = subprocess.run([bin_] + args + ["--out", out], capture_output=True, text=True)
    res = {"rc": r.returncode, "args": args}
    rep = os.path.join(out, "report.md")
    if os.path.exists(rep):
        res["report.md"] = report_rows(rep)
    runs = {}
    for sj in sorted(glob.glob(os.path.join(out, "**", "summary.json"), recursive=True)):
        sub = os.path.relpath(os.path.dirname(sj), out)
        if sub != ".":
            runs[sub] = collect(os.path.dirname(sj))
    res["runs"] = runs
    return res


class Cmp:
    def __init__(self, rtol):
        self.rtol = rtol
        self.fails = []
        self.notes = []
        self.worst = 0.0

    def numbers(self, where, a, b, scale=None):
        if len(a) != len(b):
            self.fails.append(f"{where}: {len(a)} values recorded, {len(b)} now")
            return
        fin = [abs(x) for x in list(a) + list(b) if isinstance(x, float) and math.isfinite(x)]
        scale = max(fin, default=0.0) if scale is None else scale
        for i, (x, y) in enumerate(zip(a, b)):
            if isinstance(x, float) and isinstance(y, float):
                if math.isnan(x) and math.isnan(y):
                    continue
                d = abs(x - y)
                ref = max(abs(x), abs(y), scale)
                rel = d / ref if ref > 0 else (0.0 if d == 0 else math.inf)
                self.worst = max(self.worst, rel)
                if not rel <= self.rtol:
                    self.fails.append(f"{where}[{i}]: {x!r} -> {y!r} (relative {rel:.2e})")
                    return
            elif x != y:
                if isinstance(x, str) or isinstance(y, str):
                    self.notes.append(f"{where}[{i}]: text {x!r} -> {y!r}")
                else:
                    self.fails.append(f"{where}[{i}]: {x!r} -> {y!r}")
                    return

    def value(self, where, x, y):
        if isinstance(x, (int, float)) and isinstance(y, (int, float)) and not isinstance(x, bool) \
                and not isinstance(y, bool):
            self.numbers(where, [float(x)], [float(y)])
        elif x != y:
            if isinstance(x, str) and isinstance(y, str):
                self.notes.append(f"{where}: text {x!r} -> {y!r}")
            else:
                self.fails.append(f"{where}: {x!r} -> {y!r}")

    def run(self, where, a, b):
        if a.get("rc") != b.get("rc"):
            self.fails.append(f"{where}: exit code {a.get('rc')} -> {b.get('rc')}")
        for part in ("timeseries.csv", "summary.json", "last_vtu"):
            if (part in a) != (part in b):
                self.fails.append(f"{where}: {part} {'missing now' if part in a else 'new'}")
        if "timeseries.csv" in a and "timeseries.csv" in b:
            ta, tb = a["timeseries.csv"], b["timeseries.csv"]
            if ta["sha256"] != tb["sha256"]:
                for col in sorted(set(ta["columns"]) | set(tb["columns"])):
                    if col not in ta["columns"] or col not in tb["columns"]:
                        self.fails.append(f"{where}: timeseries column {col} only on one side")
                        continue
                    self.numbers(f"{where}: timeseries {col}", ta["columns"][col], tb["columns"][col])
        if "summary.json" in a and "summary.json" in b:
            sa, sb = a["summary.json"], b["summary.json"]
            for k in sorted(set(sa) | set(sb)):
                if k in ADDED_KEYS and k not in sa:
                    self.notes.append(f"{where}: summary key {k} new (added {ADDED_KEYS[k]})")
                    continue
                if k == "stop_reason" and sb.get(k) in STOP_CODES and sa.get(k) not in STOP_CODES:
                    # Recorded before stop_reason became a code: the sentence (or null, the end
                    # time) against the code and stop_message now.
                    was, now = sa.get(k), sb.get("stop_message")
                    if (was is None) != (sb[k] == "end_time"):
                        self.fails.append(f"{where}: stop {was!r} -> {sb[k]!r}")
                    elif was is not None and was != now:
                        self.notes.append(f"{where}: stop text {was!r} -> {now!r}")
                    continue
                if k not in sa or k not in sb:
                    self.fails.append(f"{where}: summary key {k} only {'recorded' if k in sa else 'now'}")
                else:
                    self.value(f"{where}: summary {k}", sa[k], sb[k])
        if "last_vtu" in a and "last_vtu" in b:
            va, vb = a["last_vtu"], b["last_vtu"]
            if va["file"] != vb["file"]:
                self.fails.append(f"{where}: last vtu {va['file']} -> {vb['file']}")
            if va["sha256"] != vb["sha256"]:
                for name in sorted(set(va["arrays"]) | set(vb["arrays"])):
                    if name not in va["arrays"] or name not in vb["arrays"]:
                        self.fails.append(f"{where}: vtu array {name} only on one side")
                        continue
                    xa, xb = va["arrays"][name], vb["arrays"][name]
                    scale = max(abs(xa["min"] or 0), abs(xa["max"] or 0))
                    if xa["n"] != xb["n"]:
                        self.fails.append(f"{where}: vtu {name} has {xa['n']} -> {xb['n']} values")
                        continue
                    self.numbers(f"{where}: vtu {name} sample", xa["sample"], xb["sample"], scale)
                    for stat in ("min", "max"):
                        self.value(f"{where}: vtu {name} {stat}", xa[stat], xb[stat])
                    n = max(xa["n"], 1)
                    self.numbers(f"{where}: vtu {name} sum", [xa["sum"]], [xb["sum"]], scale * n)
                    self.numbers(f"{where}: vtu {name} sumsq", [xa["sumsq"]], [xb["sumsq"]], scale * scale * n)

    def study(self, where, a, b):
        if a.get("rc") != b.get("rc"):
            self.fails.append(f"{where}: exit code {a.get('rc')} -> {b.get('rc')}")
        ra, rb = a.get("report.md", {}), b.get("report.md", {})
        for k in sorted(set(ra) | set(rb)):
            if k not in ra or k not in rb:
                self.notes.append(f"{where}: report row {k!r} only {'recorded' if k in ra else 'now'}")
                continue
            self.numbers(f"{where}: report row {k!r}", ra[k]["numbers"], rb[k]["numbers"])
            if ra[k]["text"] != rb[k]["text"]:
                self.notes.append(f"{where}: report row {k!r} text changed")
        for sub in sorted(set(a["runs"]) | set(b["runs"])):
            if sub not in a["runs"] or sub not in b["runs"]:
                self.fails.append(f"{where}: run {sub} only {'recorded' if sub in a['runs'] else 'now'}")
                continue
            self.run(f"{where}/{sub}", a["runs"][sub], b["runs"][sub])


def identical(a, b):
    def digest(r):
        return ({k: r.get(k, {}).get("sha256") for k in ("timeseries.csv", "last_vtu")}, r.get("summary.json"), r.get("rc"))
    if "runs" in a:
        return a.get("report.md") == b.get("report.md") and a.get("rc") == b.get("rc") and \
            set(a["runs"]) == set(b.get("runs", {})) and \
            all(digest(a["runs"][s]) == digest(b["runs"][s]) for s in a["runs"])
    return all(digest(a[t]) == digest(b[t]) for t in ("threads1", "threads2"))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", choices=["record", "compare"])
    ap.add_argument("file")
    ap.add_argument("--bin", default=os.path.join("target", "release", "rheosph"))
    ap.add_argument("--only", default=None, help="run only the entries whose name contains this")
    ap.add_argument("--rtol", type=float, default=1e-9)
    ap.add_argument("--no-studies", action="store_true", help="skip the short study runs")
    args = ap.parse_args()
    old = {}
    if args.mode == "compare":
        with open(args.file) as f:
            old = json.load(f)
    new = {}
    status = 0
    with tempfile.TemporaryDirectory() as tmp:
        names = cases() + ([] if args.no_studies else list(STUDIES))
        if args.only:
            names = [n for n in names if args.only in n]
        for name in names:
            if name in STUDIES:
                entry = run_study(args.bin, STUDIES[name], tmp, name)
            else:
                end = old[name]["end_time_s"] if name in old else STEPS * first_dt(args.bin, name)
                entry = {"end_time_s": end}
                for threads in (1, 2):
                    entry[f"threads{threads}"] = run_case(args.bin, name, end, threads, tmp)
            new[name] = entry
            if args.mode == "record":
                print(f"recorded {name}", flush=True)
                continue
            if name not in old:
                print(f"NEW  {name} (not recorded)")
                status = 1
                continue
            c = Cmp(args.rtol)
            if identical(old[name], entry):
                verdict = "identical"
            else:
                if name in STUDIES:
                    c.study(name, old[name], entry)
                else:
                    for t in ("threads1", "threads2"):
                        c.run(f"{name} {t}", old[name][t], entry[t])
                verdict = "FAIL" if c.fails else f"within rtol {args.rtol:g} (largest {c.worst:.1e})"
            print(f"{verdict:>10}  {name}", flush=True)
            for line in c.fails[:10]:
                print(f"    {line}")
            for line in c.notes[:5]:
                print(f"    note: {line}")
            if c.fails:
                status = 1
    if args.mode == "record":
        with open(args.file, "w") as f:
            json.dump(new, f, separators=(",", ":"), sort_keys=True)
        print(f"recorded {len(new)} entries in {args.file}")
        return 0
    missing = [n for n in old if n not in new and (not args.only or args.only in n)
               and not (args.no_studies and n in STUDIES)]
    for n in missing:
        print(f"MISSING {n} (recorded, not run)")
    return 1 if (status or missing) else 0


if __name__ == "__main__":
    sys.exit(main())
