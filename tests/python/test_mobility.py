"""Tests of openmmselm.physics.mobility: the Appendix B protocol on blobs, a level-1 shell and a trimer.

The channel is small (16^3 cells of h = 1 nm, water) so that every relaxation takes at most a few
seconds. Walls and periodic images make the mobilities differ from Stokes' 1/(6 pi mu a), so the
checks are of the protocol and of the physics it must show: linearity, symmetry, reciprocity, the
ordering of wall effects, and a prolate body moving more easily along its axis.
"""
import functools

import numpy as np
import openmm as mm
import pytest

import openmmselm
from openmmselm.physics.mobility import angularVelocity, measureMobility, rotationLoad, translationLoad
from openmmselm.physics.models import WATER_DENSITY, WATER_VISCOSITY, ShellParameters, addShell, addTrimers

CELLS = 16                   # Nx = Ny = Nz, h = 1 nm
MID = CELLS / 2.0
DRAG = ShellParameters().drag
# A blob is one coupled particle, heavy (m / Upsilon = 0.18 ps) and lightly loaded, so that it stays put
# while the fluid relaxes.
BLOB_MASS = 1e4
BLOB_STEP = 0.5
BLOB_LOAD = 1e-3
# A level-1 shell (42 nodes, bonds 0.8-0.9 nm) with Table 1's node mass, bonds, drag and step.
SHELL = ShellParameters(radius=1.5, level=1)
SHELL_LOAD = 1e-3


def channelSystem():
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(CELLS, 0, 0), mm.Vec3(0, CELLS, 0), mm.Vec3(0, 0, CELLS))
    return system


def channelIntegrator(stepSize, drag=DRAG):
    # Temperature 298.15 K on purpose: measureMobility must run its own copy at temperature 0.
    return openmmselm.SELMChannelIntegrator(stepSize, 298.15, (CELLS,) * 3, 1.0, WATER_DENSITY, WATER_VISCOSITY, drag)


def blobs(*centers):
    system = channelSystem()
    for _ in centers:
        system.addParticle(BLOB_MASS)
    return system, np.array(centers, dtype=float)


def blobMobility(center, direction, **options):
    system, positions = blobs(center)
    return measureMobility(system, positions, [0], channelIntegrator(BLOB_STEP), direction, load=BLOB_LOAD,
                           platform='Reference', **options)


@functools.lru_cache(maxsize=None)
def shellMobility(kind, direction, load=SHELL_LOAD):
    """A shell mid-channel. A net force relaxes on the channel's viscous time Lz^2 / (pi^2 nu) = 26 ps, so
    translation compares velocities 500 steps (17.5 ps) apart, which stops within 1e-6 of the steady state;
    the flow of a torque is local and relaxes within the paper's step-to-step test."""
    system = channelSystem()
    shell = addShell(system, (MID, MID, MID), params=SHELL)
    interval = 500 if kind == 'translation' else 1
    return measureMobility(system, shell.positions, shell.indices, channelIntegrator(SHELL.stepSize), direction,
                           kind=kind, load=load, interval=interval, platform='Reference')


# --- the loads and the angular velocity estimate (no simulation) ---

def test_translation_load_is_uniform_and_sums_to_the_load():
    forces = translationLoad(np.zeros((7, 3)), (0, 3, 4), load=2.5)
    np.testing.assert_allclose(forces.sum(axis=0), [0, 1.5, 2.0], rtol=1e-14)
    np.testing.assert_allclose(forces, np.tile(forces[0], (7, 1)))


@pytest.mark.parametrize('direction', [(0, 0, 1), (1, 0, 0), (1, -2, 0.5)])
def test_rotation_load_exerts_the_torque_and_no_force(direction):
    rng = np.random.default_rng(7)
    positions = rng.normal(size=(30, 3)) * [3.0, 1.0, 2.0] + [5.0, 6.0, 7.0]     # an irregular cloud
    forces = rotationLoad(positions, direction, load=0.7)
    r = positions - positions.mean(axis=0)
    np.testing.assert_allclose(forces.sum(axis=0), 0, atol=1e-14)
    np.testing.assert_allclose(np.cross(r, forces).sum(axis=0), 0.7 * np.array(direction) / np.linalg.norm(direction),
                               atol=1e-14)


def test_rotation_load_on_a_symmetric_shell_is_the_papers_tangential_force():
    """Appendix B: for a shell symmetric about the torque's plane, F_j is proportional to tau x r_j."""
    system = channelSystem()
    positions = addShell(system, (0, 0, 0), params=SHELL).positions
    forces = rotationLoad(positions, (0, 0, 1))
    tangential = np.cross([0, 0, 1], positions)
    np.testing.assert_allclose(forces, tangential / np.sum(tangential ** 2), atol=1e-15)


def test_rotation_load_refuses_a_torque_about_the_axis_of_collinear_nodes():
    line = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], dtype=float)
    forces = rotationLoad(line, (0, 1, 0))
    np.testing.assert_allclose(np.cross(line - line[1], forces).sum(axis=0), [0, 1, 0], atol=1e-15)
    with pytest.raises(ValueError):
        rotationLoad(line, (1, 0, 0))


def test_angular_velocity_recovers_a_rigid_motion():
    rng = np.random.default_rng(3)
    positions = rng.normal(size=(20, 3))
    omega, drift = np.array([0.3, -1.2, 0.5]), np.array([2.0, 1.0, -1.0])
    velocities = drift + np.cross(omega, positions - positions.mean(axis=0))
    np.testing.assert_allclose(angularVelocity(positions, velocities), omega, rtol=1e-13)


# --- the protocol ---

def test_blob_near_a_wall_is_slower_and_slower_still_towards_it():
    """Walls at z = 0 and 16 h: at z = 2 h the blob moves less easily than at mid-channel, and less easily
    towards the wall than along it (Faxen 1 - 9/16 a/l against Brenner 1 - 9/8 a/l)."""
    parallelMid, perpendicularMid = (blobMobility((MID, MID, MID), d).mobility for d in ((1, 0, 0), (0, 0, 1)))
    parallelWall, perpendicularWall = (blobMobility((MID, MID, 2.0), d).mobility for d in ((1, 0, 0), (0, 0, 1)))
    assert perpendicularWall < parallelWall
    assert parallelWall < parallelMid
    assert perpendicularWall < perpendicularMid
    # The wall slows motion towards it more, relatively, than motion along it.
    assert perpendicularWall / perpendicularMid < parallelWall / parallelMid


@pytest.mark.parametrize('height, direction', [(2.0, (1, 0, 0)), (2.0, (0, 0, 1)), (MID, (1, 0, 0)), (MID, (0, 0, 1))])
def test_appendix_b_protocol_agrees_with_the_direct_probe(height, direction):
    """The relaxed Appendix B velocity of a blob (its displacement per step) and the direct steady probe
    (one steady Stokes solve, M F + F/drag) agree to 1e-6, near a wall and mid-channel, along and across it.
    The relaxation is run to a change below 1e-7 over 10 steps (the paper's 1e-6 per step stops short), and the
    probe is taken where the blob ended up: near the wall M_zz changes by 7e-8 as the blob creeps 2e-7 nm in 10 steps."""
    system, positions = blobs((MID + 0.3, MID - 0.2, height))
    measured = measureMobility(system, positions, [0], channelIntegrator(BLOB_STEP), direction, load=BLOB_LOAD,
                               tolerance=1e-7, interval=10, platform='Reference')
    integrator = channelIntegrator(BLOB_STEP)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))
    context.setPositions(measured.positions)
    force = BLOB_LOAD * np.array(direction, dtype=float)
    probe = integrator.computeSteadyVelocities([force])[0] / BLOB_LOAD
    assert measured.mobility == pytest.approx(probe @ np.array(direction), rel=1e-6)
    assert np.abs(measured.response - probe).max() < 1e-6 * np.abs(probe).max()


def test_blob_mobility_is_a_steady_state():
    """The paper's stop, a relative change below 1e-6 from one step to the next, is within 1e-3 of the
    velocity relaxed 100 times longer (1e-6 over 100 ps), and the blob moved a negligible distance."""
    measured = blobMobility((MID, MID, 5.0), (1, 0, 0))
    relaxed = blobMobility((MID, MID, 5.0), (1, 0, 0), interval=200)
    assert measured.relativeChange < 1e-6 and relaxed.relativeChange < 1e-6
    assert relaxed.steps > measured.steps
    assert measured.mobility == pytest.approx(relaxed.mobility, rel=1e-3)
    assert relaxed.maxDisplacement < 1e-3
    # The blob sits on mirror planes x = 8 h and y = 8 h of the grid, so a force along x moves it along x
    # only, up to the symmetry its own displacement breaks.
    assert np.all(np.abs(relaxed.response[1:]) < 1e-6 * relaxed.mobility)


def test_pair_mobility_is_reciprocal():
    """The mobility tensor of a Stokes flow is symmetric: the x velocity of B per unit z force on A equals
    the z velocity of A per unit x force on B, and likewise for equal directions."""
    system, positions = blobs((6.0, MID, 5.0), (10.0, MID, 9.0))
    integrator = channelIntegrator(BLOB_STEP)

    def response(loaded, responding, direction):
        # Relaxed to well below 1e-6 (1e-7 over 100 ps), under a load that moves the blobs by 1e-8 nm.
        return measureMobility(system, positions, [loaded], integrator, direction, load=1e-5,
                               responseNodes=[responding], tolerance=1e-7, interval=200,
                               platform='Reference').response

    aByX, bByX = response(1, 0, (1, 0, 0)), response(0, 1, (1, 0, 0))
    bByZ = response(0, 1, (0, 0, 1))
    assert aByX[0] == pytest.approx(bByX[0], rel=1e-6)
    assert aByX[2] == pytest.approx(bByZ[0], rel=1e-6)
    # ... and the response of the other blob is weaker than a blob's own.
    assert 0 < bByX[0] < blobMobility((6.0, MID, 5.0), (1, 0, 0)).mobility


def test_shell_translation_is_linear_in_the_load():
    small, large = shellMobility('translation', (1, 0, 0)), shellMobility('translation', (1, 0, 0), 10 * SHELL_LOAD)
    assert small.relativeChange < 1e-6 and small.steps < 100000
    assert large.mobility == pytest.approx(small.mobility, rel=1e-6)
    np.testing.assert_allclose(large.response, small.response, rtol=0, atol=1e-6 * small.mobility)
    assert small.maxDisplacement < 1e-2


def test_shell_mobility_is_isotropic_along_the_walls():
    """x and y are equivalent for a sphere mid-channel, up to the grid's and the icosahedron's anisotropy."""
    for kind in ('translation', 'rotation'):
        alongX, alongY = shellMobility(kind, (1, 0, 0)), shellMobility(kind, (0, 1, 0))
        assert alongY.mobility == pytest.approx(alongX.mobility, rel=1e-3)
        # The response is along the load (cross terms at the 1e-3 level of the anisotropy at most).
        assert np.all(np.abs(alongX.response[1:]) < 1e-3 * alongX.mobility)


def test_shell_mobilities_are_those_of_a_sphere_of_about_its_size():
    """The rotational and translational mobilities give hydrodynamic radii (8 pi mu M_rot)^(-1/3) and
    1 / (6 pi mu M_trans) between the shell's radius and one mesh width more (the kernel blurs the surface
    by about h; walls and periodic images slow translation, by tens of % in this small channel)."""
    rotation, translation = shellMobility('rotation', (1, 0, 0)), shellMobility('translation', (1, 0, 0))
    assert rotation.relativeChange < 1e-6
    rotationRadius = (8 * np.pi * WATER_VISCOSITY * rotation.mobility) ** (-1 / 3)
    translationRadius = 1 / (6 * np.pi * WATER_VISCOSITY * translation.mobility)
    assert SHELL.radius < rotationRadius < SHELL.radius + 1.0
    assert SHELL.radius < translationRadius < SHELL.radius + 1.0


def test_trimer_moves_more_easily_along_its_axis():
    """Table 2's trimer (a prolate body of aspect ratio about 0.6) lying along x mid-channel."""
    system = channelSystem()
    trimer = addTrimers(system, (MID, MID, MID), (1, 0, 0))
    integrator = channelIntegrator(0.1)
    nodes, positions = trimer.indices.ravel(), trimer.positions.reshape(-1, 3)
    axial, transverse = (measureMobility(system, positions, nodes, integrator, d, load=1e-3, platform='Reference')
                         for d in ((1, 0, 0), (0, 1, 0)))
    assert axial.mobility > transverse.mobility
    spin = measureMobility(system, positions, nodes, integrator, (0, 0, 1), kind='rotation', load=1e-3,
                           platform='Reference')
    assert spin.mobility > 0 and abs(spin.response[0]) < 1e-6 * spin.mobility
    with pytest.raises(ValueError):
        measureMobility(system, positions, nodes, integrator, (1, 0, 0), kind='rotation')


def test_measurement_leaves_the_system_alone_and_reports_no_steady_state():
    system, positions = blobs((MID, MID, MID))
    with pytest.raises(RuntimeError, match='no steady state'):
        measureMobility(system, positions, [0], channelIntegrator(BLOB_STEP), (1, 0, 0), maxSteps=5, platform='Reference')
    assert system.getNumForces() == 0
    with pytest.raises(ValueError):
        measureMobility(system, positions, [0], channelIntegrator(BLOB_STEP), (1, 0, 0), kind='shear', platform='Reference')


# --- the direct probe: rigid bodies, bead clusters and the step response --------------------------------

from openmmselm.physics.mobility import (SteadyProbe, batchMean, centroidMobility, rigidBasis, rigidBodyMobility,  # noqa: E402
                                         rigidBodyResponse, stepResponse)


def shellProbe(params=SHELL):
    system = channelSystem()
    shell = addShell(system, (MID, MID, MID), params=params)
    return SteadyProbe(system, shell.positions, channelIntegrator(params.stepSize, params.drag), 'Reference'), shell, system


def test_rigid_basis_gives_total_force_and_torque():
    rng = np.random.default_rng(5)
    positions = rng.normal(size=(9, 3))
    forces = rng.normal(size=(9, 3))
    basis = rigidBasis(positions)
    r = positions - positions.mean(axis=0)
    np.testing.assert_allclose(basis.T @ forces.ravel(), np.concatenate([forces.sum(axis=0), np.cross(r, forces).sum(axis=0)]),
                               atol=1e-12)
    motion = np.array([0.1, -0.2, 0.3, 1.0, 2.0, -0.5])
    np.testing.assert_allclose((basis @ motion).reshape(-1, 3), motion[:3] + np.cross(motion[3:], r), atol=1e-14)


def test_rigid_probe_agrees_with_the_appendix_b_protocol_on_a_shell():
    """The level-1 shell of Table 1's bonds: the Appendix B relaxation (bonded, temperature 0) and the rigid-body
    solve from the probe give the same translational and rotational mobilities. The bonds of a triangulated sphere
    (E = 3N - 6) balance any self-equilibrated node forces, so the relaxed bonded shell moves exactly as the rigid
    one in the limit of small loads; the difference is how far the relaxation stopped short: about tolerance x
    tau / (interval dt), 1e-6 x 26 ps / 17.5 ps = 1.5e-6 for translation (compared every 500 steps), and
    1e-6 x tau/dt with the rotational flow's tau ~ 0.5 ps = 15 steps, 1.5e-5, for rotation (compared every step)."""
    probe, shell, _ = shellProbe()
    mobility, iterations = rigidBodyMobility(probe, [shell.indices], columns=(0, 3))
    assert max(iterations.values()) < 50
    translation, rotation = shellMobility('translation', (1, 0, 0)), shellMobility('rotation', (1, 0, 0))
    assert translation.mobility == pytest.approx(mobility[0, 0], rel=1e-5)
    assert rotation.mobility == pytest.approx(mobility[3, 3], rel=1e-4)


def test_softer_bonds_relax_to_the_same_rigid_mobility():
    """With bonds 10 times softer than Table 1's the relaxed shell still moves as the rigid body (the deformation
    under a 1e-3 kJ/mol/nm load is ~1e-8 nm, and the bonds' balance is exact, not a matter of stiffness); only the
    internal relaxation is slower."""
    soft = ShellParameters(radius=1.5, level=1, bondStiffness=5000.0)
    probe, shell, system = shellProbe(soft)
    rigid = rigidBodyResponse(probe, [shell.indices], [[0, 0, 1, 0, 0, 0]]).velocity[0, 2]
    relaxed = measureMobility(system, shell.positions, shell.indices, channelIntegrator(soft.stepSize), (0, 0, 1),
                              load=SHELL_LOAD, interval=500, platform='Reference')
    assert relaxed.mobility == pytest.approx(rigid, rel=1e-5)


def test_rigid_mobility_of_two_bodies_is_symmetric_positive_and_coupled():
    """The 12 x 12 grand mobility of two small shells: symmetric (Lorentz reciprocity) to the CG tolerance, positive
    definite, and the pair response smaller than the self response (in this small periodic box the images' mean
    flow makes it 70% of it)."""
    system = channelSystem()
    first = addShell(system, (5.0, MID, MID), params=SHELL)
    second = addShell(system, (10.0, MID, 9.0), params=SHELL)
    positions = np.vstack([first.positions, second.positions])
    probe = SteadyProbe(system, positions, channelIntegrator(SHELL.stepSize), 'Reference')
    mobility, _ = rigidBodyMobility(probe, [first.indices, second.indices])
    assert np.abs(mobility - mobility.T).max() < 1e-6 * np.abs(mobility).max()
    assert np.all(np.linalg.eigvalsh((mobility + mobility.T) / 2) > 0)
    assert 0 < mobility[6, 0] < mobility[0, 0]


def test_rigid_response_refuses_a_spin_of_collinear_beads():
    system = channelSystem()
    trimer = addTrimers(system, (MID, MID, MID), (1, 0, 0))
    probe = SteadyProbe(system, trimer.positions.reshape(-1, 3), channelIntegrator(0.1), 'Reference')
    with pytest.raises(ValueError, match='cannot exert'):
        rigidBodyResponse(probe, [trimer.indices[0]], [[0, 0, 0, 1, 0, 0]])
    # ... but a tumble is fine, and the rigid trimer is a little slower than the instantly loaded one.
    rigid = rigidBodyResponse(probe, [trimer.indices[0]], [[1, 0, 0, 0, 0, 0]]).velocity[0, 0]
    instant = centroidMobility(probe, [trimer.indices[0]])[0, 0]
    assert 0.97 * instant < rigid < instant


def test_centroid_mobility_is_the_mean_bead_response_and_reciprocal():
    system = channelSystem()
    trimers = addTrimers(system, [(6.0, MID, 5.0), (10.0, MID, 9.0)], [(0, 1, 0), (1, 0, 1)])
    probe = SteadyProbe(system, trimers.positions.reshape(-1, 3), channelIntegrator(0.1), 'Reference')
    mobility = centroidMobility(probe, list(trimers.indices))
    forces = np.zeros((6, 3))
    forces[trimers.indices[1], 2] = 1 / 3
    np.testing.assert_allclose(mobility[:3, 5], probe.velocities(forces)[trimers.indices[0]].mean(axis=0), rtol=1e-14)
    np.testing.assert_allclose(mobility, mobility.T, atol=1e-8 * np.abs(mobility).max())


def test_step_response_of_a_blob():
    """Quasi-steady: a lone particle moves M F per unit time from the first step (chi = M t exactly). Inertial
    fluid: chi(t)/t grows towards M as the steady flow forms, still short of it after 20 ps in this 16 nm channel
    (viscous time H^2/(pi^2 nu) = 26 ps)."""
    system, positions = blobs((MID, MID, MID))
    quasiSteady = channelIntegrator(BLOB_STEP)
    quasiSteady.setFluidScheme('steady-stokes')
    chi = stepResponse(system, positions, [[0]], quasiSteady, (1, 0, 0), 3, platform='Reference')
    M = SteadyProbe(system, positions, quasiSteady, 'Reference').velocities([[1.0, 0, 0]])[0, 0]
    np.testing.assert_allclose(chi[:, 0, 0], M * BLOB_STEP * np.arange(1, 4), rtol=1e-6)
    inertial = stepResponse(system, positions, [[0]], channelIntegrator(BLOB_STEP), (1, 0, 0), 40, platform='Reference')
    M = SteadyProbe(system, positions, channelIntegrator(BLOB_STEP), 'Reference').velocities([[1.0, 0, 0]])[0, 0]
    ratio = inertial[:, 0, 0] / (M * BLOB_STEP * np.arange(1, 41))
    assert np.all(np.diff(ratio) > 0) and 0.2 < ratio[-1] < 0.95


def test_batch_means_of_independent_samples():
    rng = np.random.default_rng(11)
    samples = rng.normal(2.0, 3.0, size=(20000, 2))
    estimate = batchMean(samples, batches=20)
    np.testing.assert_allclose(estimate.value, 2.0, atol=4 * 3.0 / np.sqrt(20000))
    np.testing.assert_allclose(estimate.standardError, 3.0 / np.sqrt(20000), rtol=0.4)
    assert batchMean(samples[:, 0]).batches == 20
