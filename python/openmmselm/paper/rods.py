"""The scene of Section 5.5 of Wang, Lei & Atzberger (2018), "Collective drift-diffusion of rods": trimer
rods in a slit channel, driven along the channel by a constant force on every bead, run with
SELMChannelIntegrator (hydrodynamic coupling) and with OpenMM's LangevinIntegrator on the very same System
(no hydrodynamics), for the comparison of Figs. 12-16.

    from openmmselm.paper import rods
    scene = rods.buildRodScene(rods.diluteParameters())       # 100 trimers; rods.denseParameters(): 1050
    rods.writeSceneXml(scene, 'scenes/dilute')                # system.xml selm.xml langevin.xml state.xml scene.json
    # then: python3 -m openmmselm.tools.run scenes/dilute/system.xml scenes/dilute/selm.xml scenes/dilute/state.xml ...

Units are OpenMM's: nm, ps, Da, kJ/mol, K (1 kJ/mol/nm^2 = 1 Da/ps^2).

The scene (RodSceneParameters; the numbers are Table 2 in the water reading of docs/paper-notes.md)
    channel      60 x 30 x 20 nm, h = 1 nm: periodic in x (along the channel) and y, no-slip walls at z = 0
                 and z = 20 nm. The periodic box is 60 x 30 x (20 + boxMargin) nm: exactly the grid in x and
                 y, taller than the channel in z so that no force with periodic boundaries reaches a bead's
                 image across the walls (the margin exceeds every cutoff).
    trimers      three beads of 19 200 Da on a line, 1 nm apart, bonds K_short = 24 000 and K_long =
                 6 000 Da/ps^2 (models.TrimerParameters); drag 6 pi mu (5 nm) per bead; water, 298.15 K;
                 dt = 0.1 ps.
    steric       WCA between beads of different trimers, sigma = 1 nm, epsilon = kT: the bead diameter is
                 the bond length, so a trimer is a rod of three touching beads (3 nm by 1 nm) and two rods
                 cannot pass through each other (a bead squeezing between two bonded beads of another rod
                 pays more than 200 kT); epsilon = kT is the usual WCA choice, hard on the thermal scale and
                 soft enough for dt = 0.1 ps (the stiffness 57 eps/sigma^2 at contact gives omega dt = 0.012).
                 A trimer's own three pairs are excluded (its bonds hold it together).
    walls        WCA between every bead and each wall, sigma_w = 1 nm, epsilon = kT, zero beyond
                 2^(1/6) sigma_w: keeps bead centres about 1 nm off the walls, about the radius 1.26 h of
                 the bead's hydrodynamic blob, so that a blob does not sit inside a wall.
    field        a constant force F along +x on every bead (the "electric field" on charged rods),
                 F = kT / sigma = 2.479 kJ/mol/nm: bead Peclet number F sigma / kT = 1, so that the drift
                 stands clear of diffusion in runs of 1e5 steps (Langevin drift M0 F = 2.2e-4 nm/ps, 22 nm in
                 1e4 ps, against sqrt(2 kT M0 1e4 ps) = 2 nm of diffusion), yet the driven flow stays slow
                 (SELM: channel-centre speed about 2e-3 nm/ps dilute, 2e-2 nm/ps dense, Reynolds number
                 below 0.5). The flow spins up over (1 + M_beads/M_fluid) Lz^2/(pi^2 nu), 52 ps dilute and 155 ps
                 dense (the beads' excess mass is 0.27 and 2.8 times the fluid's): record after a few of these.
                 The field is the global parameter 'fieldForce' (kJ/mol/nm); set it to 0 in the
                 Context for the equilibrium runs (Figs. 13-16): under the field the Poiseuille shear of the
                 dense SELM run (wall shear rate about 4e-3/ps against a rotational diffusion of 1e-4/ps or less)
                 aligns the rods, which the isotropy of Fig. 13 must not see.
    Langevin     OpenMM's LangevinIntegrator with friction gamma = 1/(m M0): M0 = 8.78e-5 ps/Da is the
                 free-space mobility of one bead, the steady response M F + F/drag of an isolated bead
                 (freeSpaceBeadMobility: the direct probe SELMChannelIntegrator.computeSteadyVelocities
                 in cubic boxes of 32, 48, 64 nm, averaged over positions in the grid cell, extrapolated in
                 1/L to an unbounded fluid; parallel and perpendicular agree to 0.1%). It equals Stokes
                 1/(6 pi mu a) + 1/drag with a = 1.255 h, the blob radius of docs/paper-notes.md, so gamma = 0.593/ps.
                 A Langevin bead therefore drifts and diffuses as an isolated SELM bead far from walls would.
                 Matching beads does not match rods: the three blobs of a trimer overlap (1 nm apart, radius
                 1.26 nm), so a SELM trimer is more mobile than the 3 m gamma of a Langevin one
                 (mobility.centroidMobility measures it).

Force groups: 0 bonds, 1 WCA between trimers, 2 walls, 3 field (Context.getState(groups={g})).
"""
import functools
import json
import os
from dataclasses import asdict, dataclass, field, replace
from typing import NamedTuple

import numpy as np
import openmm as mm
import openmm.unit as unit

from ..physics import models
from ..physics.constants import BOLTZMANN
from ..physics.hydrodynamics import extrapolateInverseSize
from ..physics.models import TrimerParameters

__all__ = ['KT_298', 'RodSceneParameters', 'RodScene', 'diluteParameters', 'denseParameters',
           'placeTrimers', 'buildRodSystem', 'buildSELMIntegrator', 'buildLangevinIntegrator',
           'buildRodScene', 'sceneObjects', 'writeSceneXml', 'readSceneMetadata', 'trimersFromSystem', 'channelHeightFromSystem',
           'freeSpaceBeadMobility', 'langevinFriction', 'wcaEnergy', 'wallEnergy', 'idealRodCentreDensity',
           'idealRodOrderParameters', 'idealPairAngleDensity',
           'FORCE_GROUPS', 'SCENE_FILES']

#: kT at 298.15 K in kJ/mol (OpenMM's gas constant).
KT_298 = BOLTZMANN * 298.15

#: Force group of each force of the scene.
FORCE_GROUPS = {'TrimerBonds': 0, 'TrimerWCA': 1, 'ChannelWalls': 2, 'DrivingField': 3}

#: The files writeSceneXml writes into a scene directory.
SCENE_FILES = ('system.xml', 'selm.xml', 'langevin.xml', 'state.xml', 'scene.json')

WCA_CUTOFF_FACTOR = 2 ** (1 / 6)


@dataclass(frozen=True)
class RodSceneParameters:
    """Everything that defines a rod scene (units nm, ps, Da, kJ/mol, K); the defaults are the dilute scene.

    gridSize:        (Nx, Ny, Nz) cells; channel Nx h x Ny h x Nz h, walls at z = 0 and Nz h
    gridSpacing:     h (nm)
    numTrimers:      how many rods (Sec. 5.5: 100 dilute, 1050 dense)
    trimer:          bead mass, spacing, bond stiffnesses, drag, step, temperature (models.TrimerParameters)
    fluidDensity:    rho (Da/nm^3), water 602.2
    fluidViscosity:  mu (Da/(nm ps)), water 602.2
    wcaSigma:        sigma of the WCA between beads of different trimers (nm)
    wcaEpsilon:      its epsilon (kJ/mol)
    wallSigma:       sigma of the bead-wall WCA (nm), the distance measured from the wall plane
    wallEpsilon:     its epsilon (kJ/mol)
    fieldForce:      the constant force along +x on every bead (kJ/mol/nm)
    boxMargin:       the periodic box is Nz h + boxMargin tall (nm); must exceed the WCA cutoff
    placementSeed:   seed of the random placement and of the initial Maxwell velocities
    integratorSeed:  random number seed of both integrators
    beadMobility:    free-space bead mobility M0 (ps/Da) for the Langevin friction; None: measured by
                     freeSpaceBeadMobility for this fluid, drag and spacing
    """
    gridSize: tuple = (60, 30, 20)
    gridSpacing: float = 1.0
    numTrimers: int = 100
    trimer: TrimerParameters = field(default_factory=TrimerParameters)
    fluidDensity: float = models.WATER_DENSITY
    fluidViscosity: float = models.WATER_VISCOSITY
    wcaSigma: float = 1.0
    wcaEpsilon: float = KT_298
    wallSigma: float = 1.0
    wallEpsilon: float = KT_298
    fieldForce: float = KT_298 / 1.0
    boxMargin: float = 2.0
    placementSeed: int = 2018
    integratorSeed: int = 55
    beadMobility: float = None

    @property
    def channelSize(self):
        """(Lx, Ly, Lz) of the channel (nm)."""
        return tuple(n * self.gridSpacing for n in self.gridSize)

    @property
    def wcaCutoff(self):
        """2^(1/6) sigma (nm): the WCA is zero beyond it."""
        return WCA_CUTOFF_FACTOR * self.wcaSigma

    @property
    def wallCutoff(self):
        """2^(1/6) sigma_w (nm): the wall force is zero farther from a wall."""
        return WCA_CUTOFF_FACTOR * self.wallSigma

    @property
    def boxVectors(self):
        lx, ly, lz = self.channelSize
        return mm.Vec3(lx, 0, 0), mm.Vec3(0, ly, 0), mm.Vec3(0, 0, lz + self.boxMargin)


def diluteParameters(**overrides):
    """Sec. 5.5's dilute suspension: 100 trimers in the 60 x 30 x 20 nm channel (RodSceneParameters defaults)."""
    return replace(RodSceneParameters(), **overrides)


def denseParameters(**overrides):
    """Sec. 5.5's dense suspension: 1050 trimers in the 60 x 30 x 20 nm channel."""
    return replace(RodSceneParameters(numTrimers=1050), **overrides)


class RodScene(NamedTuple):
    """A built scene.

    params:     the RodSceneParameters
    system:     the OpenMM System (bonds, WCA, walls, field)
    trimers:    (n, 3) particle indices, end-middle-end: trimer i is beads 3i, 3i+1, 3i+2
    positions:  (3n, 3) initial bead positions (nm)
    velocities: (3n, 3) initial bead velocities (nm/ps), Maxwell at the temperature
    selm:       the SELMChannelIntegrator
    langevin:   the matched openmm.LangevinIntegrator
    """
    params: RodSceneParameters
    system: mm.System
    trimers: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    selm: object
    langevin: mm.LangevinIntegrator


# ----------------------------------------------------------------------------------------------
# Placement
# ----------------------------------------------------------------------------------------------

def placeTrimers(params, rng=None, maxAttempts=200000):
    """Random non-overlapping trimers: returns (centres (n, 3), unit directions (n, 3)) in nm.

    Random sequential insertion: a candidate has a uniform centre in the channel and an isotropic
    direction (a normalised Gaussian vector), and is kept when every bead is at least 2^(1/6) sigma_w
    from both walls and at least 2^(1/6) sigma from every bead of the trimers kept so far (minimum image
    in x and y). Both WCA energies are then zero at the start. Accepting uniform candidates that do not
    overlap samples positions and orientations uniformly over the allowed ones, which is the equilibrium
    of hard rods at low density (near the walls rods lying parallel to them are favoured, as they must be).
    Raises RuntimeError if maxAttempts candidates do not suffice.
    """
    rng = np.random.default_rng(params.placementSeed) if rng is None else rng
    lx, ly, lz = params.channelSize
    s = params.trimer.beadSpacing
    zLow, zHigh = params.wallCutoff, lz - params.wallCutoff
    if zHigh - zLow < 0:
        raise ValueError('placeTrimers: the channel (%g nm) is too narrow for the wall WCA' % lz)
    period = np.array([lx, ly])
    minDistance2 = params.wcaCutoff ** 2
    beads = np.empty((0, 3))
    centres, directions = [], []
    attempts = 0
    while len(centres) < params.numTrimers:
        attempts += 1
        if attempts > maxAttempts:
            raise RuntimeError('placeTrimers: placed only %d of %d trimers in %d attempts'
                               % (len(centres), params.numTrimers, maxAttempts))
        centre = rng.random(3) * np.array([lx, ly, lz])
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        candidate = centre + s * np.outer([-1.0, 0.0, 1.0], direction)
        if candidate[:, 2].min() < zLow or candidate[:, 2].max() > zHigh:
            continue
        if len(beads):
            d = beads[None, :, :] - candidate[:, None, :]
            d[..., :2] -= period * np.round(d[..., :2] / period)
            if np.min(np.einsum('ijk,ijk->ij', d, d)) < minDistance2:
                continue
        centres.append(centre)
        directions.append(direction)
        beads = np.vstack([beads, candidate])
    return np.array(centres).reshape(-1, 3), np.array(directions).reshape(-1, 3)


# ----------------------------------------------------------------------------------------------
# System and integrators
# ----------------------------------------------------------------------------------------------

#: Energy of the WCA between two beads at distance r (CustomNonbondedForce, cutoff 2^(1/6) wcaSigma).
WCA_EXPRESSION = '4*wcaEpsilon*((wcaSigma/r)^12 - (wcaSigma/r)^6) + wcaEpsilon'

#: Energy of a bead at height z between the walls z = 0 and z = channelHeight: one WCA term per wall, each
#: switched on by step() within wallCutoff = 2^(1/6) wallSigma of its wall (where it goes to zero smoothly).
#: Written out in full (OpenMM expressions have no user-defined functions).
WALL_EXPRESSION = (
    'step(wallCutoff - z)*(4*wallEpsilon*((wallSigma/z)^12 - (wallSigma/z)^6) + wallEpsilon)'
    ' + step(wallCutoff - (channelHeight - z))*(4*wallEpsilon*((wallSigma/(channelHeight - z))^12'
    ' - (wallSigma/(channelHeight - z))^6) + wallEpsilon)')

#: Energy of a bead in the driving field: a constant force fieldForce along +x (unwrapped x).
FIELD_EXPRESSION = '-fieldForce*x'


def buildRodSystem(params, centres=None, directions=None):
    """The System of a rod scene and the initial bead positions.

    centres, directions: (n, 3) trimer placement; default placeTrimers(params).
    Returns (system, trimers (n, 3) particle indices, positions (3n, 3) nm). The forces, each named and in
    its group of FORCE_GROUPS: HarmonicBondForce 'TrimerBonds' (models.addTrimers), CustomNonbondedForce
    'TrimerWCA' (CutoffPeriodic at 2^(1/6) sigma, a trimer's own pairs excluded), CustomExternalForce
    'ChannelWalls' and CustomExternalForce 'DrivingField' (global parameter fieldForce).
    """
    if params.boxMargin <= max(params.wcaCutoff, params.wallCutoff):
        raise ValueError('buildRodSystem: boxMargin %g nm must exceed the WCA cutoff %g nm, or beads would see '
                         'images across the walls' % (params.boxMargin, params.wcaCutoff))
    if centres is None:
        centres, directions = placeTrimers(params)
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(*params.boxVectors)
    trimers = models.addTrimers(system, centres, directions, params.trimer)
    trimers.bondForce.setName('TrimerBonds')

    wca = mm.CustomNonbondedForce(WCA_EXPRESSION)
    wca.setName('TrimerWCA')
    wca.addGlobalParameter('wcaSigma', params.wcaSigma)
    wca.addGlobalParameter('wcaEpsilon', params.wcaEpsilon)
    wca.setNonbondedMethod(mm.CustomNonbondedForce.CutoffPeriodic)
    # The cutoff is where the shifted WCA reaches zero with zero slope: nothing is truncated.
    wca.setCutoffDistance(params.wcaCutoff)
    wca.setUseSwitchingFunction(False)
    wca.setUseLongRangeCorrection(False)
    for _ in range(system.getNumParticles()):
        wca.addParticle([])
    for a, b, c in trimers.indices:
        # The bonds hold a trimer together; its own beads (1 nm apart, closer than sigma) must not repel.
        for i, j in ((a, b), (b, c), (a, c)):
            wca.addExclusion(int(i), int(j))
    system.addForce(wca)

    walls = mm.CustomExternalForce(WALL_EXPRESSION)
    walls.setName('ChannelWalls')
    for name, value in (('wallSigma', params.wallSigma), ('wallEpsilon', params.wallEpsilon),
                        ('wallCutoff', params.wallCutoff), ('channelHeight', params.channelSize[2])):
        walls.addGlobalParameter(name, value)
    fieldForce = mm.CustomExternalForce(FIELD_EXPRESSION)
    fieldForce.setName('DrivingField')
    fieldForce.addGlobalParameter('fieldForce', params.fieldForce)
    for index in range(system.getNumParticles()):
        walls.addParticle(index, [])
        fieldForce.addParticle(index, [])
    system.addForce(walls)
    system.addForce(fieldForce)

    for force in system.getForces():
        force.setForceGroup(FORCE_GROUPS[force.getName()])
    return system, trimers.indices, trimers.positions.reshape(-1, 3)


def buildSELMIntegrator(params):
    """The SELMChannelIntegrator of the scene: Table 2's step, temperature and drag on the channel grid,
    default schemes (Crank-Nicolson fluid, midpoint exchange), seeded with params.integratorSeed."""
    from .. import SELMChannelIntegrator
    integrator = SELMChannelIntegrator(
        stepSize=params.trimer.stepSize, temperature=params.trimer.temperature, gridSize=tuple(params.gridSize),
        gridSpacing=params.gridSpacing, fluidDensity=params.fluidDensity, fluidViscosity=params.fluidViscosity,
        drag=params.trimer.drag)
    integrator.setRandomNumberSeed(params.integratorSeed)
    return integrator


def langevinFriction(params):
    """gamma = 1/(m M0) (1/ps): the friction at which a Langevin bead has the free-space mobility M0 of a SELM bead."""
    mobility = params.beadMobility
    if mobility is None:
        mobility = freeSpaceBeadMobility(params.fluidViscosity, params.trimer.drag, params.gridSpacing)
    return 1.0 / (params.trimer.beadMass * mobility)


def buildLangevinIntegrator(params):
    """OpenMM's LangevinIntegrator at the scene's temperature and step with the matched friction
    (langevinFriction), seeded with params.integratorSeed.

    Why LangevinIntegrator (leapfrog) and not LangevinMiddleIntegrator: its State velocity is
    (X^n - X^{n-1})/dt exactly, the step-averaged velocity that SELMChannelIntegrator reports through
    getStepAveragedVelocities, so the recorder stores the same quantity for both."""
    integrator = mm.LangevinIntegrator(params.trimer.temperature, langevinFriction(params), params.trimer.stepSize)
    integrator.setRandomNumberSeed(params.integratorSeed)
    return integrator


def maxwellVelocities(params, numParticles, rng=None):
    """Bead velocities (nm/ps), (numParticles, 3), Gaussian with variance kT/m per component."""
    rng = np.random.default_rng(params.placementSeed + 1) if rng is None else rng
    kT = BOLTZMANN * params.trimer.temperature
    return rng.normal(scale=np.sqrt(kT / params.trimer.beadMass), size=(numParticles, 3))


def buildRodScene(params=None):
    """Build the System, the initial positions and velocities and both integrators: a RodScene."""
    params = diluteParameters() if params is None else params
    system, trimers, positions = buildRodSystem(params)
    velocities = maxwellVelocities(params, len(positions))
    return RodScene(params, system, trimers, positions, velocities, buildSELMIntegrator(params),
                    buildLangevinIntegrator(params))


def sceneState(scene):
    """An OpenMM State holding the scene's positions, velocities, box and parameters (made in a throw-away
    Reference Context, so no fluid is drawn)."""
    context = mm.Context(scene.system, mm.VerletIntegrator(scene.params.trimer.stepSize),
                         mm.Platform.getPlatformByName('Reference'))
    context.setPositions(scene.positions)
    context.setVelocities(scene.velocities)
    return context.getState(getPositions=True, getVelocities=True, getParameters=True)


def sceneObjects(density='dilute', integrator='selm', **overrides):
    """A builder for openmmselm.sweep: {'system', 'integrator', 'state'} of the dilute or dense scene with
    RodSceneParameters overrides (gridSize as a list is taken as the tuple), integrator 'selm' or 'langevin'."""
    if density not in ('dilute', 'dense') or integrator not in ('selm', 'langevin'):
        raise ValueError("sceneObjects: density must be 'dilute' or 'dense' and integrator 'selm' or 'langevin', not %r, %r"
                         % (density, integrator))
    overrides = {k: tuple(v) if isinstance(v, list) else v for k, v in overrides.items()}
    scene = buildRodScene((diluteParameters if density == 'dilute' else denseParameters)(**overrides))
    return {'system': scene.system, 'integrator': scene.selm if integrator == 'selm' else scene.langevin,
            'state': sceneState(scene)}


def writeSceneXml(scene, directory):
    """Write system.xml, selm.xml, langevin.xml, state.xml and scene.json (the parameters, the trimer
    indices and the run conventions) into directory; returns {file name: path}."""
    os.makedirs(directory, exist_ok=True)
    paths = {name: os.path.join(directory, name) for name in SCENE_FILES}
    objects = {'system.xml': scene.system, 'selm.xml': scene.selm, 'langevin.xml': scene.langevin,
               'state.xml': sceneState(scene)}
    for name, obj in objects.items():
        with open(paths[name], 'w') as f:
            f.write(mm.XmlSerializer.serialize(obj))
    meta = sceneMetadata(scene)
    with open(paths['scene.json'], 'w') as f:
        json.dump(meta, f, indent=1)
    return paths


def sceneMetadata(scene):
    """A JSON-ready dict: the parameters, the derived numbers and the trimer indices."""
    params = asdict(scene.params)
    return {'parameters': params, 'channelSize': list(scene.params.channelSize),
            'wcaCutoff': scene.params.wcaCutoff, 'wallCutoff': scene.params.wallCutoff,
            'langevinFriction': scene.langevin.getFriction().value_in_unit(unit.picosecond ** -1),
            'beadMobility': 1.0 / (scene.params.trimer.beadMass
                                   * scene.langevin.getFriction().value_in_unit(unit.picosecond ** -1)),
            'forceGroups': FORCE_GROUPS, 'trimers': np.asarray(scene.trimers).tolist()}


def readSceneMetadata(path):
    """The dict of scene.json (path: the file or its directory), trimers as an (n, 3) int array."""
    if os.path.isdir(path):
        path = os.path.join(path, 'scene.json')
    with open(path) as f:
        meta = json.load(f)
    meta['trimers'] = np.asarray(meta['trimers'], dtype=int).reshape(-1, 3)
    return meta


def trimersFromSystem(system):
    """(n, 3) end-middle-end bead indices of the trimers of a rod-scene System, from its 'TrimerBonds'
    force: each trimer's longest bond joins its two ends, and its middle bead is the one bonded to both."""
    bonds = _forceNamed(system, 'TrimerBonds')
    partners = {}
    ends = []
    for n in range(bonds.getNumBonds()):
        i, j, length, _ = bonds.getBondParameters(n)
        partners.setdefault(i, set()).add(j)
        partners.setdefault(j, set()).add(i)
        ends.append((length.value_in_unit(unit.nanometer), i, j))
    longest = max(e[0] for e in ends)
    trimers = []
    for length, i, j in ends:
        if np.isclose(length, longest):
            middle = (partners[i] & partners[j]).pop()
            trimers.append((i, middle, j))
    return np.array(sorted(trimers), dtype=int).reshape(-1, 3)


def channelHeightFromSystem(system):
    """Lz (nm) of a rod-scene System: the 'channelHeight' parameter of its 'ChannelWalls' force."""
    walls = _forceNamed(system, 'ChannelWalls')
    for n in range(walls.getNumGlobalParameters()):
        if walls.getGlobalParameterName(n) == 'channelHeight':
            return float(walls.getGlobalParameterDefaultValue(n))
    raise ValueError('the ChannelWalls force has no channelHeight parameter')


def _forceNamed(system, name):
    for force in system.getForces():
        if force.getName() == name:
            return force
    raise ValueError('the System has no force named %r (is it a rod scene?)' % name)


# ----------------------------------------------------------------------------------------------
# Reference energies (numpy), for tests
# ----------------------------------------------------------------------------------------------

def wcaEnergy(r, sigma, epsilon):
    """WCA pair energy (kJ/mol) at distances r (nm): 4 eps ((s/r)^12 - (s/r)^6) + eps for r < 2^(1/6) s, else 0."""
    r = np.asarray(r, dtype=float)
    with np.errstate(divide='ignore', over='ignore'):
        e = 4 * epsilon * ((sigma / r) ** 12 - (sigma / r) ** 6) + epsilon
    return np.where(r < WCA_CUTOFF_FACTOR * sigma, e, 0.0)


def wallEnergy(z, params):
    """Wall energy (kJ/mol) of beads at heights z (nm): the WCA of each wall at its distance."""
    z = np.asarray(z, dtype=float)
    return wcaEnergy(z, params.wallSigma, params.wallEpsilon) + \
        wcaEnergy(params.channelSize[2] - z, params.wallSigma, params.wallEpsilon)


def _idealRodWeights(z, cosines, params):
    """exp(-U/kT) of a rigid rod (beads at -s, 0, s along its axis) with its centre at heights z and its axis at the
    polar cosines, in the walls' WCA alone: shape (len(z), len(cosines))."""
    kT = BOLTZMANN * params.trimer.temperature
    s = params.trimer.beadSpacing
    z = np.asarray(z, dtype=float)[:, None]
    lz = params.channelSize[2]
    # A bead at or beyond a wall has infinite energy: clip its distance to 0.2 sigma_w, where exp(-U/kT) underflows.
    floor = 0.2 * params.wallSigma
    energy = sum(wallEnergy(np.clip(z + i * s * np.asarray(cosines)[None, :], floor, lz - floor), params) for i in (-1, 0, 1))
    return np.exp(-energy / kT)


def idealRodCentreDensity(z, params, nAngles=400):
    """The equilibrium density (1/nm) of the centres of non-interacting rigid rods across the channel: the wall WCA of
    the three beads, Boltzmann-weighted and averaged over isotropic axes, normalised over [0, Lz]. The scene's rods
    also repel each other and their bonds flex (by 0.01-0.02 nm); at the dilute density (100 rods in 36 000 nm^3)
    those change the profile by the second virial term, a few percent. Beads keep about 1 nm off each wall; a rod
    lying flat keeps its centre there too, one standing up 2 nm off, so the density rises over the first 2 nm."""
    lz = params.channelSize[2]
    cosines, weights = _cosineQuadrature(nAngles)
    grid = np.linspace(0.0, lz, 4001)
    norm = np.trapz(_idealRodWeights(grid, cosines, params) @ weights, grid)
    return (_idealRodWeights(z, cosines, params) @ weights) / norm


def _cosineQuadrature(n):
    """Gauss-Legendre nodes and weights on cos(theta) in [0, 1] (the weights sum to 1)."""
    nodes, weights = np.polynomial.legendre.leggauss(n)
    return 0.5 * (nodes + 1), 0.5 * weights


def idealRodOrderParameters(params, degrees=(2, 4, 6), nAngles=400, nHeights=4001):
    """<P_l(cos theta)> over the whole channel of non-interacting rigid rods (theta their axis' angle to the walls'
    normal): near the walls rods lie flat, so <P_2> < 0. For independent rods with azimuthally uniform axes the
    addition theorem gives the pair-angle density (1/2) sin(gamma) sum_l (2l + 1) <P_l>^2 P_l(cos gamma) (l even,
    <P_0> = 1): isotropic up to (1/2) sin(gamma) 5 <P_2>^2 P_2(cos gamma)."""
    from numpy.polynomial import legendre
    lz = params.channelSize[2]
    cosines, quadrature = _cosineQuadrature(nAngles)
    grid = np.linspace(0.0, lz, nHeights)
    weights = np.trapz(_idealRodWeights(grid, cosines, params), grid, axis=0) * quadrature
    weights /= weights.sum()
    return {l: float(np.sum(weights * legendre.legval(cosines, [0] * l + [1]))) for l in degrees}


def idealPairAngleDensity(gamma, params):
    """The pair-angle density (1/rad) of independent ideal rods in the channel (idealRodOrderParameters)."""
    from numpy.polynomial import legendre
    order = idealRodOrderParameters(params)
    x = np.cos(np.asarray(gamma, dtype=float))
    series = 1 + sum((2 * l + 1) * value ** 2 * legendre.legval(x, [0] * l + [1]) for l, value in order.items())
    return 0.5 * np.sin(gamma) * series


# ----------------------------------------------------------------------------------------------
# Free-space mobilities from the direct probe
# ----------------------------------------------------------------------------------------------

def _probeContext(boxSize, numParticles, viscosity, drag, spacing, mass=19200.0):
    from .. import SELMChannelIntegrator
    n = int(round(boxSize / spacing))
    system = mm.System()
    system.setDefaultPeriodicBoxVectors(mm.Vec3(n * spacing, 0, 0), mm.Vec3(0, n * spacing, 0),
                                        mm.Vec3(0, 0, n * spacing))
    for _ in range(numParticles):
        system.addParticle(mass)
    # Temperature 0: the probe is deterministic; density and step do not enter the steady response.
    integrator = SELMChannelIntegrator(0.1, 0.0, (n, n, n), spacing, models.WATER_DENSITY, viscosity, drag)
    return mm.Context(system, integrator, mm.Platform.getPlatformByName('Reference')), integrator, n * spacing


def _extrapolate(boxSizes, values):
    """The 1/L -> 0 value of a quadratic in 1/L through the values at boxSizes (Hasimoto's and the walls'
    leading corrections are both O(a/L))."""
    return extrapolateInverseSize(boxSizes, values, powers=(1, 2))[0]


@functools.lru_cache(maxsize=None)
def freeSpaceBeadMobility(viscosity=models.WATER_VISCOSITY, drag=TrimerParameters().drag, spacing=1.0,
                          boxSizes=(32, 48, 64), numOffsets=8, detail=False):
    """Free-space mobility M0 (ps/Da) of one bead: the steady velocity per unit force, M F + F/drag.

    One bead in a cubic box of side L, the channel's walls at z = 0 and L, at the centre plus numOffsets
    random offsets inside a grid cell (the blob's response depends slightly on where it sits on the grid),
    probed with computeSteadyVelocities along x (parallel to the walls) and along z. Both are corrected
    for the walls and the periodic images by extrapolating a quadratic in 1/L through boxSizes to 1/L = 0.
    Returns M0, the mean of the two; with detail, (M0, parallel, perpendicular, {L: (parallel, perpendicular)}).
    For water, 6 pi mu (5 nm) and h = 1 nm: M0 = 8.78e-5 ps/Da (parallel 8.788e-5, perpendicular 8.778e-5),
    i.e. 1/(6 pi mu a) + 1/drag with a = 1.255 h.
    """
    offsets = np.vstack([np.zeros(3), np.random.default_rng(0).random((numOffsets, 3))])
    table = {}
    for L in boxSizes:
        context, integrator, side = _probeContext(L, 1, viscosity, drag, spacing)
        parallel, perpendicular = [], []
        for offset in offsets:
            context.setPositions([mm.Vec3(*(side / 2 + (offset - 0.5) * spacing))])
            parallel.append(integrator.computeSteadyVelocities(np.array([[1.0, 0, 0]]))[0, 0])
            perpendicular.append(integrator.computeSteadyVelocities(np.array([[0, 0, 1.0]]))[0, 2])
        table[L] = (float(np.mean(parallel)), float(np.mean(perpendicular)))
    parallel = _extrapolate(boxSizes, [table[L][0] for L in boxSizes])
    perpendicular = _extrapolate(boxSizes, [table[L][1] for L in boxSizes])
    mobility = 0.5 * (parallel + perpendicular)
    return (mobility, parallel, perpendicular, table) if detail else mobility

