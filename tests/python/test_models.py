"""Tests of openmmselm.physics.models: the shell (icosphere) and trimer builders of Section 5 and their defaults."""
import numpy as np
import openmm as mm
import pytest

from openmmselm.physics.constants import BOLTZMANN
from openmmselm.physics.models import (WATER_DENSITY, WATER_VISCOSITY, ShellParameters, TrimerParameters, addShell,
                                       addTrimers, icosahedron, icosphere, shellGeometry, trimerGeometry)


def test_boltzmann_constant_is_openmms():
    """physics.constants holds the molar gas constant without importing OpenMM: it must be OpenMM's, to the bit."""
    assert BOLTZMANN == mm.unit.MOLAR_GAS_CONSTANT_R.value_in_unit(mm.unit.kilojoule_per_mole / mm.unit.kelvin)


def periodicSystem(box=(30.0, 30.0, 30.0)):
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(box[0], 0, 0), mm.Vec3(0, box[1], 0), mm.Vec3(0, 0, box[2]))
    return system


def bondEnergy(system, positions):
    """Potential energy (kJ/mol) of `system` at `positions` (nm), on the Reference platform."""
    context = mm.Context(system, mm.VerletIntegrator(0.001), mm.Platform.getPlatformByName('Reference'))
    context.setPositions(positions)
    return context.getState(getEnergy=True).getPotentialEnergy().value_in_unit(mm.unit.kilojoule_per_mole)


def rotationAbout(axis, angle):
    """Rodrigues' rotation matrix."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


@pytest.mark.parametrize('level', range(5))
def test_icosphere_counts_and_unit_radius(level):
    sphere = icosphere(level)
    assert len(sphere.vertices) == 10 * 4 ** level + 2
    assert len(sphere.edges) == 30 * 4 ** level
    assert len(sphere.triangles) == 20 * 4 ** level
    np.testing.assert_allclose(np.linalg.norm(sphere.vertices, axis=1), 1, rtol=0, atol=1e-14)
    # A closed triangulated sphere: Euler characteristic V - E + F = 2, every edge shared by two triangles.
    assert len(sphere.vertices) - len(sphere.edges) + len(sphere.triangles) == 2
    assert len(np.unique(sphere.edges, axis=0)) == len(sphere.edges)
    sides = np.sort(np.vstack([sphere.triangles[:, [0, 1]], sphere.triangles[:, [1, 2]],
                               sphere.triangles[:, [2, 0]]]), axis=1)
    _, uses = np.unique(sides, axis=0, return_counts=True)
    assert np.all(uses == 2)


def test_icosahedron_is_regular():
    vertices, edges, _ = icosahedron()
    lengths = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    # Edge of the icosahedron inscribed in the unit sphere: 4 / sqrt(10 + 2 sqrt 5).
    np.testing.assert_allclose(lengths, 4 / np.sqrt(10 + 2 * np.sqrt(5)), rtol=1e-14)
    assert np.all(np.bincount(edges.ravel()) == 5)


def test_level_four_bonds_are_about_half_a_mesh_width():
    """Section 5: the refinement makes the bonds about half the grid size (h = 1 nm) on the r = 5 nm shell."""
    positions, edges = shellGeometry((0, 0, 0))
    lengths = np.linalg.norm(positions[edges[:, 0]] - positions[edges[:, 1]], axis=1)
    assert 0.3 < lengths.min() and lengths.max() < 0.5


def test_sphere_nodes_lie_on_the_sphere():
    center = np.array([15.0, 14.0, 13.0])
    positions, _ = shellGeometry(center, radius=3.5, level=3)
    np.testing.assert_allclose(np.linalg.norm(positions - center, axis=1), 3.5, rtol=1e-14)
    np.testing.assert_allclose(positions.mean(axis=0), center, atol=1e-12)


def test_ellipsoid_nodes_lie_on_the_rotated_ellipsoid():
    center = np.array([10.0, 12.0, 15.0])
    semiAxes = np.array([5.0, 2.5, 2.0])
    rotation = rotationAbout((1, 2, 3), 0.7)
    positions, _ = shellGeometry(center, semiAxes=semiAxes, level=2, orientation=rotation)
    body = (positions - center) @ rotation          # body coordinates: rotation^T (x - center)
    np.testing.assert_allclose(np.sum((body / semiAxes) ** 2, axis=1), 1, rtol=1e-13)
    # The extent along each rotated body axis reaches its semi-axis (the icosahedron has vertices near the poles).
    assert np.all(np.abs(body).max(axis=0) <= semiAxes * (1 + 1e-13))
    assert np.all(np.abs(body).max(axis=0) > 0.95 * semiAxes)


@pytest.mark.parametrize('geometry', [dict(radius=5.0, level=4),
                                      dict(semiAxes=(5.0, 2.5, 2.5), level=3, orientation=rotationAbout((0, 1, 1), 1.1))])
def test_shell_starts_at_zero_bond_energy(geometry):
    system = periodicSystem()
    shell = addShell(system, (15.0, 15.0, 15.0), **geometry)
    level = geometry['level']
    assert system.getNumParticles() == len(shell.indices) == 10 * 4 ** level + 2
    assert shell.bondForce.getNumBonds() == len(shell.bonds) == 30 * 4 ** level
    assert shell.bondForce.usesPeriodicBoundaryConditions()
    for n in (0, len(shell.bonds) - 1):
        i, j, length, stiffness = shell.bondForce.getBondParameters(n)
        assert (i, j) == tuple(shell.bonds[n])
        assert length.value_in_unit(mm.unit.nanometer) == shell.restLengths[n]
        assert shell.restLengths[n] == pytest.approx(np.linalg.norm(shell.positions[i] - shell.positions[j]), rel=1e-14)
        assert stiffness.value_in_unit(stiffness.unit) == ShellParameters().bondStiffness
    assert all(system.getParticleMass(int(i)).value_in_unit(mm.unit.dalton) == 192.0 for i in shell.indices)
    # Rest lengths are the initial distances: zero energy up to round-off (the bond energy scale is K h^2 ~ 5e4).
    assert abs(bondEnergy(system, shell.positions)) < 1e-15 * ShellParameters().bondStiffness * len(shell.bonds)
    # ... and a rigid rotation and translation of the shell keeps it there.
    moved = (shell.positions - 15.0) @ rotationAbout((1, -1, 2), 0.4).T + 15.3
    assert abs(bondEnergy(system, moved)) < 1e-12 * ShellParameters().bondStiffness * len(shell.bonds)


def test_shells_share_a_given_bond_force_and_number_their_nodes_after_existing_particles():
    system = periodicSystem()
    system.addParticle(1.0)
    bonds = mm.HarmonicBondForce()
    system.addForce(bonds)
    first = addShell(system, (10, 10, 10), radius=2.0, level=1, bondForce=bonds)
    second = addShell(system, (20, 20, 20), radius=2.0, level=0, bondForce=bonds)
    assert system.getNumForces() == 1
    assert bonds.getNumBonds() == 120 + 30
    np.testing.assert_array_equal(first.indices, np.arange(1, 43))
    np.testing.assert_array_equal(second.indices, np.arange(43, 55))
    assert second.bonds.min() == 43


def test_shell_across_the_periodic_boundary_has_zero_bond_energy():
    system = periodicSystem((10.0, 10.0, 20.0))
    shell = addShell(system, (0.5, 9.8, 10.0), radius=2.0, level=2)
    wrapped = shell.positions % np.array([10.0, 10.0, 20.0])
    assert abs(bondEnergy(system, wrapped)) < 1e-9


def test_shell_geometry_arguments_are_checked():
    system = periodicSystem()
    with pytest.raises(ValueError):
        addShell(system, (0, 0, 0), radius=1.0, semiAxes=(1, 1, 1))
    with pytest.raises(ValueError):
        addShell(system, (0, 0, 0), semiAxes=(1, 0, 1))
    with pytest.raises(ValueError):
        addShell(system, (0, 0, 0), orientation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError):
        icosphere(-1)
    with pytest.raises(ValueError):
        addShell(system, (0, 0, 0), params=ShellParameters(nodeMass=0.0))
    assert system.getNumParticles() == 0


def test_trimer_geometry_and_bonds():
    system = periodicSystem((20.0, 20.0, 60.0))
    centers = np.array([[5.0, 5.0, 10.0], [12.0, 6.0, 30.0], [3.0, 15.0, 50.0]])
    directions = np.array([[1.0, 0.0, 0.0], [0.0, 3.0, 4.0], [1.0, 1.0, 1.0]])
    trimers = addTrimers(system, centers, directions)
    p = TrimerParameters()
    assert trimers.indices.shape == (3, 3) and trimers.positions.shape == (3, 3, 3)
    assert system.getNumParticles() == 9 and trimers.bondForce.getNumBonds() == 9
    np.testing.assert_array_equal(trimers.indices.ravel(), np.arange(9))
    ends, middles = trimers.positions[:, [0, 2]], trimers.positions[:, 1]
    np.testing.assert_allclose(middles, centers)
    for n in range(3):
        axis = directions[n] / np.linalg.norm(directions[n])
        np.testing.assert_allclose(ends[n, 1] - middles[n], p.beadSpacing * axis, atol=1e-14)
        np.testing.assert_allclose(middles[n] - ends[n, 0], p.beadSpacing * axis, atol=1e-14)
    bonds = {tuple(trimers.bondForce.getBondParameters(n)[:2]): trimers.bondForce.getBondParameters(n)[2:]
             for n in range(9)}
    for a, b, c in trimers.indices:
        assert [x.value_in_unit(x.unit) for x in bonds[(a, b)]] == [p.beadSpacing, p.shortBondStiffness]
        assert [x.value_in_unit(x.unit) for x in bonds[(b, c)]] == [p.beadSpacing, p.shortBondStiffness]
        assert [x.value_in_unit(x.unit) for x in bonds[(a, c)]] == [2 * p.beadSpacing, p.longBondStiffness]
    assert all(system.getParticleMass(i).value_in_unit(mm.unit.dalton) == 19200.0 for i in range(9))
    assert abs(bondEnergy(system, trimers.positions.reshape(-1, 3))) < 1e-20


def test_trimer_arguments_are_checked():
    np.testing.assert_allclose(trimerGeometry((1, 2, 3), (0, 0, 2))[0], [[1, 2, 2], [1, 2, 3], [1, 2, 4]])
    with pytest.raises(ValueError):
        trimerGeometry((1, 2, 3), (0, 0, 0))
    with pytest.raises(ValueError):
        trimerGeometry([(1, 2, 3), (4, 5, 6)], (0, 0, 1))
    with pytest.raises(ValueError):
        addTrimers(periodicSystem(), (1, 2, 3), (1, 0, 0), params=TrimerParameters(beadMass=0.0))


def test_defaults_are_the_water_reading_of_tables_1_and_2():
    """docs/paper-notes.md: Tables 1 and 2 with their 'ns' read as ps; the fluid is water."""
    assert WATER_DENSITY == 602.2 and WATER_VISCOSITY == 602.2
    shell = ShellParameters()
    assert (shell.radius, shell.level, shell.nodeMass, shell.bondStiffness, shell.stepSize) == (5.0, 4, 192.0, 50000.0, 0.035)
    # Upsilon = 6 pi mu (5 nm) for water, which Table 1 prints as 5.676e7 u/ns.
    assert shell.drag == pytest.approx(6 * np.pi * 602.2 * 5.0, rel=1e-15)
    assert shell.drag == pytest.approx(5.676e4, rel=1e-4)
    trimer = TrimerParameters()
    assert (trimer.beadMass, trimer.shortBondStiffness, trimer.longBondStiffness) == (19200.0, 24000.0, 6000.0)
    assert (trimer.beadSpacing, trimer.stepSize, trimer.temperature) == (1.0, 0.1, 298.15)
    assert trimer.drag == pytest.approx(5.676e4, rel=1e-4)
    # docs/paper-notes.md's checks of the reading: Upsilon dt/m about 0.3 for trimer beads and 10 for shell nodes,
    # and rigid bonds, sqrt(kT/K) of 0.007-0.02 nm.
    assert trimer.drag * trimer.stepSize / trimer.beadMass == pytest.approx(0.3, abs=0.01)
    assert shell.drag * shell.stepSize / shell.nodeMass == pytest.approx(10, rel=0.05)
    kT = 0.0083144626 * trimer.temperature
    for stiffness in (shell.bondStiffness, trimer.shortBondStiffness, trimer.longBondStiffness):
        assert 0.007 < np.sqrt(kT / stiffness) < 0.021


def test_channel_system_and_water_integrator_match():
    """channelSystem's box is the integrator's channel, so a Context accepts the pair."""
    from openmmselm.physics.models import channelSystem, waterIntegrator
    system = channelSystem((12, 10, 8), gridSpacing=0.5)
    box = system.getDefaultPeriodicBoxVectors()
    assert [box[i][i].value_in_unit(mm.unit.nanometer) for i in range(3)] == [6.0, 5.0, 4.0]
    system.addParticle(100.0)
    integrator = waterIntegrator((12, 10, 8), 0.1, 1e4, temperature=0, gridSpacing=0.5)
    assert integrator.getFluidDensity().value_in_unit(integrator.getFluidDensity().unit) == pytest.approx(WATER_DENSITY)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference'))
    context.setPositions([[3.0, 2.5, 2.0]])
    integrator.step(2)
