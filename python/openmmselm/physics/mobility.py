"""Mobility of particle models: the protocol of Wang, Lei & Atzberger (2018), Appendix B, and faster routes
from the direct steady probe (SELMChannelIntegrator.computeSteadyVelocities).

    measureMobility          the Appendix B relaxation (below)
    SteadyProbe              the probe at fixed positions (or on a running Context)
    rigidBodyResponse/Mobility  rigid bodies of nodes: the node forces that keep them rigid, by projected CG
    centroidMobility         bead clusters (trimers): mean bead velocity per force split over a cluster (Eq. 65)
    unboundedRigidMobility   a body's unbounded-fluid mobility, finite size removed (lateral images exactly,
                             walls by extrapolation in 1/H)
    stepResponse             the displacement under a force switched on from rest (generalised Stokes-Einstein)
    batchMean                means of time series with batch-means standard errors

Appendix B:

(I)   Apply a constant force F_j to each control node j such that the total force sum_j F_j, or the
      total torque sum_j r_j x F_j about the nodes' centroid, is the load in the chosen direction.
(II)  Step at temperature 0 until every node velocity has settled: |v_j^{n+1} - v_j^n| / |v_j^n| < 1e-6
      (here: optionally over more than one step, see measureMobility). A node's velocity here is its
      displacement over one step divided by dt (SELMChannelIntegrator.getStepAveragedVelocities): the
      velocity the positions actually move with.
(III) Translational mobility: the mean node velocity per unit force. Rotational mobility: the nodes'
      angular velocity per unit torque.

Units: force kJ/mol/nm (= Da nm/ps^2), torque kJ/mol, velocity nm/ps, angular velocity rad/ps;
translational mobility ps/Da, rotational mobility ps/(Da nm^2).

At T = 0 the response is linear in the load as long as the configuration does not change, so the load
should be small enough that the nodes move much less than a mesh width while the fluid relaxes (the
paper reports displacements below 1e-2 h); MobilityMeasurement.maxDisplacement says how far they went.
Why displacements and not the State's velocities: SELMChannelIntegrator keeps the velocity after the drag
exchange, half a step ahead of the positions; with the default 'midpoint' exchange the step-averaged
velocity, which the positions integrate, is exactly the steady Stokes response M F + F/drag at steady state
(SELMChannelIntegrator.computeSteadyVelocities gives it directly), while the kept velocity exceeds it by
O(dt) and rings when drag dt / m >> 1. The load should still stand well above the
round-off of the bond forces (about 1e-16 K d per bond of stiffness K and length d), which puts a floor
under the relative velocity changes: about 4e-8 per step for the 42-node shell of Table 1's bonds under
a total force of 1e-3 kJ/mol/nm.
"""
import copy
import time
from typing import NamedTuple

import numpy as np
import openmm as mm
import openmm.unit as unit

KINDS = ('translation', 'rotation')

# In the convergence test a node's velocity change is measured against its own speed, or against the
# root-mean-square speed of its group (loaded or response nodes) where that is larger: nodes on a rotation
# axis barely move, and their relative change measures the round-off of the bond forces, not the
# approach to steady state.


class MobilityMeasurement(NamedTuple):
    """The result of measureMobility.

    mobility:        response . direction: the mobility in the loaded direction (ps/Da for translation,
                     ps/(Da nm^2) for rotation)
    response:        (3,) mean velocity (nm/ps) or angular velocity (rad/ps) of the response nodes per unit
                     load: a column of the mobility tensor
    kind:            'translation' or 'rotation'
    steps:           time steps taken to reach the steady state
    relativeChange:  the convergence measure at the end: max_j |v_j^{n+k} - v_j^n| / |v_j^n|, k the interval
    maxDisplacement: the largest node displacement (nm) during the relaxation
    positions:       (n, 3) positions of all particles (nm) at the end, where the response was measured
    """
    mobility: float
    response: np.ndarray
    kind: str
    steps: int
    relativeChange: float
    maxDisplacement: float
    positions: np.ndarray


def translationLoad(positions, direction, load=1.0):
    """Per-node forces (kJ/mol/nm), shape (N, 3), summing to load * direction: the same force on every node.

    positions: (N, 3) node positions (nm) (only their number is used); direction: 3 numbers, normalised here.
    """
    nodes = len(np.atleast_2d(positions))
    return np.tile(load * _unit(direction) / nodes, (nodes, 1))


def rotationLoad(positions, direction, load=1.0):
    """Per-node forces (kJ/mol/nm), shape (N, 3), with zero total force and torque load * direction (kJ/mol)
    about the nodes' centroid.

    The forces are those of a rigid rotation, F_j = w x r_j with r_j the node's position from the centroid
    and w = I^-1 tau, I = sum_j (|r_j|^2 1 - r_j r_j^T): the smallest forces (in sum_j |F_j|^2) that exert
    the torque tau. For a symmetric shell this is the paper's F_j proportional to tau x r_j. Raises
    ValueError for a torque the nodes cannot exert (about the axis of collinear nodes).
    """
    r = _fromCentroid(positions)
    torque = load * _unit(direction)
    w = np.linalg.pinv(_inertia(r)) @ torque
    forces = np.cross(w, r)
    if not np.allclose(np.cross(r, forces).sum(axis=0), torque, rtol=1e-9, atol=1e-12 * abs(load)):
        raise ValueError('rotationLoad: the nodes cannot exert a torque along %s (are they collinear?)' % (direction,))
    return forces


def angularVelocity(positions, velocities):
    """The rigid-body angular velocity (rad/ps) that best fits the node velocities (nm/ps), in least squares.

    Minimises sum_j |v_j - vbar - omega x r_j|^2 with r_j from the centroid and vbar the mean velocity:
    omega = I^-1 sum_j r_j x v_j, exact for a rigid motion. (The component along the axis of collinear
    nodes is undetermined and returned as 0.)
    """
    r = _fromCentroid(positions)
    velocities = np.asarray(velocities, dtype=float)
    moment = np.cross(r, velocities - velocities.mean(axis=0)).sum(axis=0)
    return np.linalg.pinv(_inertia(r)) @ moment


def measureMobility(system, positions, nodes, integrator, direction, kind='translation', load=1.0,
                    responseNodes=None, tolerance=1e-6, interval=1, maxSteps=100000, platform=None):
    """Measure a translational or rotational mobility by the protocol of Appendix B.

    system:        the OpenMM System with the particle model; not modified (a copy gets the load force)
    positions:     positions of all particles (nm): an (n, 3) array or a Quantity
    nodes:         indices of the nodes that carry the load (a shell's or trimer's indices)
    integrator:    a SELMChannelIntegrator giving the channel, fluid and step; a copy runs at temperature 0
    direction:     3 numbers, the direction of the force or torque (normalised here)
    kind:          'translation' (total force load * direction) or 'rotation' (torque load * direction
                   about the nodes' centroid)
    load:          magnitude of the total force (kJ/mol/nm) or torque (kJ/mol); the paper's is 1
    responseNodes: the nodes whose mean velocity or angular velocity is measured; default `nodes`. Other
                   nodes give a pair mobility (Section 5.4: the response of one particle to a load on another)
    tolerance:     the steady state is reached when, over `interval` steps, every node velocity of the
                   loaded and response nodes changes by less than tolerance relative to its magnitude
                   (or to the rms node speed, if larger: nodes on a rotation axis barely move)
    interval:      steps between the compared velocities; the paper's is 1 (successive steps)
    maxSteps:      raise RuntimeError if the steady state takes longer
    platform:      an openmm.Platform, a platform name, or None for OpenMM's choice
    Returns a MobilityMeasurement.

    The velocities approach their steady state as exp(-t / tau), tau the slowest viscous time (for a net
    force along the walls, Lz^2 / (pi^2 nu) with nu = mu / rho), so a measurement stops about
    tolerance tau / (interval dt) short of it: 1e-6 per step at dt = 0.035 ps in a 16 nm channel is
    7e-4 short. A longer interval makes the criterion stricter in time, and skips the per-step readback.
    Under a torque the node velocities also turn with the shell, by the angle omega interval dt, which the
    criterion sees: keep load * mobility * interval * dt well below tolerance.
    """
    if kind not in KINDS:
        raise ValueError('measureMobility: kind must be one of %s, not %r' % (KINDS, kind))
    if not 1 <= interval <= maxSteps // 2:
        raise ValueError('measureMobility: need 1 <= interval <= maxSteps / 2 (the test compares velocities '
                         'interval steps apart), not interval %r, maxSteps %r' % (interval, maxSteps))
    positions = _positionArray(positions)
    nodes = np.asarray(nodes, dtype=int).ravel()
    responseNodes = nodes if responseNodes is None else np.asarray(responseNodes, dtype=int).ravel()
    loadOf = translationLoad if kind == 'translation' else rotationLoad
    forces = loadOf(positions[nodes], direction, load)

    context = _loadedContext(system, positions, nodes, forces, integrator, tolerance, platform)
    stepper = context.getIntegrator()
    groups = [nodes, responseNodes]
    previous, change = None, np.inf
    for steps in range(interval, maxSteps + 1, interval):
        stepper.step(interval)
        velocities = stepper.getStepAveragedVelocities()
        if previous is not None:
            change = max(_relativeChange(previous[group], velocities[group]) for group in groups)
            if change < tolerance:
                break
        previous = velocities
    else:
        raise RuntimeError('measureMobility: no steady state after %d steps (relative velocity change %.3g, '
                           'tolerance %g)' % (maxSteps, change, tolerance))

    final = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    if kind == 'translation':
        response = velocities[responseNodes].mean(axis=0) / load
    else:
        response = angularVelocity(final[responseNodes], velocities[responseNodes]) / load
    moved = np.concatenate([nodes, responseNodes])
    return MobilityMeasurement(float(response @ _unit(direction)), response, kind, steps, change,
                               float(np.linalg.norm(final[moved] - positions[moved], axis=1).max()), final)


def _loadedContext(system, positions, nodes, forces, integrator, tolerance, platform):
    """A Context of a copy of `system` with the constant node forces, a temperature-0 copy of `integrator`,
    the particles at rest at `positions`."""
    system = copy.deepcopy(system)
    loadForce = mm.CustomExternalForce('-(fx*x + fy*y + fz*z)')
    for name in ('fx', 'fy', 'fz'):
        loadForce.addPerParticleParameter(name)
    for node, force in zip(nodes, forces):
        loadForce.addParticle(int(node), [float(f) for f in force])
    system.addForce(loadForce)

    integrator = mm.XmlSerializer.clone(integrator)
    integrator.setTemperature(0)
    # The steady-state test compares velocities to `tolerance`; the exchange solve must be well below it.
    integrator.setExchangeTolerance(min(integrator.getExchangeTolerance(), 1e-3 * tolerance))
    if isinstance(platform, str):
        platform = mm.Platform.getPlatformByName(platform)
    context = mm.Context(system, integrator) if platform is None else mm.Context(system, integrator, platform)
    context.setPositions(positions)
    context.setVelocities(np.zeros_like(positions))
    return context


def _relativeChange(before, after):
    """max_j |after_j - before_j| / |before_j|, the speeds floored at their root-mean-square."""
    speeds = np.linalg.norm(before, axis=1)
    floor = np.sqrt(np.mean(speeds ** 2))
    if floor == 0:
        return np.inf
    return float(np.max(np.linalg.norm(after - before, axis=1) / np.maximum(speeds, floor)))


def _positionArray(positions):
    if unit.is_quantity(positions):
        positions = positions.value_in_unit(unit.nanometer)
    positions = [p.value_in_unit(unit.nanometer) if unit.is_quantity(p) else p for p in positions]
    return np.array([[float(c) for c in p] for p in positions]).reshape(-1, 3)


def _fromCentroid(positions):
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    return positions - positions.mean(axis=0)


def _inertia(r):
    """The unit-mass inertia tensor sum_j (|r_j|^2 1 - r_j r_j^T) (nm^2)."""
    return np.eye(3) * np.sum(r * r) - r.T @ r


def _unit(direction):
    direction = np.asarray(direction, dtype=float).reshape(3)
    length = np.linalg.norm(direction)
    if length == 0:
        raise ValueError('the direction is the zero vector')
    return direction / length


# --- the direct steady probe: rigid bodies and bead clusters --------------------------------------------
#
# SELMChannelIntegrator.computeSteadyVelocities(F) returns, from one steady Stokes solve at the Context's
# positions, the particles' steady velocities under the forces F: the grand mobility of the coupled model,
# M F + F/drag (M F for the 'steady-stokes' fluid scheme), the same numbers the Appendix B relaxation
# converges to. The functions below build body mobilities on it.
#
# A rigid body made of nodes moves as V_j = U + Omega x r_j (r_j from the body's reference point, the nodes'
# centroid) under node forces f_j with sum f_j = F and sum r_j x f_j = T. With K the (3N x 6) matrix of the
# rigid motions, the node forces solve the saddle-point problem
#     A f = K Y,  K^T f = (F, T),   A = the probe (symmetric positive definite, 3N x 3N),
# i.e. f minimises the dissipation f.A f over the node forces with the given total force and torque, and
# Y = (U, Omega) is the rigid velocity. It is solved by conjugate gradients projected onto K^T f = 0
# (f = f0 + P g, P = 1 - K (K^T K)^-1 K^T), one probe per iteration. A shell's harmonic bonds form a
# triangulated sphere: E = 3N - 6 bonds, exactly enough to balance any self-equilibrated node forces, so the
# relaxed Appendix B shell (bonded, temperature 0, small load) moves exactly like this rigid body in the
# limit of small loads; the two differ only by how far the relaxation stopped short of steady state and by
# the (load-proportional) deformation of the shell.


class SteadyProbe:
    """The direct steady mobility probe of a System at fixed positions.

    system, positions (nm, (n, 3) or a Quantity), integrator (a SELMChannelIntegrator, copied; its
    temperature does not matter: the probe is deterministic), platform (an openmm.Platform, its name, or None).
    velocities(forces) -> steady velocities (nm/ps) of all particles for forces (kJ/mol/nm) on all particles.
    calls counts the steady solves.
    """

    def __init__(self, system, positions, integrator, platform=None):
        self.integrator = mm.XmlSerializer.clone(integrator)
        self.integrator.setTemperature(0)
        if isinstance(platform, str):
            platform = mm.Platform.getPlatformByName(platform)
        self.context = mm.Context(system, self.integrator) if platform is None else \
            mm.Context(system, self.integrator, platform)
        self.numParticles = system.getNumParticles()
        self.setPositions(positions)
        self.calls = 0

    @classmethod
    def ofContext(cls, context, integrator):
        """A probe that answers for a running Context and its SELMChannelIntegrator at the current positions
        (read at every use), without copying them: the probe does not change the simulation's state."""
        probe = cls.__new__(cls)
        probe.context, probe.integrator = context, integrator
        probe.numParticles = context.getSystem().getNumParticles()
        probe.calls = 0
        probe._live = True
        return probe

    @property
    def positions(self):
        if getattr(self, '_live', False):
            return self.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        return self._positions

    def setPositions(self, positions):
        """Move the particles (nm); the probe answers for the new configuration."""
        self._positions = _positionArray(positions)
        self._live = False
        self.context.setPositions(self._positions)

    def velocities(self, forces):
        """Steady velocities (nm/ps), shape (n, 3), for forces (kJ/mol/nm), shape (n, 3), on all particles."""
        self.calls += 1
        return self.integrator.computeSteadyVelocities(np.asarray(forces, dtype=float).reshape(self.numParticles, 3))

    def nodeOperator(self, nodes):
        """The probe restricted to `nodes`: flat forces (3N,) on the nodes -> flat velocities (3N,) of the nodes."""
        nodes = np.asarray(nodes, dtype=int).ravel()
        forces = np.zeros((self.numParticles, 3))

        def apply(flat):
            forces[nodes] = flat.reshape(-1, 3)
            return self.velocities(forces)[nodes].ravel()
        return apply


def rigidBasis(positions, origin=None):
    """The (3N, 6) matrix K of rigid motions of N nodes: K (U, Omega) = U + Omega x (r_j - origin), flattened.

    Its transpose maps node forces to (total force, total torque about origin). origin defaults to the
    nodes' centroid.
    """
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    r = positions - (positions.mean(axis=0) if origin is None else np.asarray(origin, dtype=float))
    basis = np.zeros((len(r), 3, 6))
    basis[:, :, :3] = np.eye(3)
    x, y, z = r.T
    # Omega x r = (Oy z - Oz y, Oz x - Ox z, Ox y - Oy x)
    basis[:, 0, 4], basis[:, 0, 5] = z, -y
    basis[:, 1, 3], basis[:, 1, 5] = -z, x
    basis[:, 2, 3], basis[:, 2, 4] = y, -x
    return basis.reshape(3 * len(r), 6)


class RigidResponse(NamedTuple):
    """The result of rigidBodyResponse.

    velocity:   (B, 6) rigid velocity (U nm/ps, Omega rad/ps) of every body about its nodes' centroid
    nodeForces: (N, 3) node forces (kJ/mol/nm) that keep the bodies rigid, in the order of the bodies' nodes
    iterations: conjugate-gradient iterations (one probe each)
    residual:   |non-rigid part of the node velocities| / |node velocities| at the end
    """
    velocity: np.ndarray
    nodeForces: np.ndarray
    iterations: int
    residual: float


def rigidBodyResponse(probe, bodies, loads, tolerance=1e-8, maxIterations=5000, ambient=None):
    """The rigid-body motion of one or more bodies under given total forces and torques, from the probe.

    probe:  a SteadyProbe
    bodies: a list of node index arrays (one array = one body); every other particle feels no force
    loads:  (B, 6): total force (kJ/mol/nm) and torque about the body's node centroid (kJ/mol) per body
    tolerance: stop when the non-rigid part of the node velocities is below tolerance times their norm; the
               mobility (load . velocity) then has a relative error of about tolerance^2
    ambient: (N, 3) node velocities (nm/ps) of a flow the bodies sit in, in the order of the bodies' nodes (the
             imposed flow interpolated at the nodes, without the bodies); the node velocities are then
             ambient + M f, and with zero loads the result is the bodies' motion in that flow (Faxen's laws)
    Returns a RigidResponse. Raises RuntimeError if CG does not converge in maxIterations.
    """
    bodies = [np.asarray(b, dtype=int).ravel() for b in bodies]
    loads = np.asarray(loads, dtype=float).reshape(len(bodies), 6)
    nodes = np.concatenate(bodies)
    apply = probe.nodeOperator(nodes)
    bases = [rigidBasis(probe.positions[b]) for b in bodies]
    # pinv: the rigid motions of collinear nodes (a trimer) or of one node are fewer than 6.
    grams = [np.linalg.pinv(k.T @ k) for k in bases]
    slices = np.cumsum([0] + [3 * len(b) for b in bodies])

    def rigidPart(flat):
        """The least-squares rigid velocities (B, 6) of flat node velocities, body by body."""
        return np.array([g @ (k.T @ flat[s:e]) for k, g, s, e in zip(bases, grams, slices[:-1], slices[1:])])

    def expand(rigid):
        return np.concatenate([k @ y for k, y in zip(bases, rigid)])

    def project(flat):
        """Remove the total force and torque of each body (the projection onto K^T f = 0)."""
        return flat - expand(rigidPart(flat))

    # The smallest node forces with the given totals: f0 = K (K^T K)^-1 (F, T).
    forces = expand([g @ load for g, load in zip(grams, loads)])
    exerted = np.array([k.T @ forces[s:e] for k, s, e in zip(bases, slices[:-1], slices[1:])])
    if not np.allclose(exerted, loads, rtol=1e-9, atol=1e-12 * np.abs(loads).max()):
        raise ValueError('rigidBodyResponse: the nodes cannot exert the loads %s (a torque about the axis of '
                         'collinear nodes, or any torque on one node)' % (loads,))
    background = 0.0 if ambient is None else np.asarray(ambient, dtype=float).ravel()
    velocities = apply(forces) + background
    residual = -project(velocities)
    direction = residual.copy()
    rr = residual @ residual
    for iteration in range(maxIterations + 1):
        if np.sqrt(rr) <= tolerance * np.linalg.norm(velocities):
            break
        if iteration == maxIterations:
            raise RuntimeError('rigidBodyResponse: no convergence in %d iterations (residual %.3g)'
                               % (maxIterations, np.sqrt(rr) / np.linalg.norm(velocities)))
        q = apply(direction)
        alpha = rr / (direction @ q)
        forces += alpha * direction
        velocities += alpha * q
        residual -= alpha * project(q)
        rrNew = residual @ residual
        direction = residual + (rrNew / rr) * direction
        rr = rrNew
    # One more probe: the recurrence drifts from the true velocities by round-off.
    velocities = apply(forces) + background
    rigid = rigidPart(velocities)
    nonRigid = np.linalg.norm(velocities - expand(rigid)) / np.linalg.norm(velocities)
    return RigidResponse(rigid, forces.reshape(-1, 3), iteration, float(nonRigid))


def rigidBodyMobility(probe, bodies, columns=None, tolerance=1e-8):
    """The (6B, 6B) rigid-body grand mobility of B bodies (about each body's node centroid), column by column.

    Rows and columns are ordered body by body as (Fx, Fy, Fz, Tx, Ty, Tz) -> (Ux, Uy, Uz, Ox, Oy, Oz); units
    ps/Da (translation), ps/(Da nm) (coupling), ps/(Da nm^2) (rotation). columns: the indices of the columns
    to compute (default all); the others are NaN. Each column is one rigidBodyResponse (about 50-300 probes).
    Returns (mobility, iterations per column).
    """
    bodies = [np.asarray(b, dtype=int).ravel() for b in bodies]
    size = 6 * len(bodies)
    columns = range(size) if columns is None else columns
    mobility = np.full((size, size), np.nan)
    iterations = {}
    for column in columns:
        load = np.zeros(size)
        load[column] = 1.0
        response = rigidBodyResponse(probe, bodies, load.reshape(-1, 6), tolerance)
        mobility[:, column] = response.velocity.ravel()
        iterations[column] = response.iterations
    return mobility, iterations


def centroidMobility(probe, groups):
    """The (3G, 3G) mobility of the centroids of G groups of beads (trimers): block (a, b) is the mean velocity of
    group a's beads (nm/ps) per unit force (kJ/mol/nm) split equally over group b's beads, at the current
    positions (one probe per column, 3G in all).

    This is the paper's translational estimator (Appendix B (III): the mean node velocity under a uniform load)
    evaluated instantly, without the shape relaxing, and it is the mobility that gives a bead cluster's
    short-time centroid diffusivity, D = kT (1/n_a n_b) sum_{i in a, j in b} M_ij (Kirkwood).
    """
    groups = [np.asarray(g, dtype=int).ravel() for g in groups]
    mobility = np.empty((3 * len(groups), 3 * len(groups)))
    forces = np.zeros((probe.numParticles, 3))
    for b, loaded in enumerate(groups):
        for axis in range(3):
            forces[:] = 0
            forces[loaded, axis] = 1.0 / len(loaded)
            velocities = probe.velocities(forces)
            mobility[:, 3 * b + axis] = np.concatenate([velocities[g].mean(axis=0) for g in groups])
    return mobility


def stepResponse(system, positions, groups, integrator, direction, steps, load=1e-3, loaded=0, platform=None):
    """The deterministic displacement response to a force switched on at time 0, from rest (fluid and particles).

    system, positions, integrator: as measureMobility (temperature-0 copies of integrator run); groups: bead
    groups (e.g. trimers); a total force load * direction (kJ/mol/nm) is split equally over group `loaded`.
    Returns chi, shape (steps, G, 3): chi[n - 1, a] = the mean displacement of group a's beads after n steps
    per unit force (nm per kJ/mol/nm, i.e. ps^2/Da). Two runs, under +load and -load, and their difference:
    from a configuration that is not at rest (a thermally bent trimer) the bonds move the beads even without a
    load, and the difference removes that motion exactly in linear response.

    It is the generalised Stokes-Einstein relation's kernel: by the fluctuation-dissipation theorem the
    equilibrium displacement correlation at lag t is <dX_a(t) dX_b(t)> = 2 kT chi_ab(t) (Kubo), so
    <dX^2>/(2 t) = kT chi(t)/t, which tends to kT M only once t is long against the fluid's relaxation
    (the inertial fluid's steady Stokes flow takes the viscous time of the channel, H^2/(pi^2 nu), to form).
    """
    groups = [np.asarray(g, dtype=int).ravel() for g in groups]
    positions = _positionArray(positions)
    forces = translationLoad(positions[groups[loaded]], direction, load)
    start = np.array([positions[g].mean(axis=0) for g in groups])
    displaced = []
    for sign in (1.0, -1.0):
        context = _loadedContext(system, positions, groups[loaded], sign * forces, integrator, 1e-6, platform)
        stepper = context.getIntegrator()
        moved = np.empty((steps, len(groups), 3))
        for n in range(steps):
            stepper.step(1)
            now = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
            moved[n] = np.array([now[g].mean(axis=0) for g in groups]) - start
        displaced.append(moved)
        del context
    return (displaced[0] - displaced[1]) / (2 * load)


# --- diffusivities from trajectories ------------------------------------------------------------------

class Estimate(NamedTuple):
    """A mean with its standard error from batch means: value, standardError, batches."""
    value: float
    standardError: float
    batches: int


def batchMean(samples, batches=20):
    """The mean of a time series of samples (first axis: time) with the standard error of batch means.

    The series is cut into `batches` consecutive blocks; for blocks longer than the correlation time the block
    means are independent, and SE = std(block means, ddof=1)/sqrt(batches). Returns an Estimate per trailing
    component (a scalar Estimate for a 1-d series, else an array of value / standardError).
    """
    samples = np.asarray(samples, dtype=float)
    usable = (len(samples) // batches) * batches
    if usable < batches or batches < 2:
        raise ValueError('batchMean: need at least 2 batches and one sample per batch, have %d samples' % len(samples))
    means = samples[:usable].reshape(batches, usable // batches, *samples.shape[1:]).mean(axis=1)
    value = samples[:usable].mean(axis=0)
    error = means.std(axis=0, ddof=1) / np.sqrt(batches)
    if np.ndim(value) == 0:
        return Estimate(float(value), float(error), batches)
    return Estimate(value, error, batches)


# --- the unbounded-fluid mobility of a body, from channels of growing size -------------------------------

class UnboundedMobility(NamedTuple):
    """The result of unboundedRigidMobility.

    mobility:  (6, 6) the extrapolated unbounded-fluid rigid-body mobility (NaN where not computed), about the
               nodes' centroid, ordered (F, T) -> (U, Omega)
    heights:   channel widths H (nm) used; the periods were aspect * H
    measured:  (len(heights), 6, 6) the channel mobilities at mid-channel
    corrected: the same after subtracting the exact lateral-periodic excess (hydrodynamics.lateralPeriodicCorrection)
               from the wall-parallel translations; only the walls remain, and they go as 1/H
    residual:  (6, 6) rms residual of each fit relative to the extrapolated value (0 when the fit is exact)
    powers:    the inverse powers of H fitted, for translation and for rotation
    iterations: conjugate-gradient iterations of every column, per height
    seconds:   wall-clock time
    """
    mobility: np.ndarray
    heights: tuple
    measured: np.ndarray
    corrected: np.ndarray
    residual: np.ndarray
    powers: dict
    iterations: list
    seconds: float


def wallSeriesPowers(numHeights):
    """The inverse powers of H fitted for translation and for rotation from numHeights channel sizes: as many
    terms of the wall series (1/H, 1/H^3, 1/H^4; rotation 1/H^3, 1/H^5) as leave one size spare, at least one."""
    terms = numHeights - 2
    return (1, 3, 4)[:max(1, min(3, terms))], (3, 5)[:max(1, min(2, terms))]


def unboundedRigidMobility(addBody, drag, heights=(24, 32, 40, 48, 64), aspect=1.5, columns=(0, 1, 2, 3, 4, 5),
                           translationPowers=None, rotationPowers=None, gridSpacing=1.0, platform=None,
                           tolerance=1e-8):
    """A body's unbounded-fluid rigid mobility, extrapolated from slit channels of growing size at fixed shape.

    addBody(system, center) adds the body's nodes to `system` around `center` (nm) and returns their indices and
    positions (an models.Shell works: return it). For each H in heights the body sits at the centre of a channel
    of width H (walls z = 0, H) and square period L = aspect H (an integer number of cells), and the
    probe gives its 6x6 rigid mobility (columns: the loads computed). Finite size is removed in two steps:
    (1) the periodic images' exact excess mobility parallel to the walls, 3 <z(H - z)>^2 / (2 mu H^3 L^2),
        is subtracted (the perpendicular and rotational ones are zero at mid-channel), <> over the nodes;
        what it leaves (the images' screened shear modes, ~ exp(-pi L/H)) scales like a/H at fixed L/H;
    (2) what remains is the two walls', a series in a/H: fitted as M(H) = M_inf + sum_k c_k / H^k with
        translationPowers (default wallSeriesPowers; no 1/H^2 term for a body at the centre of a symmetric slit: Faxen's mid-plane series
        is 1 - 1.004 x + 0.418 x^3 + ..., x = 2a/H) and rotationPowers (rotlet images start at 1/H^3).
    drag: the integrator's per-node drag (Da/ps); water, default schemes, h = gridSpacing.
    Returns an UnboundedMobility.
    """
    from .hydrodynamics import extrapolateInverseSize, lateralPeriodicCorrection
    from .models import WATER_VISCOSITY, channelSystem, waterIntegrator
    start = time.time()
    heights = tuple(int(h) for h in heights)
    defaultTranslation, defaultRotation = wallSeriesPowers(len(heights))
    translationPowers = defaultTranslation if translationPowers is None else translationPowers
    rotationPowers = defaultRotation if rotationPowers is None else rotationPowers
    measured = np.full((len(heights), 6, 6), np.nan)
    corrected = measured.copy()
    iterations = []
    for n, cellsZ in enumerate(heights):
        cellsXY = int(round(aspect * cellsZ))
        system = channelSystem((cellsXY, cellsXY, cellsZ), gridSpacing)
        H, L = cellsZ * gridSpacing, cellsXY * gridSpacing
        body = addBody(system, (L / 2, L / 2, H / 2))
        indices, positions = body[0], body[1]
        allPositions = np.zeros((system.getNumParticles(), 3))
        allPositions[np.asarray(indices)] = positions
        probe = SteadyProbe(system, allPositions, waterIntegrator((cellsXY, cellsXY, cellsZ), 0.01, drag, 0,
                                                                   gridSpacing), platform)
        mobility, its = rigidBodyMobility(probe, [indices], columns, tolerance)
        measured[n] = mobility
        corrected[n] = mobility
        excess = lateralPeriodicCorrection(np.asarray(positions)[:, 2], H, L, WATER_VISCOSITY)
        for axis in (0, 1):
            corrected[n, axis, axis] -= excess
        iterations.append(its)
        del probe
    extrapolated = np.full((6, 6), np.nan)
    residual = np.full((6, 6), np.nan)
    for i in range(6):
        for j in columns:
            # Translation-rotation couplings vanish at mid-channel by symmetry; they are fitted like translations.
            powers = rotationPowers if min(i, j) >= 3 else translationPowers
            value, _, rms = extrapolateInverseSize([h * gridSpacing for h in heights], corrected[:, i, j], powers)
            extrapolated[i, j] = value
            residual[i, j] = rms / abs(value) if value != 0 else np.inf
    return UnboundedMobility(extrapolated, heights, measured, corrected, residual,
                             {'translation': tuple(translationPowers), 'rotation': tuple(rotationPowers)},
                             iterations, time.time() - start)
