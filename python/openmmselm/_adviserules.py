"""The settings advisor's rules (openmmselm.advise): each turns a property of the scene into a bound on one error,
with the constant it rests on. The constants are measurements committed in the repository, and
tests/python/test_advise.py checks them against those files:

- bench/results/advisor_rules.csv (bench/advisor_rules.py): the kernels' hydrodynamic radii, how much a blob's
  mobility varies with its place in the cell, how the 3- and 6-point blobs differ from the 4-point one near a
  wall and beside another blob, the thermal forcings' cost by grid size, the exchange tolerance's iterations, and
  the configurational temperature's error against omega_max dt;
- examples/results/convergence_h/convergence_h.csv and convergence_slit.csv: the shell's hydrodynamic thickness
  delta(h), the surface blur of a body of nodes, and how its effect grows near a wall;
- bench/results/speed_accuracy.csv: that the Crank-Nicolson fluid with the midpoint exchange keeps equilibrium
  and the steady drift at every step, that the explicit schemes cost more per ns, and that backward-euler's drift
  is biased (so neither is ever advised).

Errors are relative. Units nm, ps, Da.
"""
import math

import numpy as np

#: The hydrodynamic radius of one blob over h, per kernel (bulk, parallel and perpendicular averaged).
KERNEL_RADIUS = {'peskin3': 0.9069, 'peskin4': 1.2544, 'peskin6': 1.4682}
#: Half the peak-to-peak variation of a blob's bulk self-mobility over its position in a cell, per kernel.
KERNEL_VARIATION = {'peskin3': 0.0198, 'peskin4': 0.0059, 'peskin6': 0.00024}
#: Points per direction of each kernel (its support), which sets its share of a step's coupling cost.
KERNEL_SUPPORT = {'peskin3': 3, 'peskin4': 4, 'peskin6': 6}
#: The reference blob: the plugin's default kernel, the paper's. A blob model of a particle is this kernel's blob
#: of the particle's radius; another kernel of the same radius is a change of model where blobs meet walls or
#: each other, by the measured differences below.
REFERENCE_KERNEL = 'peskin4'
#: l/a (blob centre's distance to a wall over its radius) and, per kernel, the largest relative difference of its
#: wall-normalised self-mobility (parallel or perpendicular) from the 4-point blob's at that l/a.
WALL_DISTANCES = (0.5, 0.75, 1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0)
KERNEL_WALL_DIFFERENCE = {
    'peskin3': (0.430, 0.362, 0.242, 0.152, 0.0736, 0.0124, 0.00727, 0.00827, 0.0144),
    'peskin6': (0.127, 0.103, 0.0756, 0.0297, 0.00895, 0.00194, 0.00450, 0.00617, 0.00374),
}
#: r/a (two blob centres' distance over the radius) and the largest difference of the pair mobility (over the
#: self-mobility, along and across the line of centres) from the 4-point blobs', per kernel, in bulk.
PAIR_DISTANCES = (0.4, 0.6, 0.8, 1.0, 1.5, 2.0, 3.0, 4.0)
KERNEL_PAIR_DIFFERENCE = {
    'peskin3': (0.0018, 0.0022, 0.0019, 0.0015, 0.00079, 0.0038, 0.0015, 0.0100),
    'peskin6': (0.00049, 0.0015, 0.0031, 0.0034, 0.0028, 0.0015, 0.0045, 0.0089),
}
#: A body's hydrodynamic surface lies delta(h) outside its nodes: delta/h = SHELL_BLUR[0] + SHELL_BLUR[1] h/R, R the
#: body's radius (the mobility problem is scale-free, so delta/h depends on h/R alone).
SHELL_BLUR = (0.2713, 1.4344)
#: Near a wall the blur narrows the gap g too: the mobility's error is delta (1/R + SHELL_GAP_FACTOR/g).
SHELL_GAP_FACTOR = 0.931
#: A body's node spacing over h up to which its mobility does not depend on the nodes (the finest grid it allows).
SHELL_NODE_SPACING = 0.42
#: omega_max dt at most this: the largest measured (advisor_rules.csv 'steps', the quick dense rod scene at dt =
#: 0.5 ps), half the stability limit omega dt < 2 of the BAOAB-layout steps.
OMEGA_STEP = 0.97
#: The configurational temperature's error at omega_max dt = OMEGA_STEP: the larger bound (|error| + 2 standard
#: errors) of LangevinMiddleIntegrator's and SELM's (crank-nicolson + midpoint) measured there; these steps' error
#: is O(dt^2) below it (and no larger bound was measured at twice the step, omega dt = 1.94).
STEP_BIAS = 0.0101
#: The longest step advised: the longest measured in bench/results/speed_accuracy.csv.
LONGEST_STEP = 2.0
#: Pilots sample the configurational temperature every PILOT_STRIDE / (omega_max dt) steps (two periods' worth of
#: the fastest mode over 2 pi), after PILOT_EQUILIBRATION steps.
PILOT_STRIDE = 2.0
PILOT_EQUILIBRATION = 100
#: Power iterations for the fastest overdamped relaxation rate lambda_max(M H).
POWER_ITERATIONS = 30
#: A particle moves at most this fraction of h per step (the kernels are located once per step, at the midpoint): the
#: most the free blobs of bench/results/speed_accuracy.csv moved (at dt = 2 ps), with no resolved error in D.
DISPLACEMENT_STEP = 0.075
#: The step resolves the shortest time asked with this many steps; a relaxation counts as short against the time
#: asked when it is this many times shorter.
TIME_RESOLUTION = 10.0
#: The exchange's tolerance is the accuracy over this factor (the impulse's error is at most the tolerance times
#: the step's impulse), within [TOLERANCE_RANGE].
TOLERANCE_FACTOR = 100.0
TOLERANCE_RANGE = (1e-8, 1e-3)
#: The grid cells above which the stochastic-stress thermal forcing is cheaper than the spectral one (None: the
#: spectral one is cheaper at every grid measured, up to GRID_MEASURED cells).
STOCHASTIC_STRESS_CELLS = None
GRID_MEASURED = 128 * 128 * 64
#: Bytes per cell a Context holds (the plugin's own estimate, the one it refuses a grid by).
BYTES_PER_CELL = 360
#: The cost of one coupled particle in cells of the grid, for the 4-point kernel (dense Sec. 5.5 scene:
#: bench/results/scenes.md, the step less the fluid-only step, over the particles, against the fluid-only step over
#: the cells); other kernels scale with their support cubed.
PARTICLE_CELLS = 29.0


def interpolate(table, points, x):
    """A table's value at x, linear in log x between the points, constant beyond the ends."""
    logs = np.log(points)
    return float(np.interp(math.log(max(x, 1e-300)), logs, table))


def blobErrors(kernel, h, radius, wallDistance, pairDistance):
    """The resolution errors of particles modelled as one blob each of the given radius with this kernel at
    spacing h: {'radius': the blob's radius against the particle's, 'variation': its mobility's dependence on its
    place in the cell, 'wall': the change of model against the 4-point blob at the closest wall approach,
    'pair': the same at the closest pair}."""
    blob = KERNEL_RADIUS[kernel] * h
    errors = {'radius': abs(radius / blob - 1), 'variation': KERNEL_VARIATION[kernel], 'wall': 0.0, 'pair': 0.0}
    if kernel != REFERENCE_KERNEL:
        errors['wall'] = interpolate(KERNEL_WALL_DIFFERENCE[kernel], WALL_DISTANCES, wallDistance / radius) if np.isfinite(wallDistance) else 0.0
        errors['pair'] = interpolate(KERNEL_PAIR_DIFFERENCE[kernel], PAIR_DISTANCES, pairDistance / radius) if np.isfinite(pairDistance) else 0.0
    return errors


def shellBlur(h, radius):
    """delta(h) (nm): how far a body's hydrodynamic surface lies outside its nodes at spacing h."""
    return h * (SHELL_BLUR[0] + SHELL_BLUR[1] * h / radius)


def bodyError(h, body):
    """The relative error of a body's mobility at spacing h (peskin4): delta(h) (1/R + SHELL_GAP_FACTOR/g)."""
    return shellBlur(h, body.radius) * (1 / body.radius + SHELL_GAP_FACTOR / max(body.gap, 1e-12))


def finestSpacingForNodes(body):
    """The smallest h at which a body's nodes are dense enough (spacing <= SHELL_NODE_SPACING h)."""
    return body.nodeSpacing / SHELL_NODE_SPACING


def fittingSpacings(box, height, low, high, maxCells=None):
    """The grid spacings h in [low, high] for which Lx, Ly and the channel height H are whole multiples of h
    (within 1e-9 relative), finest last... returned as a list of (h, (Nx, Ny, Nz)) from the coarsest."""
    lx, ly = box[0], box[1]
    found = []
    first = max(1, int(math.floor(lx / high)))
    last = int(math.ceil(lx / low))
    for nx in range(first, last + 1):
        h = lx / nx
        if not low * (1 - 1e-12) <= h <= high * (1 + 1e-12):
            continue
        ny, nz = ly / h, height / h
        if abs(ny - round(ny)) > 1e-9 * ny or abs(nz - round(nz)) > 1e-9 * nz:
            continue
        grid = (nx, int(round(ny)), int(round(nz)))
        if maxCells is not None and grid[0] * grid[1] * grid[2] > maxCells:
            continue
        found.append((h, grid))
    return sorted(found, key=lambda item: -item[0])


def exchangeTolerance(accuracy):
    """The exchange tolerance for an accuracy: accuracy / TOLERANCE_FACTOR within TOLERANCE_RANGE."""
    return float(min(TOLERANCE_RANGE[1], max(TOLERANCE_RANGE[0], accuracy / TOLERANCE_FACTOR)))


def thermalForcing(cells):
    """The cheaper exact thermal forcing for a grid of this many cells."""
    if STOCHASTIC_STRESS_CELLS is not None and cells > STOCHASTIC_STRESS_CELLS:
        return 'stochastic-stress'
    return 'spectral'


def relativeCost(kernel, cells, particles):
    """A step's cost in cell-equivalents: the grid's cells and each coupled particle's coupling."""
    return cells + PARTICLE_CELLS * (KERNEL_SUPPORT[kernel] / 4.0) ** 3 * particles


def channelRelaxation(scene):
    """The slowest viscous time of the channel with its particles: (1 + M_particles/M_fluid) H^2 / (pi^2 nu) (the
    plane-averaged shear mode's, the particles' excess mass carried with the fluid)."""
    fluidMass = scene.fluidDensity * scene.box[0] * scene.box[1] * scene.channelHeight
    load = scene.masses[scene.coupled].sum() / fluidMass
    return (1 + load) * scene.channelHeight ** 2 / (math.pi ** 2 * scene.kinematicViscosity)
