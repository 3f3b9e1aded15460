#!/usr/bin/env python3
"""Byte-identity check of the shipped cases across a refactor.

Runs every case of cases/ (cases/*.toml, cases/lflow/, cases/lflow_3d/) for a short end time
(about STEPS first time steps, as `rheosph check` reports them) with 1 and 2 threads, and
hashes its timeseries.csv and its last particle VTU file.

    python3 scripts/hash_check.py record  scripts/hashes.json   # before a change
    python3 scripts/hash_check.py compare scripts/hashes.json   # after it: exit 1 on a difference

The binary is target/release/rheosph (build it first: cargo build --release). The end times
are taken from the recorded file on compare, so both sides run the same cases.
"""

import glob
import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile

STEPS = 120
BIN = os.path.join("target", "release", "rheosph")


def cases():
    out = sorted(glob.glob("cases/*.toml"))
    out += sorted(glob.glob("cases/lflow/*.toml"))
    out += sorted(glob.glob("cases/lflow_3d/*.toml"))
    return out


def first_dt(case):
    r = subprocess.run([BIN, "check", case], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"rheosph check {case} failed: {r.stderr}")
    m = re.search(r"first time step: ([0-9.eE+-]+) s", r.stdout)
    return float(m.group(1))


def sha(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def run(case, end_time, threads, tmp):
    out = os.path.join(tmp, f"{os.path.basename(case)}.{threads}")
    cmd = [BIN, "run", case, "--out", out, "--quiet", "--threads", str(threads),
           "--end-time", repr(end_time)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    res = {"rc": r.returncode}
    ts = os.path.join(out, "timeseries.csv")
    if os.path.exists(ts):
        res["timeseries.csv"] = sha(ts)
    vtus = sorted(f for f in glob.glob(os.path.join(out, "**", "*.vtu"), recursive=True)
                  if "wall" not in os.path.basename(f))
    if vtus:
        res["last_vtu"] = os.path.relpath(vtus[-1], out)
        res["last_vtu_sha256"] = sha(vtus[-1])
    return res


def main():
    if len(sys.argv) != 3 or sys.argv[1] not in ("record", "compare"):
        sys.exit(__doc__)
    mode, path = sys.argv[1], sys.argv[2]
    old = {}
    if mode == "compare":
        with open(path) as f:
            old = json.load(f)
    new = {}
    with tempfile.TemporaryDirectory() as tmp:
        for case in cases():
            end = old[case]["end_time_s"] if case in old else STEPS * first_dt(case)
            entry = {"end_time_s": end}
            for threads in (1, 2):
                entry[f"threads{threads}"] = run(case, end, threads, tmp)
            new[case] = entry
            same = mode == "record" or old.get(case) == entry
            print(f"{'ok  ' if same else 'DIFF'} {case} (end {end:.3e} s)", flush=True)
    if mode == "record":
        with open(path, "w") as f:
            json.dump(new, f, indent=1, sort_keys=True)
        print(f"recorded {len(new)} cases in {path}")
        return 0
    diffs = [c for c in sorted(set(old) | set(new)) if old.get(c) != new.get(c)]
    for c in diffs:
        print(f"difference: {c}\n  was {old.get(c)}\n  now {new.get(c)}")
    print(f"{len(new)} cases, {len(diffs)} differences")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
