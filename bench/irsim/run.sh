#!/usr/bin/env bash
# Side-by-side speed of vrcsim and ir-sim on the paper-fig11 scene, measured in one run of this script
# (docs/BENCHMARKS.md, "Comparison with ir-sim").
#
#   bench/irsim/run.sh                      # builds vrcsim (release, sim only) with cargo
#   VRCSIM=target/release/vrcsim bench/irsim/run.sh
#
# Makes bench/irsim/.venv (python3 -m venv) on first use and installs ir-sim from PyPI into it
# (IRSIM_VERSION, default 2.12.0). vrcsim runs `paper-fig11` to its end; ir-sim then steps its
# equivalent scene (fig11.yaml, scene.py) for the same number of steps. Prints both and the ratio.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="$here/.venv"
irsim_version="${IRSIM_VERSION:-2.12.0}"

if [[ ! -x "$venv/bin/python" ]]; then
    python3 -m venv "$venv"
fi
if ! "$venv/bin/python" -c "import irsim, sys; sys.exit(irsim.__version__ != '$irsim_version')" >/dev/null 2>&1; then
    "$venv/bin/pip" install --quiet "ir-sim==$irsim_version"
fi

if [[ -n "${VRCSIM:-}" ]]; then
    vrcsim=("$VRCSIM")
else
    (cd "$root" && cargo build --quiet --release --no-default-features)
    vrcsim=("${CARGO_TARGET_DIR:-$root/target}/release/vrcsim")
fi

# A whole vrcsim run takes milliseconds: take the median speed of several (VRCSIM_REPEATS, default 21).
repeats="${VRCSIM_REPEATS:-21}"
vrc_json="$(for _ in $(seq "$repeats"); do "${vrcsim[@]}" run --scenario paper-fig11 --json; done)"
steps="$("$venv/bin/python" -c 'import json, sys; print(json.loads(sys.stdin.readline())["steps"])' <<<"$vrc_json")"
# ir-sim probes matplotlib's GUI backends at import and says so on stdout: keep the last line, the JSON.
irsim_json="$(MPLBACKEND=Agg "$venv/bin/python" "$here/scene.py" --steps "$steps" | tail -n 1)"

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'), load average $(cut -d' ' -f1-3 /proc/loadavg), $(date -u '+%Y-%m-%d %H:%M UTC')"
"$venv/bin/python" - "$vrc_json" "$irsim_json" <<'PY'
import json, statistics, sys
runs = [json.loads(line) for line in sys.argv[1].splitlines()]
irs = json.loads(sys.argv[2])
vrc = statistics.median(r["steps_per_second"] for r in runs)
print(f"vrcsim paper-fig11: {runs[0]['steps']} steps, median of {len(runs)} runs {vrc:.0f} steps/s "
      f"(range {min(r['steps_per_second'] for r in runs):.0f}-{max(r['steps_per_second'] for r in runs):.0f})")
print(f"ir-sim {irs['ir_sim_version']} fig11.yaml: {irs['steps']} steps in {irs['wall_s']:.3f} s = "
      f"{irs['steps_per_second']:.0f} steps/s")
print(f"ratio vrcsim / ir-sim: {vrc / irs['steps_per_second']:.0f}x")
PY
