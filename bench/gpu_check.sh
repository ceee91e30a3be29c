#!/usr/bin/env bash
# One command for a machine with a GPU (not needed by any build or test): configure and build (Release, OpenCL
# on), run the OpenCL tests (ctest -L opencl) and the OpenCL rows of bench/bench_scenes.py (the SELM kernel on
# OpenCL in double, mixed and single precision against OpenMM's own OpenCL LangevinIntegrator on the same System,
# and against the CPU kernel on every core) on the dense Sec. 5.5 scene and the 256 x 256 x 64 channel with
# 100 002 beads, then print one table. Everything together stays within --budget seconds (default 480): each part
# gets what is left, and a part that cannot start in time is listed as not run.
#
#     bench/gpu_check.sh [--build-dir DIR] [--skip-build] [--quick] [--budget SECONDS] [--output DIR]
#
#   --build-dir DIR  where to configure and build (default build-gpu-check, beside the sources)
#   --skip-build     use DIR as it is (already built with the OpenCL plugin)
#   --quick          a check that the script works (PoCL on a CPU): the 16 x 16 x 8 scene, bench_scenes --quick
#   --output DIR     the benchmark's CSV and Markdown (default DIR/gpu-check)
set -u
here="$(cd "$(dirname "$0")/.." && pwd)"
build="$here/build-gpu-check"
skipBuild=0
quick=0
budget=480
output=""
while [ $# -gt 0 ]; do
    case "$1" in
        --build-dir) build="$(realpath -m "$2")"; shift 2 ;;
        --skip-build) skipBuild=1; shift ;;
        --quick) quick=1; shift ;;
        --budget) budget="$2"; shift 2 ;;
        --output) output="$(realpath -m "$2")"; shift 2 ;;
        -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
        *) echo "gpu_check.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    esac
done
case "$budget" in ''|*[!0-9]*) echo "gpu_check.sh: --budget must be a whole number of seconds, not '$budget'" >&2; exit 2 ;; esac
[ -n "$output" ] || output="$build/gpu-check"
mkdir -p "$output"
python=/usr/bin/python3
cores="$(nproc)"
start=$(date +%s)
left() { echo $(( budget - ($(date +%s) - start) )); }
limit() { local l; l=$(( $(left) - ${1:-0} )); [ "$l" -gt 1 ] && echo "$l" || echo 1; }  # a timeout (0 would mean none)
status="$output/status.txt"
: > "$status"
note() { echo "$1|$2|$3" >> "$status"; }  # part | what | result

# 1. Configure and build.
if [ "$skipBuild" = 1 ]; then
    note build "$build" "skipped (--skip-build)"
else
    began=$(date +%s)
    if timeout "$(limit)" cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release -DSELM_BUILD_OPENCL=ON -DPython3_EXECUTABLE=$python \
            > "$output/configure.log" 2>&1 &&
       timeout "$(limit)" cmake --build "$build" -j"$cores" > "$output/build.log" 2>&1; then
        note build "Release, SELM_BUILD_OPENCL=ON, -j$cores" "ok, $(( $(date +%s) - began )) s"
    else
        note build "Release, SELM_BUILD_OPENCL=ON, -j$cores" "FAILED after $(( $(date +%s) - began )) s: see $output/build.log, configure.log"
        tail -20 "$output/configure.log" "$output/build.log" >&2
    fi
fi

# 2. The OpenCL tests.
clinfo -l > "$output/devices.txt" 2>&1 || true
if [ "$(left)" -gt 30 ] && [ -f "$build/CTestTestfile.cmake" ]; then
    began=$(date +%s)
    (cd "$build" && POCL_CACHE_DIR="$build/pocl-cache" timeout "$(limit 20)" ctest -L opencl -j2 --output-on-failure) > "$output/ctest.log" 2>&1
    rc=$?
    summary="$(grep -E 'tests passed|tests failed' "$output/ctest.log" | tail -1)"
    note "ctest -L opencl" "$(grep -oE 'out of [0-9]+' "$output/ctest.log" | tail -1 | grep -oE '[0-9]+') tests labelled opencl" "${summary:-no summary (exit $rc)}, $(( $(date +%s) - began )) s"
else
    note "ctest -L opencl" "" "not run: no build, or out of time"
fi

# 3. The OpenCL benchmark rows.
if [ "$quick" = 1 ]; then
    scenes=("small 16x16x8 (20 trimers)")
    quickFlag=(--quick)
else
    scenes=("dense (1050 trimers)" "channel 256x256x64 (1e5 beads)")
    quickFlag=()
fi
if [ "$quick" = 1 ]; then  # PoCL compiles each Precision's programs anew: fewer of them
    configs=("OpenCL" "OpenCL single" "Langevin OpenCL single" "CPU $cores threads")
else
    configs=("OpenCL" "OpenCL mixed" "OpenCL single" "Langevin OpenCL" "Langevin OpenCL single" "CPU $cores threads")
fi
for scene in "${scenes[@]}"; do
    if [ "$(left)" -lt 60 ]; then
        note "bench: $scene" "" "not run: out of time"
        continue
    fi
    dir="$output/bench-$(echo "$scene" | tr -c 'A-Za-z0-9' '_')"
    began=$(date +%s)
    if PYTHONPATH="$build/python" POCL_CACHE_DIR="$build/pocl-cache" timeout "$(limit 10)" $python "$here/bench/bench_scenes.py" \
            "${quickFlag[@]}" --output "$dir" --scenes "$scene" --configs "${configs[@]}" > "$dir.log" 2>&1; then
        note "bench: $scene" "$dir/scenes.csv" "ok, $(( $(date +%s) - began )) s"
    else
        note "bench: $scene" "$dir.log" "FAILED or out of time after $(( $(date +%s) - began )) s"
        tail -5 "$dir.log" >&2
    fi
done

# 4. One table.
$python - "$status" "$output" "$(( $(date +%s) - start ))" "$budget" <<'EOF'
import csv, glob, os, re, sys
status, output, elapsed, budget = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
lines = ['| part | configuration | result |', '|---|---|---|']
devices = os.path.join(output, 'devices.txt')
if os.path.exists(devices):
    found = [l.strip() for l in open(devices) if l.strip() and 'not found' not in l]
    lines.append('| OpenCL devices (clinfo -l) | | %s |' % ('; '.join(found) or 'none listed'))
for row in open(status):
    part, what, result = row.rstrip('\n').split('|', 2)
    lines.append('| %s | %s | %s |' % (part, what, result))
def precision(config):
    return config.split()[-1] if config.split()[-1] in ('single', 'mixed') else 'double'
for path in sorted(glob.glob(os.path.join(output, 'bench-*', 'scenes.csv'))):
    rows = list(csv.DictReader(open(path)))
    ok = [r for r in rows if r.get('ms_per_step')]
    cpu = max((r for r in ok if re.fullmatch(r'CPU \d+ threads?', r['config'])), key=lambda r: int(r['config'].split()[1]), default=None)
    for r in rows:
        if not r.get('ms_per_step'):
            lines.append('| %s | %s | error: %s |' % (r['scene'], r['config'], r.get('error', '')))
            continue
        ms = float(r['ms_per_step'])
        text = '%.3g ms/step (median %.3g), %.3g ns/day' % (ms, float(r['ms_per_step_median']), 86400 * float(r['ns_per_wall_second']))
        if not r['config'].startswith('Langevin') and 'OpenCL' in r['config']:
            langevin = [l for l in ok if l['config'].startswith('Langevin OpenCL')]
            same = [l for l in langevin if precision(l['config']) == precision(r['config'])] or langevin
            if same:
                text += '; %.2fx %s (%.3g ms)' % (ms / float(same[0]['ms_per_step']), same[0]['config'], float(same[0]['ms_per_step']))
            if cpu:
                text += '; %.2fx the CPU kernel on %s (%.3g ms)' % (ms / float(cpu['ms_per_step']), cpu['config'].split(' ', 1)[1],
                                                                   float(cpu['ms_per_step']))
        lines.append('| %s (%s beads, %s cells) | %s | %s |' % (r['scene'], r['beads'], r['cells'], r['config'], text))
lines.append('| total | budget %d s | %d s |' % (budget, elapsed))
print('\n'.join(lines))
open(os.path.join(output, 'gpu_check.md'), 'w').write('\n'.join(lines) + '\n')
EOF
