#!/usr/bin/env bash
# Client check: do the outside readers read rheosph's .vtu/.pvd files exactly as written?
#
#     scripts/client_check.sh            # from the repository root (or anywhere)
#
# 1. installs VTK's Python package, meshio, pyvista and numpy with pip into a virtual
#    environment (target/client-check/venv; $RHEOSPH_CLIENT_VENV to choose another, or
#    RHEOSPH_CLIENT_PYTHON=/path/to/python to use an interpreter that already has them);
# 2. builds the program (cargo build --release);
# 3. runs two short real cases (dam_break_2d to 0.005 s, dam_break_3d to 0.002 s) and writes
#    the fixture files of crates/engine/tests/engine/vtk_reader.rs (particle and wall files of several sizes with
#    special values, a no-time series, an 80-entry .pvd), whose test checks them against the
#    values written, bit for bit;
# 4. runs scripts/client_check.py, which reads every file with its own parser (the
#    reference), VTK, pyvista, meshio and, if `pvpython` is on the PATH (Debian:
#    `apt-get install paraview`), ParaView, and compares every array bit for bit, and the
#    .pvd times.
#
# ParaView is optional: without pvpython it is skipped, and the last line of the output says
# so ("ParaView: SKIPPED (pvpython not found)"; $RHEOSPH_PVPYTHON names another pvpython;
# RHEOSPH_PVPYTHON=none skips it). Exit status 0 if every reader read every
# array identically, 1 on any difference, other codes if a step failed.
set -euo pipefail

cd "$(dirname "$0")/.."
work=target/client-check
venv=${RHEOSPH_CLIENT_VENV:-$work/venv}
packages=(vtk meshio pyvista numpy)

if [[ -n ${RHEOSPH_CLIENT_PYTHON:-} ]]; then
    py=$RHEOSPH_CLIENT_PYTHON
else
    if [[ ! -x $venv/bin/python ]]; then
        echo "client_check: creating $venv"
        python3 -m venv "$venv" || rm -rf "$venv"
    fi
    if [[ -x $venv/bin/python ]]; then
        py=$venv/bin/python
        pip_extra=()
    else
        # No venv module (Debian without python3-venv): install for python3 itself.
        echo "client_check: no virtual environment; installing for python3"
        py=python3
        pip_extra=(--user)
    fi
    echo "client_check: pip install ${packages[*]}"
    "$py" -m pip install --quiet --disable-pip-version-check "${pip_extra[@]}" "${packages[@]}" \
        || "$py" -m pip install --quiet --disable-pip-version-check --break-system-packages \
            "${pip_extra[@]}" "${packages[@]}"
fi
"$py" - <<'EOF'
import importlib.metadata as m
print("client_check: " + ", ".join(f"{p} {m.version(p)}" for p in ("vtk", "meshio", "pyvista", "numpy")))
EOF

pv=${RHEOSPH_PVPYTHON:-$(command -v pvpython || true)}
pv_why="pvpython not found"
if [[ $pv == none ]]; then
    pv=
    pv_why="RHEOSPH_PVPYTHON=none"
fi
if [[ -n $pv ]]; then
    echo "client_check: $("$pv" --version 2>/dev/null | tail -n 1) ($pv)"
else
    echo "client_check: pvpython not found: ParaView skipped (Debian: apt-get install paraview)"
fi

cargo build --release --quiet
rm -rf "$work/runs" "$work/fixtures"
mkdir -p "$work/runs"
target/release/rheosph run cases/dam_break_2d.toml --out "$work/runs/dam_break_2d" \
    --end-time 0.005 --quiet
target/release/rheosph run cases/dam_break_3d.toml --out "$work/runs/dam_break_3d" \
    --end-time 0.002 --quiet
RHEOSPH_VTK_FIXTURE_DIR="$PWD/$work/fixtures" \
    cargo test --release --quiet -p rheosph-engine --test engine vtk_reader

status=0
"$py" scripts/client_check.py compare --pvpython "$pv" "$work/runs" "$work/fixtures" || status=$?
# The last line says what was not checked: a pass without ParaView is not a ParaView check.
if [[ -z $pv ]]; then
    echo "ParaView: SKIPPED ($pv_why)"
fi
exit "$status"
