"""Continuum checks of Sec. 5.5 (Figs. 12 and 15): the plane-averaged (kx = ky = 0) mode of the channel's fluid.

The x-y average U_k of u_x in cell layer k (z = (k + 1/2) h) obeys a closed 1D problem across the channel: the
plugin's face Laplacian restricted to that mode is the tridiagonal matrix L = (1/h^2) tridiag(1, -2, 1) with
-3 in the two wall rows (u odd about each wall: ghost value -u), the pressure does not act on it (periodic in x
and y), and the thermal forcing gives it the variance kT/(rho h^3 Nx Ny) per layer. Hence

Fig. 12 (steady, driven): mu L U = -f, with f_k the x force per volume in layer k, here the beads' number
    density times the per-bead force (stokesChannelFlow, beadForceDensity). The beads' measured speed differs
    from this mean-field flow by their own flow and slip (rodSelfDrift) and by what the rods do to the
    suspension's stress (suspensionViscosityGap).
Fig. 15 (equilibrium, fluid alone): U^{n+1} = A U^n + noise with A the Crank-Nicolson map
    (1 - nu dt L/2)^-1 (1 + nu dt L/2) and stationary covariance C0 I, so
    <U_k^n U_k^{n+s}> = C0 sum_m phi_m(k)^2 g_m^s, g_m = (1 - nu dt lambda_m/2)/(1 + nu dt lambda_m/2), where
    -lambda_m, phi_m are the eigenpairs of L (wallModes, in closed form: the DST-II basis).
    (fluidLayerAutocorrelation.) With the rods, beadFluidLayerAutocorrelation estimates the effect of the beads'
    momentum exchange on the same mode (a two-fluid model, not an identity).

Units: nm, ps, Da, kJ/mol. Only numpy is needed, except by rodSelfDrift (OpenMM and the plugin).
"""
import numpy as np

__all__ = ['channelLaplacian', 'wallModes', 'stokesChannelFlow', 'beadForceDensity', 'readProfileCsv',
           'centreLayers', 'Fig12Comparison', 'fig12Comparison', 'peskin4Weights', 'planeAveragedSelfFlow',
           'rodSelfDrift', 'suspensionViscosityGap', 'crankNicolsonFactors', 'fluidLayerAutocorrelation',
           'layerVariance', 'beadFluidLayerAutocorrelation']


# ----------------------------------------------------------------------------------------------
# The plane-averaged mode's operator
# ----------------------------------------------------------------------------------------------

def channelLaplacian(nz, h=1.0):
    """(nz, nz) matrix of the plugin's face Laplacian for u (or v) on the kx = ky = 0 mode: tridiag(1, -2, 1)/h^2
    with -3/h^2 in the first and last rows (no slip: u odd about the walls at z = 0 and nz h)."""
    L = np.diag(-2.0 * np.ones(nz)) + np.diag(np.ones(nz - 1), 1) + np.diag(np.ones(nz - 1), -1)
    L[0, 0] = L[-1, -1] = -3.0
    return L / h ** 2


def wallModes(nz, h=1.0):
    """(lam, phi): L phi[:, m-1] = -lam[m-1] phi[:, m-1] for m = 1..nz, in closed form:
    lam_m = (4/h^2) sin^2(pi m / (2 nz)), phi_m(k) = sqrt(2/nz) sin(pi m (k + 1/2)/nz) (sqrt(1/nz) for m = nz),
    orthonormal columns."""
    m = np.arange(1, nz + 1)
    k = np.arange(nz)
    lam = 4.0 / h ** 2 * np.sin(np.pi * m / (2.0 * nz)) ** 2
    phi = np.sqrt(2.0 / nz) * np.sin(np.pi * np.outer(k + 0.5, m) / nz)
    phi[:, -1] /= np.sqrt(2.0)
    return lam, phi


def stokesChannelFlow(forceDensity, viscosity, h=1.0):
    """Layer velocities U (nm/ps) of the steady plane-averaged flow: mu L U = -f, f (nz,) in kJ/mol/nm per nm^3."""
    f = np.asarray(forceDensity, dtype=float)
    return np.linalg.solve(-viscosity * channelLaplacian(len(f), h), f)


# ----------------------------------------------------------------------------------------------
# Fig. 12: the mean-field Stokes flow of the measured bead density
# ----------------------------------------------------------------------------------------------

def readProfileCsv(path):
    """The columns of a fig12_*_beads.csv or _centres.csv (z_nm, count, vx_nm_per_ps, vx_sem_nm_per_ps, ...)."""
    return np.genfromtxt(path, delimiter=',', names=True)


def beadForceDensity(counts, numBeads, area, force, h=1.0):
    """Force per volume (kJ/mol/nm^3) in each layer: counts (the frames' bead counts per layer, summed over frames)
    turned into the mean number density counts / frames / (area h), frames = sum(counts)/numBeads, times the per-bead
    force (kJ/mol/nm)."""
    counts = np.asarray(counts, dtype=float)
    frames = counts.sum() / numBeads
    return force * counts / (frames * area * h)


def centreLayers(nz):
    """Indices of the central layer(s): the two either side of the mid-plane for even nz, the middle one for odd."""
    return np.array([nz // 2 - 1, nz // 2]) if nz % 2 == 0 else np.array([nz // 2])


class Fig12Comparison:
    """The measured bead speed against the mean-field Stokes flow of the measured bead density.

    z, predicted, measured, measuredSem: per layer (nm, nm/ps); centrePredicted, centreMeasured, centreSem: the
    means over the central layers (the sem taken as fully correlated between them); ratio = centreMeasured/centrePredicted and its sem; gap = 1 - ratio."""

    def __init__(self, z, predicted, measured, measuredSem, centre):
        self.z, self.predicted, self.measured, self.measuredSem = z, predicted, measured, measuredSem
        self.centrePredicted = float(predicted[centre].mean())
        self.centreMeasured = float(measured[centre].mean())
        # The layers' errors come from the same blocks of one run and are correlated: taken as fully correlated.
        self.centreSem = float(measuredSem[centre].mean())
        self.ratio = self.centreMeasured / self.centrePredicted
        self.ratioSem = self.centreSem / self.centrePredicted
        self.gap = 1.0 - self.ratio

    def summary(self):
        return ('centre: measured %.5g +- %.2g nm/ps, Stokes flow of the bead density %.5g nm/ps: ratio %.4f +- %.4f'
                % (self.centreMeasured, self.centreSem, self.centrePredicted, self.ratio, self.ratioSem))


def fig12Comparison(path, numBeads, area, force, viscosity, h=1.0):
    """Fig12Comparison from a committed fig12_*_beads.csv (or _centres.csv, whose counts are rods: numBeads is then
    the number of rods and force three beads' force)."""
    d = readProfileCsv(path)
    u = stokesChannelFlow(beadForceDensity(d['count'], numBeads, area, force, h), viscosity, h)
    return Fig12Comparison(d['z_nm'], u, d['vx_nm_per_ps'], d['vx_sem_nm_per_ps'], centreLayers(len(u)))


def peskin4Weights(z, nz, h=1.0):
    """(nz,) weights of the 4-point Peskin kernel at the layer centres (k + 1/2) h for a point at z, cut at the walls
    and renormalised to sum 1 (as the plugin's stencils are)."""
    r = np.abs((np.arange(nz) + 0.5) - z / h)
    w = np.where(r < 1, (3 - 2 * r + np.sqrt(np.clip(1 + 4 * r - 4 * r * r, 0, None))) / 8,
                 np.where(r < 2, (5 - 2 * r - np.sqrt(np.clip(-7 + 12 * r - 4 * r * r, 0, None))) / 8, 0.0))
    return w / w.sum()


def planeAveragedSelfFlow(zBeads, force, area, viscosity, nz, h=1.0):
    """The x velocity (nm/ps) that the plane-averaged mode of the beads' own spread forces (force on each bead along
    x, beads at heights zBeads) gives back at each bead through the kernel: the part of a rod's own flow that the
    mean-field flow of the density already holds."""
    W = np.array([peskin4Weights(z, nz, h) for z in zBeads])
    U = stokesChannelFlow(force * W.sum(axis=0) / (area * h), viscosity, h)
    return W @ U


def _trimerPositions(centre, axis, spacing):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return [np.asarray(centre) + s * spacing * axis for s in (-1.0, 0.0, 1.0)]


def rodSelfDrift(params, zCentre=None, numOffsets=4, seed=0):
    """The mean bead x speed (nm/ps) of one rod (three beads, each pushed by params.fieldForce along x) in the
    scene's channel beyond the mean-field flow of its own density: the grand mobility's steady velocity
    (computeSteadyVelocities: the rod's own flow plus the slip F/drag) minus planeAveragedSelfFlow. Averaged over
    the rod along x, y and z (an isotropic rod's average) and over numOffsets random offsets of its centre within a
    cell around (Lx/2, Ly/2, zCentre) (default the mid-plane). Returns (mean, spread over the samples, the slip
    F/drag). params: a rods.RodSceneParameters."""
    import openmm as mm
    from .. import SELMChannelIntegrator
    nx, ny, nz = params.gridSize
    h = params.gridSpacing
    lx, ly, lz = params.channelSize
    zCentre = lz / 2 if zCentre is None else zCentre
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(*params.boxVectors)
    for _ in range(3):
        system.addParticle(params.trimer.beadMass)
    integrator = SELMChannelIntegrator(params.trimer.stepSize, 0.0, tuple(params.gridSize), h, params.fluidDensity,
                                       params.fluidViscosity, params.trimer.drag)
    context = mm.Context(system, integrator, mm.Platform.getPlatformByName('CPU'), {'Threads': '1'})
    F = params.fieldForce
    forces = np.array([[F, 0.0, 0.0]] * 3)
    rng = np.random.default_rng(seed)
    offsets = np.vstack([np.zeros(3), rng.random((numOffsets - 1, 3)) - 0.5]) * h
    samples = []
    for offset in offsets:
        centre = np.array([lx / 2, ly / 2, zCentre]) + offset
        for axis in np.eye(3):
            beads = _trimerPositions(centre, axis, params.trimer.beadSpacing)
            context.setPositions([mm.Vec3(*b) for b in beads])
            v = np.asarray(integrator.computeSteadyVelocities(forces))[:, 0]
            own = planeAveragedSelfFlow([b[2] for b in beads], F, lx * ly, params.fluidViscosity, nz, h)
            samples.append(np.mean(v - own))
    del context
    return float(np.mean(samples)), float(np.std(samples)), F / params.trimer.drag


def suspensionViscosityGap(dense, dilute, selfDrift, slip, densityRatio):
    """The rods' effect on the suspension's stress as a relative viscosity excess g (mu_eff = mu (1 + g)), from the
    dense comparison, and the dilute centre speed it predicts at g densityRatio.

    Model of a central bead's speed: v = (U_MF + d)/(1 + g) + s, where U_MF is the mean-field Stokes flow of the
    bead density at the fluid's viscosity, d = selfDrift - slip the rod's own flow beyond the mean field (it scales
    as 1/mu_eff too) and s = slip = F/drag (independent of the viscosity); g proportional to the rods' number
    density (Einstein-like, mu (1 + k phi)). Returns (g_dense, predicted dilute centre speed, its sem from the dense
    measurement's)."""
    d = selfDrift - slip
    g = (dense.centrePredicted + d) / (dense.centreMeasured - slip) - 1.0
    gSem = (dense.centrePredicted + d) / (dense.centreMeasured - slip) ** 2 * dense.centreSem
    gDilute = g * densityRatio
    predicted = (dilute.centrePredicted + d) / (1.0 + gDilute) + slip
    predictedSem = (dilute.centrePredicted + d) / (1.0 + gDilute) ** 2 * densityRatio * gSem
    return g, predicted, predictedSem


# ----------------------------------------------------------------------------------------------
# Fig. 15: the layer averages' autocorrelation in the fluid alone
# ----------------------------------------------------------------------------------------------

def layerVariance(kT, density, h, nx, ny):
    """kT/(rho h^3 Nx Ny) (nm^2/ps^2): the equilibrium variance of one layer's x-y average of u_x."""
    return kT / (density * h ** 3 * nx * ny)


def crankNicolsonFactors(nz, nu, dt, h=1.0):
    """g_m = (1 - nu dt lam_m/2)/(1 + nu dt lam_m/2), m = 1..nz: the Crank-Nicolson amplification of each wall mode."""
    lam, _ = wallModes(nz, h)
    a = 0.5 * nu * dt * lam
    return (1.0 - a) / (1.0 + a)


def fluidLayerAutocorrelation(nz, nu, dt, steps, h=1.0):
    """(len(steps), nz): C_k(s)/C_k(0) = sum_m phi_m(k)^2 g_m^s of the layer averages of u_x for the fluid alone, at
    lags of `steps` steps (integers >= 0). Multiply by layerVariance for C itself."""
    lam, phi = wallModes(nz, h)
    g = crankNicolsonFactors(nz, nu, dt, h)
    s = np.asarray(steps)
    return (g[None, :] ** s[:, None]) @ (phi ** 2).T


def beadFluidLayerAutocorrelation(beadsPerLayer, beadMass, friction, nx, ny, density, viscosity, lagTimes, h=1.0):
    """(len(lagTimes), nz): C_k(t)/C_k(0) of the layer averages of u_x in a two-fluid model of fluid and beads, in
    continuous time: the layer's fluid (mass M_f = rho h^3 Nx Ny) and its beads (n_k beads of mass m, each held to
    the layer's fluid velocity by the friction zeta) exchange momentum,
        M_f dU_k/dt = mu h Nx Ny h^2 (L U)_k + zeta n_k (V_k - U_k),   m dV_k/dt = -zeta (V_k - U_k) + noise,
    with the equipartition covariance diag(kT/M_f, kT/(m n_k)). Bonds, steric forces, the kernel's spread over
    layers and the frequency dependence of a bead's friction are left out: an estimate of what the rods do to
    Fig. 15, not an identity. The drift matrix D is symmetric in the covariance's metric, so
    C(t) = S^(1/2) expm(S^(-1/2) D S^(1/2) t) S^(1/2) from one symmetric eigendecomposition."""
    n = np.asarray(beadsPerLayer, dtype=float)
    nz = len(n)
    Mf = density * h ** 3 * nx * ny
    nu = viscosity / density
    L = channelLaplacian(nz, h)
    D = np.zeros((2 * nz, 2 * nz))
    D[:nz, :nz] = nu * L - np.diag(friction * n / Mf)
    D[:nz, nz:] = np.diag(friction * n / Mf)
    held = n > 0
    # A layer without beads has no bead velocity to couple (its V is a decoupled placeholder).
    D[nz:, :nz] = np.diag(held * friction / beadMass)
    D[nz:, nz:] = -np.eye(nz) * friction / beadMass
    s = np.r_[np.full(nz, 1.0 / Mf), np.where(held, 1.0 / (beadMass * np.where(held, n, 1.0)), 1.0 / beadMass)]
    root = np.sqrt(s)
    M = (D * root[None, :]) / root[:, None]
    assert np.allclose(M, M.T, rtol=1e-12, atol=1e-12 * np.abs(M).max())
    M = 0.5 * (M + M.T)
    w, Q = np.linalg.eigh(M)
    t = np.asarray(lagTimes, dtype=float)
    # Diagonal of the fluid block of S^(1/2) Q exp(w t) Q^T S^(1/2), divided by its value at t = 0 (= 1/M_f).
    Qf = Q[:nz]
    return np.exp(np.outer(t, w)) @ (Qf ** 2).T
