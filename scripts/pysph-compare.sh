#!/usr/bin/env bash
# Runs the PySPH peer baseline (../shared/peers/pysph/bar_conduction.py, the same operator)
# and calor on the seed bar at dx = 0.01 back to back on this machine, and prints
# particle-steps per second for each and the ratio (calor in its default heat form and in
# the on-the-fly form moving particles use). Needs PySPH in $PYSPH_VENV
# (default /tmp/pysph-venv; install: ../shared/peers/pysph/INSTALL.md).
set -euo pipefail
cd "$(dirname "$0")/.."
venv="${PYSPH_VENV:-/tmp/pysph-venv}"
peer="$(cd ..; pwd)/shared/peers/pysph/bar_conduction.py"
work="$(mktemp -d)"
cargo build --release --quiet
export HOME="$work/home"   # PySPH's compiled-equation cache stays in the scratch folder
mkdir -p "$HOME"
# Warm-up run compiles PySPH's extension; the timed run reports solve() time only.
"$venv/bin/python" "$peer" --dx 0.01 --tf 0.001 -q --disable-output -d "$work/warm" --openmp --cache-nnps >/dev/null 2>&1 || true
"$venv/bin/python" "$peer" --dx 0.01 -q --disable-output -d "$work/pysph" --openmp --cache-nnps > "$work/pysph.log" 2>&1
pysph_json="$(find "$work/pysph" -name '*.json*' | head -1)"
pysph_rate="$(python3 - "$work/pysph.log" "$pysph_json" <<'PY'
import json, re, sys
text = open(sys.argv[1]).read()
try:
    text += open(sys.argv[2]).read()
except Exception:
    pass
m = re.findall(r'"particle_steps_per_s(?:ec)?"\s*:\s*([0-9.eE+-]+)', text) or re.findall(r'particle-steps/s[^0-9]*([0-9.eE+-]+)', text)
print(m[-1] if m else "nan")
PY
)"
./target/release/calor run bar-dirichlet --out "$work/calor" --set 'output.images=[]' > "$work/calor.log"
calor_rate="$(python3 -c "import json,sys; print(json.load(open('$work/calor/summary.json'))['particle_steps_per_second'])")"
# The on-the-fly form (what moving particles use; issue 8 asks for at least 2x PySPH).
./target/release/calor run bar-dirichlet --out "$work/calor-fly" --set 'output.images=[]' --set heat.form=on_the_fly > "$work/calor-fly.log"
fly_rate="$(python3 -c "import json,sys; print(json.load(open('$work/calor-fly/summary.json'))['particle_steps_per_second'])")"
python3 - "$pysph_rate" "$calor_rate" "$fly_rate" <<'PY'
import sys
p, c, f = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
print(f"PySPH (OpenMP, cached NNPS): {p:.3e} particle-steps/s")
print(f"calor cpu:                   {c:.3e} particle-steps/s")
print(f"ratio calor/PySPH:           {c / p:.1f}x")
print(f"calor cpu on_the_fly:        {f:.3e} particle-steps/s ({f / p:.1f}x PySPH)")
PY
echo "logs: $work"
