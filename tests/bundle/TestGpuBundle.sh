#!/usr/bin/env bash
# TestGpuBundle.sh SOURCE BUILD WORK: bench/gpu_bundle.sh WORK/gpu-bundle from BUILD, then, with nothing on the
# environment, its ldd check and run.sh --quick on PoCL; fails on a bundle over 64 MiB, a dependency outside it, an
# essential that did not pass, a part without its row or a failed one, a run past its budget, or counts that cannot
# be (no launch on OpenCL, a launch on the CPU kernel). Exit 77 (skipped) without PoCL or the OpenCL plugin.
set -u
source="$1"
build="$2"
work="$3"
pocl=/usr/lib/x86_64-linux-gnu/libpocl.so.2
skip() { echo "SKIPPED: $1"; exit 77; }
fail() { echo "FAILED: $1"; exit 1; }
[ -r "$pocl" ] || skip "no PoCL ($pocl: apt-get install pocl-opencl-icd): the bundle is tested on PoCL"
[ -f "$build/python/openmmselm/plugins/libOpenMMSELMOpenCL.so" ] || skip "this build has no OpenCL plugin (SELM_BUILD_OPENCL, docs/opencl.md)"
[ -f "$build/bench/selm-gpu-bench" ] || skip "this build has no bundle driver bench/selm-gpu-bench (SELM_BUILD_BENCHMARKS=OFF)"

bundle="$work/gpu-bundle"
"$source/bench/gpu_bundle.sh" --build-dir "$build" "$bundle" || fail "bench/gpu_bundle.sh failed"
size=$(du -sb "$bundle" | cut -f1)
[ "$size" -le $((64 * 1024 * 1024)) ] || fail "the bundle is $size bytes, over 64 MiB"
env -i "$bundle/run.sh" --ldd || fail "a library of the bundle needs one from outside it"
for file in bin/selm-gpu-bench lib/libOpenMM.so.7.7 lib/libOpenCL.so.1 lib/libfftw3.so.3 lib/libfftw3_threads.so.3 lib/libOpenMMSELM.so \
            lib/plugins/openmm/libOpenMMOpenCL.so lib/plugins/openmm/libOpenMMCPU.so lib/plugins/selm/libOpenMMSELMReference.so \
            lib/plugins/selm/libOpenMMSELMCPU.so lib/plugins/selm/libOpenMMSELMOpenCL.so scenes/dense/system.xml.gz scenes/channel-256/state.xml.gz; do
    [ -f "$bundle/$file" ] || fail "the bundle has no $file"
done

# The OpenCL driver a bundle cannot find is named, with where it looked (no NVIDIA driver here).
if [ ! -e /usr/local/nvidia/lib64/libnvidia-opencl.so.1 ] && [ ! -e /usr/lib/x86_64-linux-gnu/libnvidia-opencl.so.1 ]; then
    missing="$(env -i "$bundle/run.sh" --devices 2>&1)"
    [ $? = 3 ] || fail "run.sh without an NVIDIA driver did not exit 3"
    echo "$missing" | grep -q '/usr/local/nvidia/lib64' || fail "run.sh without a driver did not say where it looked: $missing"
fi

results="$work/results"
rm -rf "$results"
began=$(date +%s)
# A PoCL cache of its own in the build tree: a second run of this test compiles nothing; 40 s bound the first.
env -i "$bundle/run.sh" --quick --budget 40 --icd "$pocl" --cache "$work/cache" --output "$results" > "$work/quick.txt" 2>&1
rc=$?
elapsed=$(( $(date +%s) - began ))
cat "$work/quick.txt"
[ $rc = 0 ] || fail "run.sh --quick exited $rc"
table="$results/table.md"
[ -f "$table" ] || fail "run.sh wrote no table"
budget=$(sed -n 's/^Total [0-9]* s of a \([0-9]*\) s budget.*/\1/p' "$table")
[ -n "$budget" ] || fail "the table has no total line"
[ "$elapsed" -le $((budget + 5)) ] || fail "run.sh --quick took $elapsed s, past its $budget s budget"

essentials=$(grep -c '^| essentials: .* | passed: Reference against OpenCL double' "$table")
[ "$essentials" = 4 ] || fail "$essentials of the 4 essentials passed"
cores=$(nproc)
for scene in 'small 16x16x8 (20 trimers)' 'channel 32x32x16 (lattice, 600 beads)'; do
    for config in "Langevin OpenCL double" "SELM OpenCL double" "Langevin OpenCL mixed" "SELM OpenCL mixed" "Langevin OpenCL single" \
                  "SELM OpenCL single" "SELM CPU $cores threads"; do
        grep -qF "| $scene | $config |" "$table" || fail "the table has no row for $scene, $config"
    done
done
grep -q 'FAILED' "$table" && fail "a part failed"
# The first parts always have the time (PoCL compiles the programs of a cold cache in about 10 s a Precision): timed,
# with the device's work counted, and the CPU kernel's none.
row() { grep -F "| small 16x16x8 (20 trimers) | $1 |" "$table"; }
field() { row "$1" | awk -F' [|] ' -v n="$2" '{print $n}'; }
for config in "Langevin OpenCL double" "SELM OpenCL double"; do
    launches=$(field "$config" 7)
    syncs=$(field "$config" 8)
    awk -v l="$launches" -v s="$syncs" 'BEGIN { exit !(l >= 1 && s >= 1) }' || fail "$config: $launches launches and $syncs synchronisations a step"
done
row "SELM OpenCL double" | grep -q '[0-9.]*x ([0-9.]* ms)' || fail "SELM OpenCL double has no ratio to Langevin"
if row "SELM CPU $cores threads" | grep -q 'ms/step\|steps in'; then
    [ -z "$(field "SELM CPU $cores threads" 7)" ] || fail "the CPU kernel counted OpenCL launches"
fi
# The check of the check: OpenCL with another seed than Reference's must fail the runs with noise, and only those.
wrong="$(env -i LD_LIBRARY_PATH="$bundle/lib:$bundle/lib/plugins/openmm:$bundle/lib/plugins/selm" OCL_ICD_VENDORS="$bundle/icd" \
         POCL_CACHE_DIR="$work/cache/pocl" PATH=/usr/bin:/bin "$bundle/bin/selm-gpu-bench" essentials "$bundle/scenes/essentials" \
         --rows "$work/wrong-seed.tsv" --steps 20 --opencl-seed 13 2>&1)"
[ $? = 1 ] || fail "the essentials with another seed on OpenCL did not exit 1: $wrong"
[ "$(echo "$wrong" | grep -c 'K, seed 12 (on OpenCL seed 13): FAILED: .*largest relative difference')" = 2 ] || fail "another seed did not fail both runs with noise: $wrong"
[ "$(echo "$wrong" | grep -c '0 K: passed')" = 2 ] || fail "another seed changed the runs at 0 K: $wrong"

echo "gpu_bundle: $size bytes, ldd clean, run.sh --quick in $elapsed s (budget $budget s), the essentials passed"
