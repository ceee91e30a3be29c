"""Tests of openmmselm.mobility: the Appendix B protocol on blobs, a level-1 shell and a trimer.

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
from openmmselm.mobility import angularVelocity, measureMobility, rotationLoad, translationLoad
from openmmselm.models import WATER_DENSITY, WATER_VISCOSITY, ShellParameters, addShell, addTrimers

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
        measureMobility(system, positions, [0], channelIntegrator(BLOB_STEP), (1, 0, 0), maxSteps=5)
    assert system.getNumForces() == 0
    with pytest.raises(ValueError):
        measureMobility(system, positions, [0], channelIntegrator(BLOB_STEP), (1, 0, 0), kind='shear')
