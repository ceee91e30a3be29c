"""Sec. 5.3: the trimer (Table 2) as a reduced model of a prolate ellipsoid; its equivalent aspect ratio from
Perrin's Eq. (60) (the paper finds p = c/a = 0.6).

The trimer is Table 2's (water reading of docs/paper-notes.md): three beads 1 nm apart on a line, each
coupled with the drag 6 pi mu (5 nm), h = 1 nm. Its unbounded mobilities come from channels of growing
size (openmmselm.physics.mobility.unboundedRigidMobility: exact lateral image correction, walls extrapolated in
1/H), for two readings of "the trimer's mobility":
  rigid:   the trimer held straight (a rigid body of three beads; what the Appendix B protocol reaches for the
           axial and transverse loads once the bonds have relaxed),
  instant: the mean bead velocity under a force split equally over the beads, before the shape relaxes
           (openmmselm.physics.mobility.centroidMobility; the mobility behind the short-time diffusivity).
A single bead's hydrodynamic radius is measured the same way.

Three inversions give the equivalent prolate spheroid:
  (1) anisotropy: M_axial / M_transverse fixes p alone, then a (hydrodynamics.equivalentSpheroid);
  (2) Perrin, Eq. (60), at a fixed semi-major axis: the orientation average (M_ax + 2 M_tr)/3 inverted for p
      with a = 1 nm + the bead's hydrodynamic radius (the end beads' outer surfaces);
  (3) Perrin and rotation together: the (a, p) whose Perrin mean and transverse rotational mobility both match.

    PYTHONPATH=build/python /usr/bin/python3 examples/sec53_trimer_aspect_ratio.py --output out/sec53          # ~1 min
    PYTHONPATH=build/python /usr/bin/python3 examples/sec53_trimer_aspect_ratio.py --quick --output out/sec53  # seconds

Writes sec53_trimer_aspect_ratio.png and .csv; prints the numbers and the run time.
"""
import numpy as np
from scipy import optimize

from openmmselm.physics import hydrodynamics as hd
from openmmselm.physics.mobility import SteadyProbe, centroidMobility, unboundedRigidMobility, wallSeriesPowers
from openmmselm.physics.models import WATER_VISCOSITY, TrimerParameters, addTrimers, channelSystem, waterIntegrator

from figure_common import ExampleOutput, optionParser, plt

MU = WATER_VISCOSITY
PAPER_P = 0.6


def options():
    parser = optionParser(__doc__, 'sec53_output', 'H = 12, 16, 24')
    parser.add_argument('--heights', type=int, nargs='+', help='channel widths (cells), default 16 24 32 48 64')
    args = parser.parse_args()
    args.heights = args.heights or ([12, 16, 24] if args.quick else [16, 24, 32, 48, 64])
    return args


def trimerAdder(system, center):
    trimers = addTrimers(system, center, (1, 0, 0))
    return trimers.indices.ravel(), trimers.positions.reshape(-1, 3)


def beadAdder(system, center):
    index = system.addParticle(TrimerParameters().beadMass)
    return np.array([index]), np.array([center], dtype=float)


def instantUnbounded(heights, platform):
    """The instant (centroid) mobility along and across the axis, with the same finite-size treatment."""
    drag = TrimerParameters().drag
    values = []
    for H in heights:
        L = int(round(1.5 * H))
        system = channelSystem((L, L, H))
        trimer = addTrimers(system, (L / 2, L / 2, H / 2), (1, 0, 0))
        probe = SteadyProbe(system, trimer.positions.reshape(-1, 3), waterIntegrator((L, L, H), 0.01, drag, 0), platform)
        m = centroidMobility(probe, [trimer.indices[0]])
        excess = hd.lateralPeriodicCorrection(H / 2, H, L, MU)
        values.append([m[0, 0] - excess, m[1, 1] - excess, m[2, 2]])
    values = np.array(values)
    translation, _ = wallSeriesPowers(len(heights))
    return [hd.extrapolateInverseSize(heights, values[:, k], translation)[0] for k in range(3)]


def inversions(axial, transverse, tumble, beadRadius):
    """The three equivalent spheroids (a, p)."""
    mean = (axial + 2 * transverse) / 3
    anisotropy = hd.equivalentSpheroid(axial, transverse, MU)
    a2 = 1.0 + beadRadius
    perrin = (a2, hd.perrinAspectRatio(mean, a2, MU))

    def mismatch(x):
        a, p = np.exp(x[0]), 1 / (1 + np.exp(-x[1]))
        m = hd.spheroidMobilities(a, a * p, MU)
        return [np.log(hd.perrinMobility(a, p, MU) / mean), np.log(m['transverseRotation'] / tumble)]

    solution = optimize.fsolve(mismatch, [np.log(2.0), 0.5], xtol=1e-13)
    rotation = (float(np.exp(solution[0])), float(1 / (1 + np.exp(-solution[1]))))
    return {'anisotropy': anisotropy, 'perrin_fixed_a': perrin, 'perrin_and_rotation': rotation}


def main():
    args = options()
    output = ExampleOutput(args.output)
    drag = TrimerParameters().drag
    bead = unboundedRigidMobility(beadAdder, drag, heights=args.heights, columns=(0, 2), platform=args.platform)
    beadRadius = hd.stokesRadius((bead.mobility[0, 0] + bead.mobility[2, 2]) / 2, MU)
    rigid = unboundedRigidMobility(trimerAdder, drag, heights=args.heights, columns=(0, 1, 2, 4, 5),
                                   platform=args.platform)
    m = rigid.mobility
    rigidValues = dict(axial=m[0, 0], transverse=(m[1, 1] + m[2, 2]) / 2, tumble=(m[4, 4] + m[5, 5]) / 2)
    instant = instantUnbounded(args.heights, args.platform)
    instantValues = dict(axial=instant[0], transverse=(instant[1] + instant[2]) / 2, tumble=rigidValues['tumble'])

    print('one bead (drag %.0f Da/ps): hydrodynamic radius %.4f nm (x %.4f, z %.4f)' % (
        drag, beadRadius, hd.stokesRadius(bead.mobility[0, 0], MU), hd.stokesRadius(bead.mobility[2, 2], MU)))
    rows = []
    for label, values in (('rigid', rigidValues), ('instant', instantValues)):
        mean = (values['axial'] + 2 * values['transverse']) / 3
        found = inversions(values['axial'], values['transverse'], values['tumble'], beadRadius)
        print('\n%s trimer: M_axial %.5e, M_transverse %.5e, Perrin mean %.5e ps/Da (Stokes radius %.3f nm), '
              'M_rot,transverse %.5e ps/(Da nm^2)' % (label, values['axial'], values['transverse'], mean,
                                                     hd.stokesRadius(mean, MU), values['tumble']))
        for how, (a, p) in found.items():
            print('  %-20s a = %.3f nm, p = %.3f  (paper: p = 0.6, relative difference %+.3f)' % (how, a, p, p / PAPER_P - 1))
            rows.append(dict(model=label, inversion=how, a=a, p=p, rel_to_paper=p / PAPER_P - 1, M_axial=values['axial'],
                             M_transverse=values['transverse'], M_mean=mean, Mrot_transverse=values['tumble'],
                             bead_radius=beadRadius))
    print('\nFinite size: lateral images subtracted exactly, walls extrapolated in 1/H over H = %s nm (largest '
          'relative fit residual %.1e).' % (list(args.heights), np.nanmax(np.diag(rigid.residual)[[0, 1, 2, 4, 5]])))

    csvPath = output.writeCsv('sec53_trimer_aspect_ratio.csv', rows)
    plot(rows, beadRadius, output)
    print('\nwrote %s and sec53_trimer_aspect_ratio.png; run time %.0f s' % (csvPath, output.seconds()))


def plot(rows, beadRadius, output):
    """Perrin's mean mobility against p at the fixed semi-major axis, with the trimer's measured values."""
    a = 1.0 + beadRadius
    grid = np.linspace(0.2, 1.0, 161)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    ax.plot(grid, hd.perrinMobility(a, grid, MU) * 1e5, 'k-', label='Perrin (60), a = %.2f nm' % a)
    for colour, model in (('C0', 'rigid'), ('C1', 'instant')):
        row = next(r for r in rows if r['model'] == model and r['inversion'] == 'perrin_fixed_a')
        ax.axhline(row['M_mean'] * 1e5, color=colour, ls='--', label='trimer (%s): p = %.2f' % (model, row['p']))
        ax.plot([row['p']], [row['M_mean'] * 1e5], 'o', color=colour)
    ax.axvline(PAPER_P, color='0.6', ls=':', label='paper: p = 0.6')
    ax.set_xlabel('aspect ratio p = c/a')
    ax.set_ylabel('orientation-averaged mobility (1e-5 ps/Da)')
    ax.legend(fontsize=8)
    ax.set_title('Sec. 5.3: the trimer as a prolate spheroid')
    output.savePlot(fig, 'sec53_trimer_aspect_ratio.png')


if __name__ == '__main__':
    main()
