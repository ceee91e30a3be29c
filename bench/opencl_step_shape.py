"""What one step asks of an OpenCL device, scheme by scheme, on the dense Sec. 5.5 scene (60 x 30 x 20, 1050 trimers,
the paper's water settings), beside OpenMM's LangevinIntegrator; counted by the clcount shim (../shared/tools/clcount):

    gcc -O2 -shared -fPIC -o build/libclcount.so ../shared/tools/clcount/clcount.c -ldl
    CLCOUNT_PROFILE=1 LD_PRELOAD=build/libclcount.so PYTHONPATH=build/python:../shared/tools/clcount \\
        /usr/bin/python3 bench/opencl_step_shape.py --output bench/results

Per step: kernel launches (OpenMM's force kernels included), host synchronisations (blocking reads and writes,
finishes, waits), bytes between host and device, the exchange's CG iterations; with CLCOUNT_PROFILE=1 also the
launches by kernel name and each kernel's share of the device time (the shim then drains the queue around every
launch through calls it does not count, so the counts are unchanged and only the shares mean anything). Counts do
not depend on the host's speed; PoCL (OpenCL on the CPU) serves as well as a GPU for them.
"""
import argparse
import os
import sys

import clcount
from dense_scene import trimer_system
import openmm as mm
import openmmselm

SCHEMES = [
    ("default (crank-nicolson, midpoint, peskin4, spectral)", {}),
    ("backward-euler exchange", {"exchange": "backward-euler"}),
    ("explicit exchange", {"exchange": "explicit"}),
    ("euler-maruyama fluid", {"fluid": "euler-maruyama"}),
    ("stochastic-stress forcing", {"forcing": "stochastic-stress"}),
    ("peskin6 kernel", {"kernel": "peskin6"}),
    ("steady-stokes", {"fluid": "steady-stokes"}),
]


def selm(settings, dt):
    integrator = openmmselm.SELMChannelIntegrator(stepSize=dt, temperature=298.15, gridSize=(60, 30, 20), gridSpacing=1.0,
                                                  fluidDensity=602.2, fluidViscosity=602.2, drag=56760.0)
    if "fluid" in settings:
        integrator.setFluidScheme(settings["fluid"])
    if "exchange" in settings:
        integrator.setExchangeScheme(settings["exchange"])
    if "kernel" in settings:
        integrator.setKernel(settings["kernel"])
    if "forcing" in settings:
        integrator.setThermalForcing(settings["forcing"])
    return integrator


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--precision", default="double")
    parser.add_argument("--steps", type=int, default=5)
    parser.add_argument("--output", help="folder for opencl_step_shape.md")
    args = parser.parse_args()
    system, positions = trimer_system(1050)
    rows, kernels = [], {}
    runs = [("OpenMM LangevinIntegrator", None, 0.1)] + [(name, s, 0.1) for name, s in SCHEMES]
    for name, settings, dt in runs:
        # The explicit schemes' limits: the explicit exchange needs drag dt lambda_max(W) < 2, the Euler-Maruyama
        # fluid nu dt/h^2 <= 1/6; their rows run at a step both allow.
        if settings is not None and (settings.get("exchange") == "explicit" or settings.get("fluid") == "euler-maruyama"):
            dt = 0.01
        integrator = mm.LangevinIntegrator(298.15, 1.0, dt) if settings is None else selm(settings, dt)
        context = mm.Context(system, integrator, mm.Platform.getPlatformByName("OpenCL"), {"Precision": args.precision})
        context.setPositions(positions)
        context.setVelocitiesToTemperature(298.15, 1)
        integrator.step(3)
        c = clcount.perStep(integrator, args.steps)
        iterations = integrator.getLastExchangeIterations() if settings is not None else None
        rows.append((name, dt, c["launch"], c["sync"], c["bytesRead"] + c["bytesWrite"], iterations))
        kernels[name] = c["kernels"]
        print(f"{name}: dt {dt} ps, {c['launch']:.1f} launches, {c['sync']:.1f} synchronisations, "
              f"{c['bytesRead'] + c['bytesWrite']:.0f} bytes per step" + (f", CG iterations {iterations}" if iterations is not None else ""),
              flush=True)
        del context
    lines = [f"# Step shape on OpenCL ({args.precision}), dense Sec. 5.5 scene", "",
             "`" + " ".join(["CLCOUNT_PROFILE=1 LD_PRELOAD=build/libclcount.so PYTHONPATH=build/python:../shared/tools/clcount",
                             "/usr/bin/python3 bench/opencl_step_shape.py"] + ([f"--precision {args.precision}"] if args.precision != "double" else [])
                            + ["--output bench/results"]) + "`", "",
             f"Per step, averaged over {args.steps} steps after 3; launches include OpenMM's force kernels.", "",
             "| integrator, scheme | dt (ps) | kernel launches | host synchronisations | bytes host<->device | CG iterations |",
             "|---|---|---|---|---|---|"]
    for name, dt, launches, syncs, nbytes, iterations in rows:
        lines.append(f"| {name} | {dt} | {launches:.1f} | {syncs:.1f} | {nbytes:.0f} | {'' if iterations is None else iterations} |")
    default = kernels[SCHEMES[0][0]]
    if default:
        total = sum(s for _, s in default.values()) or 1.0
        lines += ["", "Launches per step by kernel, default schemes, and each kernel's share of the device time on this device:", "",
                  "| kernel | launches per step | share of device time |", "|---|---|---|"]
        for k, (n, s) in sorted(default.items(), key=lambda kv: (-kv[1][0], kv[0])):
            if n > 0:
                lines.append(f"| `{k}` | {n:.1f} | {100 * s / total:.1f}% |")
    text = "\n".join(lines) + "\n"
    if args.output:
        os.makedirs(args.output, exist_ok=True)
        with open(os.path.join(args.output, "opencl_step_shape.md"), "w") as f:
            f.write(text)
    print(text)


if __name__ == "__main__":
    sys.exit(main())
