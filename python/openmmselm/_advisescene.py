"""What the settings advisor (openmmselm.advise) reads from a scene: the channel, the particles and how each is
resolved, their sizes, how close they come to the walls and to each other, and the fastest frequency of the forces.

readScene(system, positions, ...) returns a Scene. Particles are split by the bond graph (HarmonicBondForce,
CustomBondForce): a connected cluster of at least BODY_MIN_NODES particles that lie on their convex hull (a shell of
nodes, as models.addShell builds) is a *body*, resolved by the grid (its surface is its nodes); every other particle
is a *blob*, one kernel each, whose hydrodynamic radius is the particle radius (given, or inferred from the
nonbonded repulsion: half the pair distance at which its energy is kT). Particles of mass 0 are fixed and not part of
either. The fastest frequency is the top eigenvalue of the mass-weighted Hessian, by Lanczos on Hessian-vector
products from central differences of the System's own forces, so that every force counts, bonded or not.
"""
import copy
import xml.etree.ElementTree as ElementTree
from typing import NamedTuple

import numpy as np
import openmm as mm
import openmm.unit as unit

from .physics.constants import BOLTZMANN

#: A bonded cluster of at least this many particles, nearly all on its convex hull, is a body resolved by the grid.
BODY_MIN_NODES = 12
BODY_HULL_FRACTION = 0.9
#: The central difference's step (nm) for Hessian-vector products: small against every bond and contact length.
HESSIAN_STEP = 1e-4
BOND_FORCES = (mm.HarmonicBondForce, mm.CustomBondForce)


class Body(NamedTuple):
    """A body: its particle indices, centre (nm), smallest radius R (nm; the smallest semi-axis of its nodes'
    ellipsoid of gyration, sqrt(3 lambda_min), the sphere's radius for a sphere), node spacing (the median bond
    length, nm) and gap (the closest node's distance to a wall, nm)."""
    indices: np.ndarray
    centre: np.ndarray
    radius: float
    nodeSpacing: float
    gap: float


class Scene(NamedTuple):
    """The scene as the advisor reads it (units nm, ps, Da, K, kJ/mol).

    box: (Lx, Ly, Lz); channelHeight: H (walls at z = 0 and H); masses (N,); positions (N, 3); coupled: the
    indices of the particles of mass > 0; temperature, kT; fluidDensity, fluidViscosity (rho, mu); drag (Da/ps, or
    None: no slip); bodies: the Bodies; blobs: the indices of the coupled particles that are one blob each;
    radius: the blobs' hydrodynamic radius (None where neither given nor inferable), radiusSource: how it was
    found; wallDistance: the closest blob centre's distance to a wall (inf without blobs); pairDistance: the
    closest distance between two blob centres (minimum image along x and y; inf for fewer than two);
    constraints: the System's constraints; virtualSites: how many particles are virtual sites.
    """
    box: tuple
    channelHeight: float
    masses: np.ndarray
    positions: np.ndarray
    coupled: np.ndarray
    temperature: float
    kT: float
    fluidDensity: float
    fluidViscosity: float
    drag: float
    bodies: list
    blobs: np.ndarray
    radius: float
    radiusSource: str
    wallDistance: float
    pairDistance: float
    constraints: int
    virtualSites: int

    @property
    def kinematicViscosity(self):
        return self.fluidViscosity / self.fluidDensity


def positionArray(positions, numParticles):
    """Positions (nm) as an (N, 3) float array from an array, a list of Vec3, a Quantity or an openmm.State."""
    if isinstance(positions, mm.State):
        positions = positions.getPositions(asNumpy=True)
    if unit.is_quantity(positions):
        positions = positions.value_in_unit(unit.nanometer)
    positions = [p.value_in_unit(unit.nanometer) if unit.is_quantity(p) else p for p in positions]
    array = np.array([[float(c) for c in p] for p in positions], dtype=float).reshape(-1, 3)
    if len(array) != numParticles:
        raise ValueError('positions: %d given for a System of %d particles' % (len(array), numParticles))
    if not np.all(np.isfinite(array)):
        raise ValueError('positions: particle %d is at %s, not a finite position' % (int(np.argwhere(~np.isfinite(array))[0, 0]),
                                                                                  array[np.argwhere(~np.isfinite(array))[0, 0]]))
    return array


def boxOf(system):
    """(Lx, Ly, Lz) of the System's default box; ValueError if it is not rectangular."""
    a, b, c = (v.value_in_unit(unit.nanometer) for v in system.getDefaultPeriodicBoxVectors())
    if any(abs(x) > 1e-12 for x in (a[1], a[2], b[0], b[2], c[0], c[1])):
        raise ValueError('the System\'s periodic box must be rectangular (the channel is periodic in x and y), not %s, %s, %s'
                         % (tuple(a), tuple(b), tuple(c)))
    return float(a[0]), float(b[1]), float(c[2])


def bondGraph(system):
    """Adjacency sets and bond lengths (the distances in the given bonds' parameters are not used: the caller
    measures them at the positions) of every bond force's pairs."""
    neighbours = {}
    for force in system.getForces():
        if isinstance(force, BOND_FORCES):
            for n in range(force.getNumBonds()):
                i, j = force.getBondParameters(n)[:2]
                neighbours.setdefault(i, set()).add(j)
                neighbours.setdefault(j, set()).add(i)
    return neighbours


def components(neighbours, candidates):
    """Connected components of the bond graph restricted to the candidate particles."""
    candidates = set(int(i) for i in candidates)
    seen, found = set(), []
    for start in sorted(candidates):
        if start in seen:
            continue
        stack, part = [start], []
        seen.add(start)
        while stack:
            i = stack.pop()
            part.append(i)
            for j in neighbours.get(i, ()):
                if j in candidates and j not in seen:
                    seen.add(j)
                    stack.append(j)
        found.append(np.array(sorted(part), dtype=int))
    return found


def _isShell(points):
    """A cluster is a shell when nearly all its nodes are vertices of its convex hull."""
    from scipy.spatial import ConvexHull, QhullError
    try:
        hull = ConvexHull(points)
    except (QhullError, ValueError):
        return False  # flat or collinear: no volume to resolve
    return len(hull.vertices) >= BODY_HULL_FRACTION * len(points)


def _unwrapped(points, box):
    """A cluster's node positions made whole across the periodic x, y boundaries (about its first node)."""
    period = np.array([box[0], box[1]])
    points = points.copy()
    points[:, :2] -= period * np.round((points[:, :2] - points[0, :2]) / period)
    return points


def findBodies(system, positions, coupled, box, height):
    """The bodies (bonded shells) among the coupled particles and the remaining particles (blobs)."""
    neighbours = bondGraph(system)
    bodies, blobs = [], []
    for part in components(neighbours, coupled):
        points = _unwrapped(positions[part], box)
        if len(part) < BODY_MIN_NODES or not _isShell(points):
            blobs.extend(part.tolist())
            continue
        centre = points.mean(axis=0)
        gyration = np.cov((points - centre).T, bias=True)
        radius = float(np.sqrt(3 * max(np.linalg.eigvalsh(gyration)[0], 0.0)))
        members = set(part.tolist())
        lengths = [np.linalg.norm(points[np.searchsorted(part, i)] - points[np.searchsorted(part, j)])
                   for i in part for j in neighbours.get(int(i), ()) if i < j and j in members]
        gap = float(min(points[:, 2].min(), height - points[:, 2].max()))
        bodies.append(Body(part, centre, radius, float(np.median(lengths)), gap))
    return bodies, np.array(sorted(blobs), dtype=int)


def closestPairDistance(points, box):
    """The smallest distance between two of the points, minimum image along x and y (inf for fewer than two)."""
    if len(points) < 2:
        return np.inf
    from scipy.spatial import cKDTree
    span = max(box[2], float(points[:, 2].max() - points[:, 2].min())) * 4 + 1.0
    wrapped = points.copy()
    wrapped[:, 0] %= box[0]
    wrapped[:, 1] %= box[1]
    wrapped[:, 2] -= points[:, 2].min()
    tree = cKDTree(wrapped, boxsize=[box[0], box[1], span])
    distances, _ = tree.query(wrapped, k=2)
    return float(distances[:, 1].min())


# --- the particle radius from the nonbonded repulsion --------------------------------------------------------------

_NONBONDED = (mm.NonbondedForce, mm.CustomNonbondedForce)


def _pairForce(force, particle):
    """A copy of a nonbonded force holding two particles with `particle`'s parameters, no exclusions, no cutoff
    (Coulomb off for a NonbondedForce): the repulsion of two particles of that kind alone."""
    root = ElementTree.fromstring(mm.XmlSerializer.serialize(force))
    particles = root.find('Particles')
    chosen = copy.deepcopy(list(particles)[particle])
    if isinstance(force, mm.NonbondedForce):
        chosen.set('q', '0')
    for child in list(particles):
        particles.remove(child)
    particles.append(chosen)
    particles.append(copy.deepcopy(chosen))
    for name in ('Exclusions', 'InteractionGroups', 'Exceptions'):
        element = root.find(name)
        if element is not None:
            for child in list(element):
                element.remove(child)
    root.set('method', '0')  # NoCutoff in both forces' enumerations
    root.set('useSwitchingFunction', '0')
    root.set('useLongRangeCorrection', '0')
    root.set('dispersionCorrection', '0')
    return mm.XmlSerializer.deserialize(ElementTree.tostring(root, encoding='unicode'))


def _pairEnergy(force, r):
    system = mm.System()
    system.addParticle(1.0)
    system.addParticle(1.0)
    system.addForce(force)
    context = mm.Context(system, mm.VerletIntegrator(0.001), mm.Platform.getPlatformByName('Reference'))

    def energy(distance):
        context.setPositions([mm.Vec3(0, 0, 0), mm.Vec3(distance, 0, 0)])
        return context.getState(getEnergy=True).getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)
    return [energy(d) for d in np.atleast_1d(r)] if np.ndim(r) else energy(r)


def contactRadius(system, particle, kT):
    """Half the distance at which two particles of `particle`'s kind have a pair energy of kT under the System's
    nonbonded forces (their sum), found by bisection between 0.01 and 10 nm; (radius, the forces' names) or
    (None, reason) where no nonbonded force repels them within 10 nm."""
    forces = [f for f in system.getForces() if isinstance(f, _NONBONDED)]
    if not forces:
        return None, 'no nonbonded force'
    if kT <= 0:
        return None, 'temperature 0 (no kT to measure contact against)'
    pairs = [_pairForce(f, particle) for f in forces]
    names = ', '.join(f.getName() for f in forces)

    def excess(r):
        return sum(_pairEnergy(copy.deepcopy(p), r) for p in pairs) - kT
    low, high = 0.01, 10.0
    if not excess(low) > 0:
        return None, '%s do not repel two particles like particle %d by kT at 0.01 nm' % (names, particle)
    if excess(high) > 0:
        return None, '%s repel two particles like particle %d by more than kT at 10 nm' % (names, particle)
    for _ in range(40):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if excess(middle) > 0 else (low, middle)
    return 0.5 * (low + high) / 2, names


# --- the fastest frequency -----------------------------------------------------------------------------------------

class ForceProbe:
    """The System's forces at given positions, in a Context of its own (VerletIntegrator: nothing moves)."""

    def __init__(self, system, platformName='CPU'):
        self.system = system
        platform = mm.Platform.getPlatformByName(platformName)
        properties = {'Threads': '1'} if platformName == 'CPU' else {}
        self.context = mm.Context(system, mm.VerletIntegrator(0.001), platform, properties)

    def forces(self, positions):
        self.context.setPositions(positions)
        return self.context.getState(getForces=True).getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer)

    def energy(self, positions):
        self.context.setPositions(positions)
        return self.context.getState(getEnergy=True).getPotentialEnergy().value_in_unit(unit.kilojoule_per_mole)

    def hessianProduct(self, positions, direction, moved):
        """H d for a direction d (N, 3) nonzero on the `moved` particles only: central differences of the forces."""
        scale = HESSIAN_STEP / max(np.abs(direction).max(), 1e-300)
        step = scale * direction
        plus = self.forces(positions + step)
        minus = self.forces(positions - step)
        product = np.zeros_like(direction)
        product[moved] = -(plus[moved] - minus[moved]) / (2 * scale)
        return product


def fastestFrequency(probe, positions, masses, coupled, seed=1, tolerance=1e-3):
    """omega_max (1/ps): the square root of the top eigenvalue of the mass-weighted Hessian m^-1/2 H m^-1/2 over the
    coupled particles at the given positions (Lanczos, scipy's eigsh, on central-difference Hessian products).
    Returns (omega_max, the eigenvalue); a negative top eigenvalue (no stable direction) gives omega 0."""
    from scipy.sparse.linalg import LinearOperator, eigsh
    n = len(coupled)
    if n == 0:
        return 0.0, 0.0
    rootMass = np.sqrt(masses[coupled])
    full = np.zeros((len(positions), 3))

    def apply(vector):
        full[:] = 0
        full[coupled] = vector.reshape(n, 3) / rootMass[:, None]
        product = probe.hessianProduct(positions, full, coupled)
        return (product[coupled] / rootMass[:, None]).ravel()
    start = np.random.default_rng(seed).standard_normal(3 * n)
    if 3 * n <= 2:
        value = float(apply(start) @ start / (start @ start))
    else:
        operator = LinearOperator((3 * n, 3 * n), matvec=apply, dtype=float)
        value = float(eigsh(operator, k=1, which='LA', v0=start, tol=tolerance, maxiter=300,
                            ncv=min(3 * n - 1, 20), return_eigenvectors=False)[0])
    if not np.isfinite(value):
        raise FloatingPointError('the Hessian of the forces is not finite at these positions')
    return float(np.sqrt(max(value, 0.0))), value


def readScene(system, positions, temperature, channelHeight=None, fluidDensity=602.2, fluidViscosity=602.2, drag=None,
              particleRadius=None):
    """The Scene of a System at positions (see Scene). ValueError for a box that is not rectangular, positions that
    do not match the System, a coupled particle outside the channel."""
    box = boxOf(system)
    height = box[2] if channelHeight is None else float(channelHeight)
    if not 0 < height <= box[2] * (1 + 1e-12):
        raise ValueError('channelHeight: %r nm; the channel must be 0 < H <= the box height %g nm' % (height, box[2]))
    numParticles = system.getNumParticles()
    positions = positionArray(positions, numParticles)
    masses = np.array([system.getParticleMass(i).value_in_unit(unit.dalton) for i in range(numParticles)])
    coupled = np.flatnonzero(masses > 0)
    outside = [int(i) for i in coupled if not 0 < positions[i, 2] < height]
    if outside:
        raise ValueError('particle %d is at z = %g nm, outside the channel 0 < z < %g nm' % (outside[0], positions[outside[0], 2], height))
    kT = BOLTZMANN * temperature
    bodies, blobs = findBodies(system, positions, coupled, box, height)
    if particleRadius is not None:
        radius, source = float(particleRadius), 'given'
    elif len(blobs):
        radius, source = contactRadius(system, int(blobs[0]), kT)
        source = ('inferred from %s: half the distance at which two particles like particle %d repel by kT' % (source, blobs[0])
                  if radius is not None else 'not inferable (%s)' % source)
    else:
        radius, source = None, 'no blob particles'
    wall = float(np.min(np.minimum(positions[blobs, 2], height - positions[blobs, 2]))) if len(blobs) else np.inf
    pair = closestPairDistance(positions[blobs], box)
    virtual = sum(system.isVirtualSite(i) for i in range(numParticles))
    return Scene(box, height, masses, positions, coupled, float(temperature), kT, float(fluidDensity), float(fluidViscosity),
                 None if drag is None else float(drag), bodies, blobs, radius, source, wall, pair, system.getNumConstraints(),
                 int(virtual))


def describeForces(system):
    """'HarmonicBondForce, CustomNonbondedForce TrimerWCA, ...': the System's forces by class and name."""
    names = []
    for force in system.getForces():
        kind = type(force).__name__
        name = force.getName()
        names.append(kind if name == kind or not name else '%s %s' % (kind, name))
    return ', '.join(names)

