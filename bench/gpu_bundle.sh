#!/usr/bin/env bash
# Builds the GPU check as one self-contained folder (at most 64 MiB) for a machine with an NVIDIA GPU and none of
# this one's packages (docs/gpu_bundle.md):
#
#     bench/gpu_bundle.sh [--build-dir BUILD] DIR
#
# DIR receives: bin/selm-gpu-bench (bench/GpuBench.cpp) and lib/ with what it loads: libOpenMMSELM.so, the counter
# libselmclcount.so (bench/CLCount.cpp), OpenMM's libOpenMM.so.7.7, FFTW, ocl-icd's libOpenCL.so.1 and whatever else
# ldd shows them needing beyond the C and C++ runtime; lib/plugins/openmm (OpenMM's OpenCL and CPU platforms) and
# lib/plugins/selm (the Reference, CPU and OpenCL kernel plugins); scenes/ (OpenMM XML written by
# bench/gpu_bundle_scenes.py); run.sh (bench/gpu_bundle_run.sh) and MANIFEST.txt (every file, its size and the Debian
# package it came from). BUILD (default build/ beside the sources) must be built with the OpenCL plugin
# (cmake --build BUILD). An existing DIR is replaced only if it is empty or a bundle.
set -eu
here="$(cd "$(dirname "$0")/.." && pwd)"
build="$here/build"
dir=""
while [ $# -gt 0 ]; do
    case "$1" in
        --build-dir) [ $# -ge 2 ] || { echo "gpu_bundle.sh: --build-dir needs a folder" >&2; exit 2; }; build="$2"; shift 2 ;;
        -h|--help) sed -n '2,/^set -eu/p' "$0" | sed '$d'; exit 0 ;;
        -*) echo "gpu_bundle.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
        *) [ -z "$dir" ] || { echo "gpu_bundle.sh: one folder only ('$dir', then '$1')" >&2; exit 2; }; dir="$1"; shift ;;
    esac
done
[ -n "$dir" ] || { echo "usage: bench/gpu_bundle.sh [--build-dir BUILD] DIR" >&2; exit 2; }
build="$(cd "$build" 2>/dev/null && pwd)" || { echo "gpu_bundle.sh: no build folder '$build'" >&2; exit 2; }
limit=$((64 * 1024 * 1024))
runtime='^(libc|libm|libstdc\+\+|libgcc_s|libpthread|libdl|librt)\.so|^ld-linux|^linux-vdso'

package="$build/python/openmmselm"
openmmPlugins="$(sed -n 's/^OPENMM_OPENCL_LIBRARY:FILEPATH=//p' "$build/CMakeCache.txt" 2>/dev/null)"
needed=("$build/bench/selm-gpu-bench" "$build/bench/libselmclcount.so" "$package/libOpenMMSELM.so" "$package/plugins/libOpenMMSELMReference.so"
        "$package/plugins/libOpenMMSELMCPU.so" "$package/plugins/libOpenMMSELMOpenCL.so")
for file in "${needed[@]}"; do
    if [ ! -f "$file" ]; then
        echo "gpu_bundle.sh: $build has no $file: configure with the OpenCL plugin (SELM_BUILD_OPENCL=ON or AUTO with its" \
             "packages, docs/opencl.md) and the benchmarks (SELM_BUILD_BENCHMARKS=ON, the default), then cmake --build $build" >&2
        exit 1
    fi
done
openmmPlugins="$(dirname "$openmmPlugins")"
for plugin in libOpenMMOpenCL.so libOpenMMCPU.so; do
    [ -f "$openmmPlugins/$plugin" ] || { echo "gpu_bundle.sh: no $plugin in OpenMM's plugin folder '$openmmPlugins' (libopenmm-plugins)" >&2; exit 1; }
done

if [ -e "$dir" ]; then
    if [ -n "$(ls -A "$dir")" ] && ! { [ -f "$dir/run.sh" ] && [ -f "$dir/bin/selm-gpu-bench" ]; }; then
        echo "gpu_bundle.sh: $dir exists and is neither empty nor a bundle: not replacing it" >&2
        exit 1
    fi
    rm -rf "$dir"
fi
mkdir -p "$dir/bin" "$dir/lib/plugins/openmm" "$dir/lib/plugins/selm"
dir="$(cd "$dir" && pwd)"

cp "$build/bench/selm-gpu-bench" "$dir/bin/"
cp "$build/bench/libselmclcount.so" "$package/libOpenMMSELM.so" "$dir/lib/"
cp "$package"/plugins/libOpenMMSELM{Reference,CPU,OpenCL}.so "$dir/lib/plugins/selm/"
cp "$openmmPlugins/libOpenMMOpenCL.so" "$openmmPlugins/libOpenMMCPU.so" "$dir/lib/plugins/openmm/"
declare -A copiedFrom=([lib/plugins/openmm/libOpenMMOpenCL.so]="$(realpath "$openmmPlugins/libOpenMMOpenCL.so")"
                       [lib/plugins/openmm/libOpenMMCPU.so]="$(realpath "$openmmPlugins/libOpenMMCPU.so")")

# What they need beyond the runtime, found where this machine's loader finds it (the folder's own copies first), until
# nothing new appears.
libraryPath="$dir/lib:$dir/lib/plugins/openmm:$dir/lib/plugins/selm"
while :; do
    added=0
    while IFS= read -r file; do
        while read -r name arrow path rest; do
            [ "$arrow" = "=>" ] || continue
            if [ "$path" = "not" ]; then
                echo "gpu_bundle.sh: $file needs $name, which this machine does not have" >&2
                exit 1
            fi
            echo "$name" | grep -Eq "$runtime" && continue
            case "$(realpath "$path")" in "$dir"/*) continue ;; esac
            cp -L "$path" "$dir/lib/$name"
            copiedFrom["lib/$name"]="$(realpath "$path")"
            added=1
        done < <(LD_LIBRARY_PATH="$libraryPath" ldd "$file")
    done < <(find "$dir/bin" "$dir/lib" -type f)
    [ $added = 1 ] || break
done

echo "gpu_bundle.sh: writing the scenes"
# The Python the build was configured with (the one that imports Debian's openmm).
python="$(sed -n 's/^Python3_EXECUTABLE:[A-Z]*=//p' "$build/CMakeCache.txt")"
PYTHONPATH="$build/python" "${python:-/usr/bin/python3}" "$here/bench/gpu_bundle_scenes.py" "$dir/scenes" > /dev/null
cp "$here/bench/gpu_bundle_run.sh" "$dir/run.sh"
chmod +x "$dir/run.sh"

# Where each file came from: the Debian package (dpkg knows a file by the path its package installed, /lib or /usr/lib,
# merged on Debian 12), this build, or the scripts.
declare -A package version
paths=()
for file in "${!copiedFrom[@]}"; do
    paths+=("${copiedFrom[$file]}" "${copiedFrom[$file]/#\/usr\/lib\//\/lib\/}")
done
while IFS= read -r line; do
    package["${line#*: }"]="${line%%:*}"
done < <(dpkg -S "${paths[@]}" 2>/dev/null)
mapfile -t owners < <(printf '%s\n' "${package[@]}" | sort -u)
if [ ${#package[@]} -gt 0 ]; then
    while read -r name ver; do
        version[$name]="$ver"
    done < <(dpkg-query -W -f='${Package} ${Version}\n' "${owners[@]}" 2>/dev/null)
fi
{
    echo "openmm-selm GPU bundle, built $(date -u +%Y-%m-%dT%H:%MZ) from $(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo 'a source tree')"
    (cd "$dir" && find . -type f ! -name MANIFEST.txt | sort) | while IFS= read -r file; do
        file="${file#./}"
        origin="this build"
        if [ -n "${copiedFrom[$file]:-}" ]; then
            source="${copiedFrom[$file]}"
            owner="${package[$source]:-${package[${source/#\/usr\/lib\//\/lib\/}]:-}}"
            origin="${owner:+Debian package $owner ${version[$owner]:-}: }$source"
        fi
        case "$file" in scenes/*) origin="bench/gpu_bundle_scenes.py" ;; run.sh) origin="bench/gpu_bundle_run.sh" ;; esac
        printf '%10d  %s  (%s)\n' "$(stat -c %s "$dir/$file")" "$file" "$origin"
    done
} > "$dir/MANIFEST.txt"

size=$(du -sb "$dir" | cut -f1)
if [ "$size" -gt "$limit" ]; then
    echo "gpu_bundle.sh: $dir is $size bytes, more than the 64 MiB ($limit bytes) a GPU machine takes" >&2
    exit 1
fi
env -i "$dir/run.sh" --ldd
echo "gpu_bundle.sh: $dir: $size bytes ($(( (size + 1048575) / 1048576 )) MiB of at most 64); run $dir/run.sh [--quick]"
