#!/usr/bin/env bash
# Runs the PySPH peer baseline (../shared/peers/pysph/bar_conduction.py, the same operator)
# and calor on the seed bar back to back on this machine, on the same lattice (dx, h = 1.3 dx,
# 0.1 x 0.1 x 1.0) and the same step (dt = 0.1 rho c h^2 / k: PySPH's --dt-fac 0.1, calor's
# time.c_th 0.1), and prints particle-steps per second for each and the ratios: calor in its
# default heat form (precomputed weights) and in the on-the-fly form moving particles use
# (issue 8 asks for at least 2x PySPH, measured in one run).
#
# Usage: scripts/pysph-compare.sh [DX [T_END]]     (default 0.01 and 0.1, the seed bar;
#        scripts/pysph-compare.sh 0.02 0.01 is a quick check of the script itself)
# Needs PySPH in $PYSPH_VENV (default /work/pysph-venv; install:
# ../shared/peers/pysph/INSTALL.md). Run it on a quiet machine: both codes use every core.
set -euo pipefail
cd "$(dirname "$0")/.."
dx="${1:-0.01}"
tf="${2:-0.1}"
venv="${PYSPH_VENV:-/work/pysph-venv}"
peer="$(cd ..; pwd)/shared/peers/pysph/bar_conduction.py"
[ -f "$peer" ] || peer="/work/shared/peers/pysph/bar_conduction.py"
work="$(mktemp -d)"
cargo build --release --quiet
calor="${CARGO_TARGET_DIR:-target}/release/calor"
export HOME="$work/home"   # PySPH's compiled-equation cache stays in the scratch folder
mkdir -p "$HOME"
# Warm-up run compiles PySPH's extension; the timed run reports solve() time only.
"$venv/bin/python" "$peer" --dx "$dx" --tf 0.0005 -q --disable-output -d "$work/warm" --openmp --cache-nnps >/dev/null 2>&1 || true
"$venv/bin/python" "$peer" --dx "$dx" --tf "$tf" -q --disable-output -d "$work/pysph" --openmp --cache-nnps > "$work/pysph.log" 2>&1
result="$(grep '^RESULT ' "$work/pysph.log" | tail -1 | cut -c8-)"
if [ -z "$result" ]; then
  echo "PySPH gave no RESULT line; its log:" >&2
  cat "$work/pysph.log" >&2
  exit 1
fi
echo "$result" > "$work/pysph.json"
run_calor() {
  "$calor" run bar-dirichlet --backend cpu --out "$work/$1" --set 'output.images=[]' \
    --set "blocks.0.dx=$dx" --set "time.end=$tf" "${@:2}" > "$work/$1.log" 2>&1
}
run_calor calor
# The on-the-fly form (what moving particles use).
run_calor calor-fly --set heat.form=on_the_fly
python3 - "$work" <<'PY'
import json, sys
w = sys.argv[1]
p = json.load(open(f"{w}/pysph.json"))
c = json.load(open(f"{w}/calor/summary.json"))
f = json.load(open(f"{w}/calor-fly/summary.json"))
pr = p["particle_steps_per_s"]
print(f"lattice dx {p['dx']}, PySPH N {p['N']} steps {p['steps']} dt {p['dt']:.6e}; "
      f"calor N {c['particles']} steps {c['steps']} dt {c['dt']:.6e}")
if c["particles"] != p["N"] or abs(c["dt"] / p["dt"] - 1) > 1e-12:
    print("WARNING: not the same lattice or step")
print(f"PySPH {p['pysph']} (OpenMP, cached NNPS): {pr:.3e} particle-steps/s  L-inf {p['Linf']:.4e}")
for name, s in [("calor cpu (" + c["heat_form"] + ")", c), ("calor cpu (" + f["heat_form"] + ")", f)]:
    r = s["particle_steps_per_second"]
    print(f"{name:32s} {r:.3e} particle-steps/s  {r / pr:.2f}x PySPH")
fr = f["particle_steps_per_second"] / pr
print(f"on-the-fly form / PySPH: {fr:.2f}x ({'meets' if fr >= 2 else 'short of'} issue 8's 2x)")
PY
echo "logs: $work"
