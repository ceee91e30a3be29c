#!/usr/bin/env bash
# The GPU check of openmm-selm, from its own folder (made by bench/gpu_bundle.sh; docs/gpu_bundle.md):
#
#     ./run.sh [--quick] [--icd LIBRARY] [--budget SECONDS] [--output DIR] [--cache DIR]
#     ./run.sh --devices [--icd LIBRARY]     only find the OpenCL driver and list what it offers
#     ./run.sh --ldd                         only check that every library of the folder finds its dependencies
#
# Finds NVIDIA's OpenCL driver (libnvidia-opencl.so.1) and names it in an ICD file of the folder's own (or says that
# there is none and everywhere it looked, and exits 3), then runs, within the budget (default 480 s; 45 s with
# --quick), each part getting its share of what is left, set-up included, and timing steps for at most 15 s (1 s
# with --quick); a part that cannot start in time is listed as not run:
#   1. the OpenCL tests' essentials: Reference against OpenCL in double, the default schemes and steady-stokes, at
#      0 K and with noise, 100 steps of the tests' trap scene, every quantity to 1e-9 relative;
#   2. SELM on OpenCL in each Precision against OpenMM's OpenCL LangevinIntegrator in the same Precision and the
#      SELM CPU kernel on every core (and on two), on the dense Sec. 5.5 scene (60 x 30 x 20, 3150 beads) and the
#      256 x 256 x 64 channel with 100 002 beads (--quick: a 16 x 16 x 8 scene with 60 beads and a 32 x 32 x 16 one
#      with 600): ms per step, steps per second, the ratios, kernel launches and host synchronisations per step;
# and prints one table (also written to the output folder, default results/ here, with each part's log).
#
#   --icd LIBRARY  the OpenCL driver to use instead of NVIDIA's (e.g. PoCL's libpocl.so.2)
#   --cache DIR    where OpenCL drivers keep compiled programs (default cache/ here)
# Exit status: 0 all ran and the essentials passed; 1 an essential or a part failed; 2 bad options; 3 no OpenCL
# driver or device.
set -u
root="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
quick=0
icd=""
budget=""
output="$root/results"
cache="$root/cache"
mode=run
while [ $# -gt 0 ]; do
    case "$1" in
        --quick) quick=1; shift ;;
        --icd) [ $# -ge 2 ] || { echo "run.sh: --icd needs a library" >&2; exit 2; }; icd="$2"; shift 2 ;;
        --budget) [ $# -ge 2 ] || { echo "run.sh: --budget needs a number of seconds" >&2; exit 2; }; budget="$2"; shift 2 ;;
        --output) [ $# -ge 2 ] || { echo "run.sh: --output needs a folder" >&2; exit 2; }; output="$2"; shift 2 ;;
        --cache) [ $# -ge 2 ] || { echo "run.sh: --cache needs a folder" >&2; exit 2; }; cache="$2"; shift 2 ;;
        --devices) mode=devices; shift ;;
        --ldd) mode=ldd; shift ;;
        -h|--help) sed -n '2,/^set -u/p' "$0" | sed '$d'; exit 0 ;;
        *) echo "run.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    esac
done
[ -n "$budget" ] || budget=$([ "$quick" = 1 ] && echo 45 || echo 480)
timed=$([ "$quick" = 1 ] && echo 1 || echo 15)  # the most seconds a part times steps for, after its set-up
case "$budget" in ''|*[!0-9]*) echo "run.sh: --budget must be a whole number of seconds, not '$budget'" >&2; exit 2 ;; esac
start=$(date +%s)
export PATH="${PATH:-/usr/bin:/bin}"  # env -i gives none; PoCL runs the linker ld

# The folder's own libraries come first; the plugins load from the folder's own plugin folders.
ownLibraries="$root/lib:$root/lib/plugins/openmm:$root/lib/plugins/selm"
export OPENMM_PLUGIN_DIR="$root/lib/plugins/openmm"
inherited="${LD_LIBRARY_PATH:-}"
export LD_LIBRARY_PATH="$ownLibraries${inherited:+:$inherited}"

# Every ELF file of the folder: each dependency resolves inside the folder, or is the C and C++ runtime.
checkLdd() {
    local bad=0 files=0 file line name path
    while IFS= read -r file; do
        head -c 4 "$file" | grep -q 'ELF' || continue
        files=$((files + 1))
        while IFS= read -r line; do
            case "$line" in
                *"not found"*) echo "ldd: $file: $line" >&2; bad=1; continue ;;
                *"=>"*) name="${line%% =>*}"; name="${name//[[:space:]]/}"; path="${line#*=> }"; path="${path%% (*}" ;;
                *) continue ;;
            esac
            case "$name" in
                libc.so.*|libm.so.*|libstdc++.so.*|libgcc_s.so.*|ld-linux*|libpthread.so.*|libdl.so.*|librt.so.*|linux-vdso.so.*) continue ;;
            esac
            case "$(realpath -m "$path")" in
                "$root"/*) ;;
                *) echo "ldd: $file needs $name from $path, outside the folder" >&2; bad=1 ;;
            esac
        done < <(ldd "$file" 2>&1)
    done < <(find "$root/bin" "$root/lib" -type f)
    if [ "$bad" = 0 ]; then
        echo "ldd: $files files; every dependency resolves inside $root apart from the C and C++ runtime"
    fi
    return $bad
}
if [ "$mode" = ldd ]; then
    checkLdd
    exit $?
fi

# The OpenCL driver, through an ICD file of the folder's own (ocl-icd reads the folder OCL_ICD_VENDORS names).
if [ -n "$icd" ]; then
    if [ ! -r "$icd" ]; then
        echo "run.sh: --icd $icd: no such readable file" >&2
        exit 3
    fi
    driver="$(realpath "$icd")"
else
    places=(/usr/local/nvidia/lib64 /usr/local/nvidia/lib /usr/lib/x86_64-linux-gnu /usr/lib64 /usr/lib)
    IFS=: read -r -a fromPath <<< "$inherited"
    places+=("${fromPath[@]}")
    driver=""
    for place in "${places[@]}"; do
        [ -n "$place" ] || continue
        # The soname's link, else the versioned file itself (a driver installed without its links).
        for candidate in "$place/libnvidia-opencl.so.1" "$place"/libnvidia-opencl.so.[0-9]*.*; do
            if [ -e "$candidate" ]; then
                driver="$(realpath "$candidate")"
                break 2
            fi
        done
    done
    if [ -z "$driver" ]; then
        echo "run.sh: no NVIDIA OpenCL driver: libnvidia-opencl.so.1 (or libnvidia-opencl.so.N.M) is in none of" >&2
        for place in "${places[@]}"; do [ -n "$place" ] && echo "    $place" >&2; done
        echo "(LD_LIBRARY_PATH was '${inherited}'); name another OpenCL driver with --icd LIBRARY" >&2
        exit 3
    fi
fi
# The driver's own folder joins the library path (NVIDIA's OpenCL library opens libcuda.so.1 by name).
driverFolder="$(dirname "$driver")"
export LD_LIBRARY_PATH="$ownLibraries:$driverFolder${inherited:+:$inherited}"
icdFolder="$root/icd"
if ! mkdir -p "$icdFolder" 2>/dev/null || ! [ -w "$icdFolder" ]; then
    icdFolder="$(mktemp -d "${TMPDIR:-/tmp}/selm-icd.XXXXXX")"
fi
echo "$driver" > "$icdFolder/selm.icd"
export OCL_ICD_VENDORS="$icdFolder"
unset OPENCL_VENDOR_PATH OCL_ICD_FILENAMES
mkdir -p "$cache" 2>/dev/null || cache="$(mktemp -d "${TMPDIR:-/tmp}/selm-cache.XXXXXX")"
export POCL_CACHE_DIR="$cache/pocl" CUDA_CACHE_PATH="${CUDA_CACHE_PATH:-$cache/nvidia}"
bench="$root/bin/selm-gpu-bench"

devices="$("$bench" devices "$driver" 2>&1)"
deviceStatus=$?
if [ "$mode" = devices ] || [ $deviceStatus != 0 ]; then
    echo "ICD file $icdFolder/selm.icd names $driver"
    echo "$devices"
    [ $deviceStatus = 0 ] || echo "run.sh: no usable OpenCL device through $driver" >&2
    [ $deviceStatus = 0 ] && exit 0 || exit 3
fi

mkdir -p "$output" || { echo "run.sh: cannot make the output folder $output" >&2; exit 2; }
output="$(cd "$output" && pwd)"
rows="$output/rows.tsv"
: > "$rows"
left() { echo $(( budget - ($(date +%s) - start) )); }
row() { printf 'kind=%s\tpart=%s\tconfig=%s\tresult=%s\n' "$1" "$2" "$3" "$4" >> "$rows"; }
sceneName() { sed -n 's/^name=//p' "$root/scenes/$1/scene.txt"; }
reserve=3  # seconds kept for the table
status=0

# 1. The essentials (the first part: its verdict matters more than any timing).
if [ "$(left)" -gt $((reserve + 5)) ]; then
    timeout "$(( $(left) - reserve ))" "$bench" essentials "$root/scenes/essentials" --rows "$rows" > "$output/essentials.log" 2>&1
    rc=$?
    if [ $rc = 124 ]; then
        row skipped "$(sceneName essentials)" "Reference against OpenCL" "out of time after $(( $(date +%s) - start )) s (budget $budget s)"
    elif [ $rc != 0 ]; then
        status=1
        grep -q 'kind=check' "$rows" || row failed "$(sceneName essentials)" "Reference against OpenCL" "$(tail -1 "$output/essentials.log")"
    fi
else
    row skipped "$(sceneName essentials)" "Reference against OpenCL" "out of time"
fi

# 2. The timings, a process for each (a crash in one leaves the others), each with its share of what is left. In
# order of what a cut-short run should still show: each Precision on both scenes (OpenMM's Langevin before SELM),
# double first; the CPU kernel last (its set-up, FFTW's patient planning, takes a minute on the big channel).
cores="$(nproc 2>/dev/null || getconf _NPROCESSORS_ONLN)"
if [ "$quick" = 1 ]; then
    scenes=(small small-lattice)
    least=2  # seconds a part needs to start
else
    scenes=(dense channel-256)
    least=10
fi
parts=()
for precision in double mixed single; do
    for scene in "${scenes[@]}"; do
        parts+=("$scene|Langevin OpenCL $precision" "$scene|SELM OpenCL $precision")
    done
done
for scene in "${scenes[@]}"; do
    parts+=("$scene|SELM CPU $cores threads")
    # On two threads as well (not on the big channel: seconds a step there).
    [ "$cores" = 2 ] || [ "$scene" = channel-256 ] || parts+=("$scene|SELM CPU 2 threads")
done
remaining=${#parts[@]}
for part in "${parts[@]}"; do
    scene="${part%%|*}"
    config="${part#*|}"
    available=$(( $(left) - reserve ))
    share=$(( available / remaining ))
    remaining=$((remaining - 1))
    if [ "$available" -lt "$least" ]; then
        row skipped "$(sceneName "$scene")" "$config" "out of time ($available s of the $budget s budget left)"
        continue
    fi
    [ "$share" -ge "$least" ] || share=$least
    log="$output/$scene-$(echo "$config" | tr -c 'A-Za-z0-9\n' '-').log"
    timeout "$available" "$bench" time "$root/scenes/$scene" "$config" --seconds "$share" --timed "$timed" --rows "$rows" > "$log" 2>&1
    rc=$?
    if [ $rc = 124 ]; then
        row skipped "$(sceneName "$scene")" "$config" "out of time: ran past the $available s left"
    elif [ $rc != 0 ]; then
        status=1
        row failed "$(sceneName "$scene")" "$config" "$(grep -v '^WARNING' "$log" | tail -1) (log: $log)"
    fi
done

{
    echo "openmm-selm GPU check$([ "$quick" = 1 ] && echo " (--quick)"): OpenCL driver $driver"
    echo "$devices" | sed 's/^/    /'
    echo
    "$bench" table "$rows"
    echo
    echo "Total $(( $(date +%s) - start )) s of a $budget s budget; $cores cores. Logs and rows.tsv in $output."
} | tee "$output/table.md"
exit $status
