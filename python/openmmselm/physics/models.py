"""Particle models of Wang, Lei & Atzberger (2018), Section 5: shells of control nodes and trimers.

A *shell* (Fig. 4, Table 1) is an icosahedron refined by recursive edge bisection, projected onto a
sphere or an ellipsoid, its nodes linked along the mesh edges by harmonic bonds at their rest lengths,
stiff enough that the shell responds like a rigid body. A *trimer* (Section 5.3, Table 2) is the
reduced model of a prolate ellipsoid: three beads on a line, neighbours linked by short bonds and the
two ends by a long bond.

The builders add particles and HarmonicBondForce bonds to an OpenMM System and return the new particle
indices with the initial positions, which the caller sets in the Context. channelSystem and waterIntegrator
make the matching channel (a System with the integrator's box) and a water SELMChannelIntegrator. Units are OpenMM's: nm, ps,
Da, kJ/mol (1 kJ/mol/nm^2 = 1 Da/ps^2).

The default parameters are Tables 1 and 2 in the *water reading* of docs/paper-notes.md: the tables'
"ns" labels on the viscosity, bond stiffnesses, drag and step read as ps, which makes the fluid water
at 298 K (rho = 602.2 Da/nm^3, mu = 602.2 Da/(nm ps)) and the drag 6 pi mu (5 nm).
"""
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import openmm as mm

from .constants import WATER_DENSITY, WATER_VISCOSITY



@dataclass(frozen=True)
class ShellParameters:
    """Parameters of the shell model; the defaults are Table 1 in the water reading (docs/paper-notes.md).

    radius:        sphere radius r (nm); Table 1: 5 nm
    level:         icosahedron refinement level; Table 1: 4 (2562 nodes)
    nodeMass:      excess mass of every node (Da); Table 1: 192 u
    bondStiffness: harmonic bond constant K (kJ/mol/nm^2 = Da/ps^2), energy K (d - d0)^2 / 2;
                   Table 1: 50 000 u/ns^2 read as u/ps^2
    drag:          Stokes drag Upsilon of each node (Da/ps) to give the SELMChannelIntegrator:
                   6 pi mu r for water and r = 5 nm, which Table 1 rounds to 5.676e7 u/ns (read as 5.676e4 u/ps)
    stepSize:      time step (ps); Table 1: 3.5e-2 ns read as ps
    """
    radius: float = 5.0
    level: int = 4
    nodeMass: float = 192.0
    bondStiffness: float = 50000.0
    drag: float = 6 * np.pi * WATER_VISCOSITY * 5.0
    stepSize: float = 0.035


@dataclass(frozen=True)
class TrimerParameters:
    """Parameters of the trimer model; the defaults are Table 2 in the water reading (docs/paper-notes.md).

    beadMass:            excess mass of every bead (Da); Table 2: 19 200 u
    beadSpacing:         distance between neighbouring beads (nm): the three beads span about 2 mesh
                         widths of h = 1 nm (Section 5.3), so 1 nm
    shortBondStiffness:  K_short of the two neighbour bonds, rest length beadSpacing (kJ/mol/nm^2);
                         Table 2: 24 000 u/ns^2 read as u/ps^2
    longBondStiffness:   K_long of the end-to-end bond, rest length 2 beadSpacing (kJ/mol/nm^2);
                         Table 2: 6 000 u/ns^2 read as u/ps^2
    drag:                Stokes drag Upsilon of each bead (Da/ps) to give the integrator; Table 2: as Table 1
    stepSize:            time step (ps); Table 2: 0.1 ns read as ps
    temperature:         temperature (K); Table 2: 298.15 K
    """
    beadMass: float = 19200.0
    beadSpacing: float = 1.0
    shortBondStiffness: float = 24000.0
    longBondStiffness: float = 6000.0
    drag: float = 6 * np.pi * WATER_VISCOSITY * 5.0
    stepSize: float = 0.1
    temperature: float = 298.15


class Icosphere(NamedTuple):
    """A triangulated unit sphere: vertices (N, 3), edges (E, 2) and triangles (T, 3) as vertex indices."""
    vertices: np.ndarray
    edges: np.ndarray
    triangles: np.ndarray


class Shell(NamedTuple):
    """A shell added to a System.

    indices:     particle index of every node, shape (N,)
    positions:   initial node positions (nm), shape (N, 3), in the order of indices
    bonds:       the bonded pairs as particle indices, shape (E, 2)
    restLengths: rest length of every bond (nm), shape (E,): the initial node distances
    bondForce:   the HarmonicBondForce holding the bonds
    """
    indices: np.ndarray
    positions: np.ndarray
    bonds: np.ndarray
    restLengths: np.ndarray
    bondForce: mm.HarmonicBondForce


class Trimers(NamedTuple):
    """Trimers added to a System.

    indices:   particle indices, shape (n, 3): the beads of trimer i are indices[i], end-middle-end
    positions: initial bead positions (nm), shape (n, 3, 3), matching indices
    bondForce: the HarmonicBondForce holding the 3 n bonds
    """
    indices: np.ndarray
    positions: np.ndarray
    bondForce: mm.HarmonicBondForce


def icosahedron():
    """The regular icosahedron with vertices on the unit sphere: an Icosphere of 12 vertices, 30 edges, 20 triangles."""
    phi = (1 + np.sqrt(5)) / 2
    vertices = np.array([[-1, phi, 0], [1, phi, 0], [-1, -phi, 0], [1, -phi, 0],
                         [0, -1, phi], [0, 1, phi], [0, -1, -phi], [0, 1, -phi],
                         [phi, 0, -1], [phi, 0, 1], [-phi, 0, -1], [-phi, 0, 1]], dtype=float)
    vertices /= np.linalg.norm(vertices, axis=1)[:, None]
    triangles = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
                          [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
                          [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
                          [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]])
    return Icosphere(vertices, _edgesOf(triangles), triangles)


def icosphere(level):
    """The icosahedron refined `level` times by edge bisection, every new vertex projected onto the unit sphere.

    Each refinement splits every triangle into four at its edge midpoints, so level L has
    10 4^L + 2 vertices, 30 4^L edges and 20 4^L triangles. Returns an Icosphere.
    """
    if int(level) != level or level < 0:
        raise ValueError('icosphere: the refinement level must be a non-negative integer, not %r' % (level,))
    vertices, _, triangles = icosahedron()
    for _ in range(int(level)):
        vertices, triangles = _bisect(vertices, triangles)
    return Icosphere(vertices, _edgesOf(triangles), triangles)


def _bisect(vertices, triangles):
    """One refinement: a vertex at every edge midpoint, pushed out onto the unit sphere; four triangles for each."""
    edges = _edgesOf(triangles)
    midpoints = vertices[edges[:, 0]] + vertices[edges[:, 1]]
    midpoints /= np.linalg.norm(midpoints, axis=1)[:, None]
    midpointOf = {(int(a), int(b)): len(vertices) + n for n, (a, b) in enumerate(edges)}

    def mid(a, b):
        return midpointOf[(min(a, b), max(a, b))]

    refined = []
    for a, b, c in triangles:
        ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
        refined += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
    return np.vstack([vertices, midpoints]), np.array(refined)


def _edgesOf(triangles):
    """The distinct edges of a triangulation as sorted vertex pairs, shape (E, 2)."""
    pairs = np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    return np.unique(np.sort(pairs, axis=1), axis=0)


def shellGeometry(center, radius=None, semiAxes=None, level=None, orientation=None, params=ShellParameters()):
    """Node positions (nm) and mesh edges of a shell, without adding anything to a System.

    center:      the shell's centre (nm), 3 numbers
    radius:      sphere radius (nm); default params.radius; give either radius or semiAxes
    semiAxes:    ellipsoid semi-axes (a, b, c) (nm) along the body axes x, y, z
    level:       refinement level; default params.level
    orientation: 3x3 rotation matrix taking the body axes to the lab frame; default the identity
    Returns (positions (N, 3), edges (E, 2) as node numbers 0..N-1). Every node lies exactly on the
    surface: the unit-sphere vertex is scaled by the semi-axes, then rotated.
    """
    axes = _semiAxes(radius, semiAxes, params)
    rotation = _rotation(orientation)
    sphere = icosphere(params.level if level is None else level)
    positions = np.asarray(center, dtype=float).reshape(3) + (sphere.vertices * axes) @ rotation.T
    return positions, sphere.edges


def addShell(system, center, radius=None, semiAxes=None, level=None, orientation=None, params=ShellParameters(),
             bondForce=None):
    """Add a shell of control nodes (mass params.nodeMass) linked by harmonic bonds to `system`.

    The geometry arguments are those of shellGeometry. Every mesh edge becomes a bond of stiffness
    params.bondStiffness whose rest length is the initial node distance, so the shell starts at zero
    bond energy. The bonds go into `bondForce` if given, else into a new HarmonicBondForce (with periodic
    boundary conditions, so that a shell may straddle the periodic x, y boundaries) added to `system`.
    Returns a Shell; set Shell.positions for Shell.indices in the Context.
    """
    if not params.nodeMass > 0:
        raise ValueError('addShell: the node mass must be positive (mass 0 would fix the node and uncouple it)')
    positions, edges = shellGeometry(center, radius, semiAxes, level, orientation, params)
    bondForce = _bondForceFor(system, bondForce)
    first = system.getNumParticles()
    for _ in positions:
        system.addParticle(params.nodeMass)
    indices = first + np.arange(len(positions))
    restLengths = np.linalg.norm(positions[edges[:, 0]] - positions[edges[:, 1]], axis=1)
    for (i, j), length in zip(indices[edges], restLengths):
        bondForce.addBond(int(i), int(j), float(length), params.bondStiffness)
    return Shell(indices, positions, indices[edges], restLengths, bondForce)


def trimerGeometry(centers, directions, params=TrimerParameters()):
    """Bead positions (nm) of trimers, shape (n, 3, 3): centre - s d, centre, centre + s d.

    centers:    (n, 3) centres of the middle beads (nm), or one centre of 3 numbers
    directions: (n, 3) axis directions (any length, normalised here), or one direction
    s is params.beadSpacing.
    """
    centers = np.atleast_2d(np.asarray(centers, dtype=float))
    directions = np.atleast_2d(np.asarray(directions, dtype=float))
    if centers.shape[1:] != (3,) or directions.shape != centers.shape:
        raise ValueError('trimerGeometry: centers and directions must both have shape (n, 3), not %s and %s'
                         % (centers.shape, directions.shape))
    lengths = np.linalg.norm(directions, axis=1)
    if np.any(lengths == 0):
        raise ValueError('trimerGeometry: a trimer direction is the zero vector')
    offsets = params.beadSpacing * directions / lengths[:, None]
    return np.stack([centers - offsets, centers, centers + offsets], axis=1)


def addTrimers(system, centers, directions, params=TrimerParameters(), bondForce=None):
    """Add trimers (beads of mass params.beadMass) to `system`.

    centers, directions: as trimerGeometry. Each trimer gets the two neighbour bonds (rest length
    params.beadSpacing, stiffness params.shortBondStiffness) and the end-to-end bond (rest length
    2 params.beadSpacing, stiffness params.longBondStiffness), so it starts at zero bond energy. The
    bonds go into `bondForce` if given, else into a new periodic HarmonicBondForce added to `system`.
    Returns Trimers; set Trimers.positions.reshape(-1, 3) for Trimers.indices.ravel() in the Context.
    """
    if not params.beadMass > 0:
        raise ValueError('addTrimers: the bead mass must be positive (mass 0 would fix the bead and uncouple it)')
    positions = trimerGeometry(centers, directions, params)
    bondForce = _bondForceFor(system, bondForce)
    indices = np.empty((len(positions), 3), dtype=int)
    for n in range(len(positions)):
        indices[n] = [system.addParticle(params.beadMass) for _ in range(3)]
        end1, middle, end2 = (int(i) for i in indices[n])
        bondForce.addBond(end1, middle, params.beadSpacing, params.shortBondStiffness)
        bondForce.addBond(middle, end2, params.beadSpacing, params.shortBondStiffness)
        bondForce.addBond(end1, end2, 2 * params.beadSpacing, params.longBondStiffness)
    return Trimers(indices, positions, bondForce)


def _bondForceFor(system, bondForce):
    """The caller's HarmonicBondForce, or a new periodic one added to the system."""
    if bondForce is not None:
        return bondForce
    bondForce = mm.HarmonicBondForce()
    # Minimum-image bond vectors: a particle may sit across the periodic x, y boundary from its partner.
    bondForce.setUsesPeriodicBoundaryConditions(True)
    system.addForce(bondForce)
    return bondForce


def _semiAxes(radius, semiAxes, params):
    if radius is not None and semiAxes is not None:
        raise ValueError('give either radius (a sphere) or semiAxes (an ellipsoid), not both')
    axes = np.full(3, params.radius if radius is None else radius, dtype=float) if semiAxes is None \
        else np.asarray(semiAxes, dtype=float).reshape(3)
    if not np.all(axes > 0):
        raise ValueError('the radius and semi-axes must be positive, not %s' % (axes,))
    return axes


def _rotation(orientation):
    if orientation is None:
        return np.eye(3)
    rotation = np.asarray(orientation, dtype=float).reshape(3, 3)
    if not (np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9) and np.linalg.det(rotation) > 0):
        raise ValueError('orientation must be a rotation matrix (orthogonal, determinant +1)')
    return rotation


def channelSystem(gridSize, gridSpacing=1.0):
    """An empty System whose periodic box is the channel of a SELMChannelIntegrator on `gridSize` cells of
    `gridSpacing` nm: Nx h by Ny h by Nz h (walls at z = 0 and z = Nz h)."""
    nx, ny, nz = (float(n) * gridSpacing for n in gridSize)
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(nx, 0, 0), mm.Vec3(0, ny, 0), mm.Vec3(0, 0, nz))
    return system


def waterIntegrator(gridSize, stepSize, drag, temperature=298.15, gridSpacing=1.0):
    """A SELMChannelIntegrator for water (the water reading of Tables 1-2: rho = mu = 602.2 in Da/nm^3 and
    Da/(nm ps)) on `gridSize` cells of `gridSpacing` nm, with the given step (ps), drag (Da/ps) and
    temperature (K); default schemes."""
    from .. import SELMChannelIntegrator
    return SELMChannelIntegrator(stepSize, temperature, tuple(int(n) for n in gridSize), gridSpacing,
                                 WATER_DENSITY, WATER_VISCOSITY, drag)
