"""Pressure- and wall-driven flow (setFluidBodyForce, setWallVelocities) and the wall shear stress (getWallShearStress),
on Reference and CPU in every fluid scheme. The discrete identities hold to round-off: the steady profiles, the
start-up's mode sum, the stress as the viscous flux of the scheme's time level, the momentum balance with particles
at every step. The statistics (fixed seeds, batch-mean standard errors, 4 of them allowed): the fluctuations about
the mean flow are those at rest, and the stress's variance at rest is the one derived in docs/validation.md."""
import numpy as np
import openmm as mm
import openmm.unit as unit
import pytest

import openmmselm
from conftest import trappedSystem, waterIntegrator

RHO = MU = 602.2
KT = unit.MOLAR_GAS_CONSTANT_R.value_in_unit(unit.kilojoule_per_mole / unit.kelvin) * 298.15
FLUID_SCHEMES = ('crank-nicolson', 'euler-maruyama', 'steady-stokes')


# ---- the discrete mean column, written out independently of the plugin ----------------------------------------------

def laplacian(nz, h):
    """Lf on the mean column of u (or v): the second difference with the odd reflection at both walls."""
    A = -2.0 * np.eye(nz) + np.eye(nz, k=1) + np.eye(nz, k=-1)
    A[0, 0] = A[-1, -1] = -3.0
    return A / h**2


def forcing(nz, h, f, lower, upper):
    """c = f + mu b: the body force, and the moving walls' ghost values 2U - u in the wall rows."""
    c = np.full(nz, float(f))
    c[0] += 2 * MU * lower / h**2
    c[-1] += 2 * MU * upper / h**2
    return c


def steadyColumn(nz, h, f=0.0, lower=0.0, upper=0.0):
    return np.linalg.solve(-MU * laplacian(nz, h), forcing(nz, h, f, lower, upper))


def startUp(scheme, steps, nz, h, dt, f=0.0, lower=0.0, upper=0.0):
    """The mean column after `steps` steps from rest: the mode sum u_s - sum_m r_m^n (e_m . u_s) e_m of the scheme's
    amplification factors r_m in the eigenbasis of -Lf (DST-II)."""
    lam, e = np.linalg.eigh(-laplacian(nz, h))
    x = MU / RHO * dt * lam
    r = {'crank-nicolson': (1 - x / 2) / (1 + x / 2), 'euler-maruyama': 1 - x, 'steady-stokes': 0 * x}[scheme]
    us = steadyColumn(nz, h, f, lower, upper)
    return us - e @ (r**steps * (e.T @ us))


def wallStressCovariance(scheme, nz, h, dt, area, kT=KT):
    """The covariance of (tau_lower, tau_upper) of one component at rest (docs/validation.md): the lever-weighted
    momentum change of the mean column's DST modes, 2 kT mu h/(A dt) sum_m q_m q_m' lambda_m/(1 +- nu dt lambda_m/2)
    (Crank-Nicolson +, Euler-Maruyama -, none in the quasi-steady scheme), and the uniform stress, 2 kT mu/(A H dt),
    on the lower wall with the opposite sign."""
    lam, e = np.linalg.eigh(-laplacian(nz, h))
    z = (np.arange(nz) + 0.5) * h
    q = [e.T @ (1 - z / (nz * h)), e.T @ (z / (nz * h))]
    x = MU / RHO * dt * lam
    if scheme == 'steady-stokes':
        g = 0 * lam
    else:
        g = lam / (1 + x / 2) if scheme == 'crank-nicolson' else lam / (1 - x / 2)
    uniform = np.array([[1.0, -1.0], [-1.0, 1.0]]) / (nz * h * h)
    return 2 * kT * MU * h / (area * dt) * (np.array([[np.sum(a * b * g) for b in q] for a in q]) + uniform)


def test_the_written_out_columns_are_the_closed_forms():
    """The discrete Poiseuille profile is the parabola plus f h^2/(8 mu), the Couette one the line (both to round-off);
    -Lf's eigenvalues are the DST-II symbol (4/h^2) sin^2(m pi/(2 Nz)); the stress at rest tends to the stochastic
    stress of the wall point, 4 kT mu/(A h dt), as dt -> 0."""
    nz, h, f = 20, 0.5, 3.0
    z, H = (np.arange(nz) + 0.5) * h, nz * h
    assert np.max(np.abs(steadyColumn(nz, h, f=f) - f / (2 * MU) * (z * (H - z) + h**2 / 4))) < 1e-13 * f * H**2 / MU
    assert np.max(np.abs(steadyColumn(nz, h, lower=0.3, upper=-0.7) - (0.3 - z / H))) < 1e-13
    lam = np.linalg.eigvalsh(-laplacian(nz, h))
    assert np.allclose(lam, np.sort(4 / h**2 * np.sin(np.arange(1, nz + 1) * np.pi / (2 * nz))**2), rtol=1e-12)
    for scheme in ('crank-nicolson', 'euler-maruyama'):
        C = wallStressCovariance(scheme, nz, h, 1e-9, 7.0)
        assert C[0, 0] == pytest.approx(4 * KT * MU / (7.0 * h * 1e-9), rel=1e-6)


# ---- channels ---------------------------------------------------------------------------------------------------

def emptyChannel(grid, h):
    """A channel with one fixed particle (mass 0: neither coupled nor moved), so that the fluid runs alone."""
    nx, ny, nz = grid
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(nx * h, 0, 0), mm.Vec3(0, ny * h, 0), mm.Vec3(0, 0, nz * h))
    system.addParticle(0.0)
    return system, [mm.Vec3(0.5 * nx * h, 0.5 * ny * h, 0.5 * nz * h)]


def channel(platform, scheme, grid=(4, 4, 8), h=1.0, dt=0.5, temperature=0.0, forcing='spectral', seed=5, particles=None):
    system, positions = particles if particles else emptyChannel(grid, h)
    integrator = waterIntegrator(grid=grid, h=h, dt=dt, temperature=temperature)
    integrator.setFluidScheme(scheme)
    integrator.setThermalForcing(forcing)
    integrator.setRandomNumberSeed(seed)
    integrator.setExchangeTolerance(1e-12)
    integrator.setDeterministicTransforms(True)  # the CPU platform's plans without timing them: quick to make
    context = mm.Context(system, integrator, platform)
    context.setPositions(positions)
    return integrator, context


def fluid(integrator):
    return [np.asarray(a) for a in integrator.getFluidVelocity()]


def meanColumns(integrator):
    u, v, w = fluid(integrator)
    return u.mean(axis=(0, 1)), v.mean(axis=(0, 1)), u, v, w


def stepDt(scheme):
    return 0.15 if scheme == 'euler-maruyama' else 0.5  # Euler-Maruyama: nu dt/h^2 <= 1/6


# ---- the API ------------------------------------------------------------------------------------------------------

def test_setters_take_vectors_and_quantities_and_refuse_a_z_component_or_a_non_finite_value():
    integrator = waterIntegrator()
    assert integrator.getFluidBodyForce() == mm.Vec3(0, 0, 0) * unit.kilojoule_per_mole / unit.nanometer**4
    integrator.setFluidBodyForce((2.0, -1.0, 0.0))
    assert integrator.getFluidBodyForce().value_in_unit(unit.kilojoule_per_mole / unit.nanometer**4) == mm.Vec3(2, -1, 0)
    integrator.setFluidBodyForce(mm.Vec3(1e-3, 0, 0) * unit.kilojoule_per_mole / unit.angstrom**4)
    assert integrator.getFluidBodyForce().value_in_unit(unit.kilojoule_per_mole / unit.nanometer**4)[0] == pytest.approx(10.0)
    integrator.setWallVelocities(mm.Vec3(0.1, 0, 0) * unit.nanometer / unit.picosecond, np.array([0.0, -2.0, 0.0]))
    lower, upper = integrator.getWallVelocities()
    assert lower.value_in_unit(unit.nanometer / unit.picosecond) == mm.Vec3(0.1, 0, 0)
    assert upper.value_in_unit(unit.nanometer / unit.picosecond) == mm.Vec3(0, -2, 0)
    with pytest.raises(openmmselm.SELMError, match=r'fluidBodyForce = \(1, 0, 3\) kJ/mol/nm\^4 is not allowed; its z component must be 0'):
        integrator.setFluidBodyForce((1, 0, 3))
    with pytest.raises(openmmselm.SELMError, match=r'upperWallVelocity = \(nan, 0, 0\) nm/ps is not allowed; its components must be finite'):
        integrator.setWallVelocities((0, 0, 0), (float('nan'), 0, 0))
    with pytest.raises(openmmselm.SELMError, match=r'lowerWallVelocity = .* its z component must be 0 \(a wall moves in its own plane\)'):
        integrator.setWallVelocities((0, 0, 1), (0, 0, 0))
    with pytest.raises(openmmselm.SELMError, match='is not a 3-vector'):
        integrator.setFluidBodyForce((1, 2))
    lower, upper = integrator.getWallVelocities()
    assert upper.value_in_unit(unit.nanometer / unit.picosecond) == mm.Vec3(0, -2, 0)  # a refused call changes nothing
    with pytest.raises(openmmselm.SELMError, match='not bound to a Context'):
        integrator.getWallShearStress()


def test_the_flow_is_serialized_and_a_version_2_file_reads_at_rest():
    integrator = waterIntegrator()
    integrator.setFluidBodyForce((2.5, -1.0, 0.0))
    integrator.setWallVelocities((0.125, 0, 0), (0, 0.5, 0))
    xml = mm.XmlSerializer.serialize(integrator)
    assert 'version="3"' in xml
    copy = mm.XmlSerializer.deserialize(xml)
    assert copy.getFluidBodyForce() == integrator.getFluidBodyForce()
    assert copy.getWallVelocities() == integrator.getWallVelocities()
    import re
    old = re.sub(r' (fluidBodyForce|lowerWallVelocity|upperWallVelocity)[XY]="[^"]*"', '', xml).replace('version="3"', 'version="2"')
    assert 'WallVelocity' not in old
    copy = mm.XmlSerializer.deserialize(old)
    assert copy.getFluidBodyForce() == mm.Vec3(0, 0, 0) * unit.kilojoule_per_mole / unit.nanometer**4
    with pytest.raises(Exception, match='fluidBodyForceX'):
        mm.XmlSerializer.deserialize(xml.replace('fluidBodyForceX="2.5"', 'fluidBodyForceX="2.5x"'))


def test_a_checkpoint_carries_the_flow_into_the_integrator_and_continues_bit_for_bit(platform):
    integrator, context = channel(platform, 'crank-nicolson', temperature=298.15)
    integrator.setFluidBodyForce((3.0, 0.0, 0.0))
    integrator.setWallVelocities((0, 0.05, 0), (0, -0.05, 0))
    integrator.step(3)
    checkpoint = context.createCheckpoint()
    integrator.step(4)
    expected, stress = fluid(integrator), integrator.getWallShearStress()
    other, otherContext = channel(platform, 'crank-nicolson', temperature=298.15, seed=99)
    otherContext.loadCheckpoint(checkpoint)
    assert other.getFluidBodyForce() == integrator.getFluidBodyForce()
    assert other.getWallVelocities() == integrator.getWallVelocities()
    assert np.all(other.getWallShearStress() == 0)  # the last step was the other Context's
    other.step(4)
    for a, b in zip(fluid(other), expected):
        assert np.array_equal(a, b)
    assert np.array_equal(other.getWallShearStress(), stress)


# ---- steady profiles and start-up -----------------------------------------------------------------------------------

FLOWS = {'poiseuille': dict(f=4.0), 'couette': dict(lower=0.02, upper=-0.06), 'both': dict(f=-2.0, lower=0.05, upper=0.01)}


def setFlow(integrator, f=0.0, lower=0.0, upper=0.0, along=0):
    e = np.eye(3)[along]
    integrator.setFluidBodyForce(tuple(f * e))
    integrator.setWallVelocities(tuple(lower * e), tuple(upper * e))


@pytest.mark.parametrize('scheme', FLUID_SCHEMES)
@pytest.mark.parametrize('flow', list(FLOWS))
def test_the_start_up_from_rest_is_the_schemes_mode_sum_and_ends_in_the_discrete_steady_profile(platform, scheme, flow):
    """Set on a bound integrator at kT = 0, the flow (along y: the other component stays 0) starts from rest; the
    mean column after n steps is the mode sum of the scheme's amplification factors (the quasi-steady scheme: the
    steady profile at once) to round-off, every column the same, w = 0; the steady profile itself (set, then stepped)
    stays to round-off."""
    grid, h = (4, 4, 8), 1.0
    dt = stepDt(scheme)
    integrator, context = channel(platform, scheme, grid=grid, h=h, dt=dt)
    setFlow(integrator, along=1, **FLOWS[flow])
    us = steadyColumn(grid[2], h, **FLOWS[flow])
    scale = np.max(np.abs(us))
    taken = 0
    for n in (1, 2, 7):
        integrator.step(n - taken)
        taken = n
        ubar, vbar, u, v, w = meanColumns(integrator)
        assert np.max(np.abs(vbar - startUp(scheme, n, grid[2], h, dt, **FLOWS[flow]))) < 1e-12 * scale, n
        assert np.max(np.abs(v - vbar)) < 1e-13 * scale and np.max(np.abs(u)) < 1e-13 * scale and np.max(np.abs(w)) < 1e-13 * scale
    if scheme != 'steady-stokes':
        column = np.broadcast_to(us, grid).copy()
        integrator.setFluidVelocity(0 * column, column, np.zeros((grid[0], grid[1], grid[2] - 1)))
        integrator.step(5)
        assert np.max(np.abs(meanColumns(integrator)[1] - us)) < 1e-12 * scale


def test_poiseuille_at_nz_20_is_the_continuum_parabola_within_one_percent():
    """The discrete steady profile (one quasi-steady step at kT = 0) differs from f z (H - z)/(2 mu) by f h^2/(8 mu),
    about 1/Nz^2 of the peak: 0.25% at Nz = 20."""
    grid, h, f = (4, 4, 20), 1.0, 2.0
    integrator, context = channel(mm.Platform.getPlatformByName('Reference'), 'steady-stokes', grid=grid, h=h)
    setFlow(integrator, f=f)
    integrator.step(1)
    ubar = meanColumns(integrator)[0]
    z, H = (np.arange(grid[2]) + 0.5) * h, grid[2] * h
    parabola = f * z * (H - z) / (2 * MU)
    error = np.max(np.abs(ubar - parabola)) / np.max(parabola)
    assert error == pytest.approx(h**2 / 4 / np.max(z * (H - z)), rel=1e-9) and error < 0.01


# ---- the wall shear stress: exact --------------------------------------------------------------------------------

@pytest.mark.parametrize('scheme', FLUID_SCHEMES)
def test_the_stress_is_the_viscous_flux_at_the_schemes_time_level_and_balances_the_steady_flow(platform, scheme):
    """kT = 0, the flow starting from rest: at every step the stress on each wall is 2 mu (u_wall_level - U)/h of the
    scheme's time level (Crank-Nicolson: the step's average; Euler-Maruyama: the start; quasi-steady: its flow), to
    round-off; at steady state it is f H/2 +- mu (U_upper - U_lower)/H; zero before the first step."""
    grid, h = (4, 4, 8), 1.0
    dt = stepDt(scheme)
    f, lower, upper = 3.0, 0.04, -0.02
    integrator, context = channel(platform, scheme, grid=grid, h=h, dt=dt)
    assert np.all(integrator.getWallShearStress() == 0)
    integrator.setFluidBodyForce((0, f, 0))
    integrator.setWallVelocities((lower, 0, 0), (upper, 0, 0))
    H = grid[2] * h
    steady = np.array([[MU * (upper - lower) / H, f * H / 2, 0], [-MU * (upper - lower) / H, f * H / 2, 0]])
    before = np.stack(meanColumns(integrator)[:2])
    for n in range(6):
        integrator.step(1)
        after = np.stack(meanColumns(integrator)[:2])
        level = {'crank-nicolson': (before + after) / 2, 'euler-maruyama': before, 'steady-stokes': after}[scheme]
        walls = np.array([[lower, 0], [upper, 0]])
        viscous = np.array([2 * MU * (level[:, 0] - walls[0]) / h, 2 * MU * (level[:, -1] - walls[1]) / h])
        stress = integrator.getWallShearStress()
        assert np.max(np.abs(stress[:, :2] - viscous)) < 1e-11 * np.max(np.abs(steady)), n
        assert np.all(stress[:, 2] == 0)
        before = after
    column = steadyColumn(grid[2], h, lower=lower, upper=upper)
    if scheme != 'steady-stokes':
        integrator.setFluidVelocity(np.broadcast_to(column, grid).copy(), np.broadcast_to(steadyColumn(grid[2], h, f=f), grid).copy(),
                                    np.zeros((grid[0], grid[1], grid[2] - 1)))
        integrator.step(1)
    assert np.max(np.abs(integrator.getWallShearStress() - steady)) < 1e-11 * np.max(np.abs(steady))


@pytest.mark.parametrize('scheme,forcing', [('crank-nicolson', 'spectral'), ('crank-nicolson', 'stochastic-stress'),
                                            ('euler-maruyama', 'spectral'), ('steady-stokes', 'stochastic-stress')])
def test_with_particles_the_total_momentum_balance_holds_to_round_off_at_every_step(platform, scheme, forcing):
    """Trapped particles, thermal noise and both flows: the change of the total momentum (fluid rho h^3 sum u and
    particles m v) over each step is dt (sum F + f V) - dt A (tau_lower + tau_upper), x and y, to round-off; the
    quasi-steady scheme has no momentum and balances at each step: A (tau_lower + tau_upper) = f V + sum F."""
    grid, h = (8, 8, 6), 1.0
    dt = stepDt(scheme)
    particles = trappedSystem(grid=grid, h=h)
    integrator, context = channel(platform, scheme, grid=grid, h=h, dt=dt, temperature=298.15, forcing=forcing, particles=particles)
    integrator.setFluidBodyForce((2.0, -1.0, 0))
    integrator.setWallVelocities((0.05, 0, 0), (-0.03, 0.02, 0))
    masses = np.array([particles[0].getParticleMass(i).value_in_unit(unit.dalton) for i in range(particles[0].getNumParticles())])
    area, volume = grid[0] * grid[1] * h**2, grid[0] * grid[1] * grid[2] * h**3
    force = np.array([2.0, -1.0])

    def momentum():
        state = context.getState(getVelocities=True, getForces=True)
        u, v, w = fluid(integrator)
        velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        forces = state.getForces(asNumpy=True).value_in_unit(unit.kilojoule_per_mole / unit.nanometer)
        fluidP = RHO * h**3 * np.array([u.sum(), v.sum()])
        particleP = (masses[:, None] * velocities).sum(axis=0)[:2]
        scale = RHO * h**3 * (np.abs(u).sum() + np.abs(v).sum()) + np.sum(masses[:, None] * np.abs(velocities))
        return fluidP + particleP, forces.sum(axis=0)[:2], scale

    integrator.step(2)
    for n in range(5):
        P, F, scale = momentum()
        integrator.step(1)
        tau = integrator.getWallShearStress()[:, :2].sum(axis=0)
        if scheme == 'steady-stokes':
            assert np.max(np.abs(area * tau - force * volume - F)) < 1e-11 * (np.max(np.abs(area * tau)) + np.max(np.abs(F)))
        else:
            after = momentum()
            assert np.max(np.abs(after[0] - P - dt * (F + force * volume) + dt * area * tau)) < 1e-12 * scale, n


# ---- statistics ---------------------------------------------------------------------------------------------------

def batchStandardError(samples, batches=40):
    """The mean of samples (first axis: time) and its standard error from batch means."""
    samples = np.asarray(samples)
    n = len(samples) // batches * batches
    means = samples[:n].reshape(batches, -1, *samples.shape[1:]).mean(axis=1)
    return samples[:n].mean(axis=0), means.std(axis=0, ddof=1) / np.sqrt(batches)


@pytest.mark.parametrize('scheme,forcing', [('crank-nicolson', 'spectral'), ('crank-nicolson', 'stochastic-stress'),
                                            ('euler-maruyama', 'spectral'), ('steady-stokes', 'stochastic-stress')])
def test_with_noise_the_flow_is_the_run_at_rest_plus_the_start_up(scheme, forcing):
    """The dynamics of the fluid is linear: the same seed with and without both flows at 298 K gives fields that
    differ by the deterministic start-up from rest (the mode sum), to round-off of the flow, at every step: the
    fluctuations about the flow are those at rest, sample by sample."""
    grid, h = (4, 4, 8), 1.0
    dt = stepDt(scheme)
    runs = []
    for flow in (dict(), dict(f=30.0, lower=0.2, upper=-0.1)):
        integrator, context = channel(mm.Platform.getPlatformByName('Reference'), scheme, grid=grid, h=h, dt=dt, temperature=298.15,
                                      forcing=forcing, seed=21)
        setFlow(integrator, along=0, **flow)
        integrator.step(9)
        runs.append(fluid(integrator))
    startup = startUp(scheme, 9, grid[2], h, dt, f=30.0, lower=0.2, upper=-0.1)
    scale = np.max(np.abs(startup))
    assert np.max(np.abs(runs[1][0] - runs[0][0] - startup)) < 1e-11 * scale
    for c in (1, 2):
        assert np.max(np.abs(runs[1][c] - runs[0][c])) < 1e-11 * scale
    assert np.max(np.abs(runs[0][0])) > 0.1 * scale  # the noise is not small beside the flow


def test_fluctuations_about_the_mean_flow_keep_the_equilibrium_covariance():
    """Crank-Nicolson at 298 K with both flows (Reference; the linear dynamics makes the flow a shift): the fluid's
    kinetic energy less the mean profile's, per divergence-free mode, is kT/2 within 4 standard errors (SE 0.1%),
    and the slab means of u - u_s and v - v_s have the variance kT/(rho h^3 Nx Ny) at rest at every level (SE 1.7% to 3.4%).
    nu dt/h^2 = 0.25 leaves the slow modes correlated over ~15 steps: 40 batch means of 250 steps."""
    grid, h, steps = (4, 4, 8), 1.0, 10000
    integrator, context = channel(mm.Platform.getPlatformByName('Reference'), 'crank-nicolson', grid=grid, h=h, dt=0.25, temperature=298.15, seed=11)
    f, lower, upper = 200.0, 3.0, -2.0
    integrator.setFluidBodyForce((f, 0, 0))
    integrator.setWallVelocities((0, lower, 0), (0, upper, 0))
    us, vs = steadyColumn(grid[2], h, f=f), steadyColumn(grid[2], h, lower=lower, upper=upper)
    dof = integrator.getFluidDegreesOfFreedom()
    energy, slabs = [], []
    integrator.step(200)
    for _ in range(steps):
        integrator.step(1)
        u, v, w = fluid(integrator)
        du, dv = u - us, v - vs
        energy.append(0.5 * RHO * h**3 * (np.sum(du**2) + np.sum(dv**2) + np.sum(w**2)) / dof)
        slabs.append(np.concatenate([du.mean(axis=(0, 1)), dv.mean(axis=(0, 1))])**2)
    mean, se = batchStandardError(energy)
    assert abs(mean - KT / 2) < 4 * se and se < 0.002 * KT / 2
    # The mean flow's energy is some 800 times the fluctuations': a mean off by 0.3% would shift the first by 4 SE.
    assert 0.5 * RHO * h**3 * np.sum(us**2 + vs**2) * grid[0] * grid[1] > 500 * KT / 2 * dof
    variance, seVariance = batchStandardError(slabs)
    expected = KT / (RHO * h**3 * grid[0] * grid[1])
    assert np.all(np.abs(variance - expected) < 4 * seVariance) and np.all(seVariance < 0.035 * expected)


@pytest.mark.parametrize('forcing', ['spectral', 'stochastic-stress'])
@pytest.mark.parametrize('scheme', FLUID_SCHEMES)
def test_the_stress_at_rest_has_the_variance_derived_for_the_discretisation(scheme, forcing):
    """At rest, 298 K, Nz = 4 (where the uniform stress is 1/8 of the variance): the covariance of (tau_lower,
    tau_upper) of x and y over 20000 steps matches wallStressCovariance within 4 standard errors (SE ~0.7%, 40 batch
    means), and differs from the dt -> 0 limit and from the same without the uniform stress by more than 8 SE;
    the mean is 0 within 4 SE."""
    grid, h, steps = (4, 4, 4), 1.0, 20000
    dt = stepDt(scheme)
    integrator, context = channel(mm.Platform.getPlatformByName('Reference'), scheme, grid=grid, h=h, dt=dt, temperature=298.15, forcing=forcing, seed=3)
    area = grid[0] * grid[1] * h**2
    samples = []
    integrator.step(200)  # Euler-Maruyama's stationary state is not the exact equilibrium the fluid is drawn from
    for _ in range(steps):
        integrator.step(1)
        samples.append(integrator.getWallShearStress()[:, :2])
    samples = np.array(samples)
    mean, seMean = batchStandardError(samples)
    assert np.all(np.abs(mean) < 4 * seMean)
    products = np.stack([samples[:, 0] ** 2, samples[:, 1] ** 2, samples[:, 0] * samples[:, 1]], axis=1)  # (step, 3, xy)
    covariance, se = batchStandardError(products.reshape(steps, -1))
    # x and y are independent with the same covariance: pool them.
    covariance, se = covariance.reshape(3, 2).mean(axis=1), np.sqrt((se.reshape(3, 2)**2).sum(axis=1)) / 2
    C = wallStressCovariance(scheme, grid[2], h, dt, area)
    expected = np.array([C[0, 0], C[1, 1], C[0, 1]])
    assert np.all(np.abs(covariance - expected) < 4 * se), (covariance, expected, se)
    assert se[0] < 0.02 * C[0, 0]
    uniform = 2 * KT * MU / (area * grid[2] * h * dt)
    assert abs(covariance[0] - (C[0, 0] - uniform)) > 8 * se[0]
    if scheme != 'steady-stokes':
        limit = wallStressCovariance(scheme, grid[2], h, 1e-9 * dt, area)[0, 0] * 1e-9
        assert abs(covariance[0] - limit) > 8 * se[0]


@pytest.mark.parametrize('scheme', FLUID_SCHEMES)
def test_cpu_follows_reference_with_flows_and_particles(scheme):
    """The same seed on both host platforms: trajectory, fluid and wall stress agree to round-off (CPU: threads and
    patient FFTW plans)."""
    runs = []
    for name in ('Reference', 'CPU'):
        integrator, context = channel(mm.Platform.getPlatformByName(name), scheme, grid=(8, 8, 6), dt=stepDt(scheme), temperature=298.15,
                                      particles=trappedSystem(grid=(8, 8, 6)))
        integrator.setFluidBodyForce((2.0, -1.0, 0))
        integrator.setWallVelocities((0.05, 0, 0), (-0.03, 0.02, 0))
        integrator.step(20)
        positions = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        runs.append((positions, *fluid(integrator), integrator.getWallShearStress()))
    for a, b in zip(*runs):
        assert np.max(np.abs(a - b)) <= 1e-11 * np.max(np.abs(b))
