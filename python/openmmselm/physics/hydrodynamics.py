"""Theory for the mobilities of Section 5 of Wang, Lei & Atzberger (2018): spheres and prolate spheroids in an
unbounded fluid, near one wall, in a slit channel, and the finite-size corrections of periodic boxes.

Units are OpenMM's: lengths nm, viscosity Da/(nm ps) (water: 602.2), translational mobility ps/Da (velocity
per force, nm/ps per kJ/mol/nm), rotational mobility ps/(Da nm^2) (angular velocity per torque, rad/ps per
kJ/mol). Mobilities here are the paper's M (velocity = M force); the paper's diffusivity is D = 2 kT M
(Eq. 64, D = <dX dX^T>/dt).

Unbounded fluid
    stokesMobility, stokesRotationalMobility: a sphere, 1/(6 pi mu a) and 1/(8 pi mu a^3).
    perrinMobility: Eq. (60), the ORIENTATION-AVERAGED translational mobility (M_axial + 2 M_transverse)/3 of
        a prolate spheroid (semi-major axis a, aspect ratio p = c/a).
    chwangWuRotationalMobility: Eq. (61) as printed, with C_M: the rotational mobility about the SYMMETRY
        axis (the spin); spheroidMobilities gives the transverse one as well.
    spheroidMobilities: all four (axial and transverse translation and rotation) of a prolate spheroid in
        closed form (Chwang & Wu 1974; Kim & Karrila, Microhydrodynamics, Table 3.4).
    ellipsoidMobilities: the same for any ellipsoid from Jeffery's / Perrin's elliptic integrals (numerical
        quadrature), the check of the closed forms.
    perrinAspectRatio, equivalentSpheroid: the inversions that give the equivalent prolate spheroid of a
        measured body (Section 5.3's trimer).

Walls (x = a/l, l the distance of the centre from the wall)
    faxenParallel: 1 - 9/16 x + 1/8 x^3 - 45/256 x^4 - 1/16 x^5 (the first order with order=1).
    brennerPerpendicular: Brenner's exact series (1961); perpendicularSeries: 1 - 9/8 x + 1/2 x^3 (order 3)
        or 1 - 9/8 x (order 1). docs/paper-notes.md: the printed Eqs. (62)-(63) swap 9/16 and 9/8.
    faxenMidplaneParallel: the sphere midway between two walls (Faxen), for the checks.
    lsaMobility: the linear superposition of two walls' resistances, M = M0 (1/m(l) + 1/m(L - l) - 1)^-1.
    twoWallReflectionCoefficients, twoWallMobility: the sphere between two walls exact to O(x^3),
        1 - c1 x + c3 x^3, from the slit's point-force reflection (mid-channel parallel: Faxen's 1.004 and
        0.418; perpendicular: 1.4516 and 0.7908, against the LSA's 9/4 at first order).
    twoWallSeriesCoefficients: the same series carried to O(x^5), 1 - c1 x + c3 x^3 - c4 x^4 - c5 x^5: the x^4
        term is the reflection of the stresslet that the reflected strain induces, the x^5 term the reflection's
        double Laplacian (one wall: 45/256, 1/16 parallel, Faxen; 135/256, 1/8 perpendicular, Brenner's series;
        a quarter of the way across: Faxen's 0.131 and 0.0644); twoWallMobility(order=5) uses it.

Periodic boxes
    hasimotoCorrection: M/M0 in a cubic periodic box, 1 - 2.837297 a/L + 4.19 (a/L)^3.
    lateralPeriodicCorrection, lateralPeriodicRotationCorrection: the exact O(1/L^2) excess mobility
        parallel to the walls of a slit channel that is periodic in x and y with a square period L >~ 2 H
        (derived below), to be subtracted from a measured mobility.
    planeAveragedPairMobility: the x-x pair mobility of two points at heights z0 and z averaged over their
        lateral separation, z< (H - z>) / (mu A H): the pressure-free mean flow of the box's k = 0 mode.
"""
import numpy as np
from scipy import integrate, optimize

#: Hasimoto's (1959) coefficient of a/L for a sphere in a simple cubic periodic array.
HASIMOTO_COEFFICIENT = 2.837297


# --- spheres and spheroids in an unbounded fluid -------------------------------------------------------

def stokesMobility(radius, viscosity):
    """Translational mobility 1/(6 pi mu a) of a sphere (ps/Da); radius nm, viscosity Da/(nm ps)."""
    return 1.0 / (6 * np.pi * viscosity * radius)


def stokesRotationalMobility(radius, viscosity):
    """Rotational mobility 1/(8 pi mu a^3) of a sphere (ps/(Da nm^2))."""
    return 1.0 / (8 * np.pi * viscosity * radius ** 3)


def stokesRadius(mobility, viscosity):
    """The hydrodynamic radius 1/(6 pi mu M) (nm) of a translational mobility M (ps/Da)."""
    return 1.0 / (6 * np.pi * viscosity * mobility)


def rotationalRadius(mobility, viscosity):
    """The hydrodynamic radius (8 pi mu M)^(-1/3) (nm) of a rotational mobility M (ps/(Da nm^2))."""
    return (8 * np.pi * viscosity * mobility) ** (-1.0 / 3)


def perrinMobility(a, p, viscosity):
    """Eq. (60): M = ln((1 + sqrt(1 - p^2))/p) / (6 pi mu a sqrt(1 - p^2)) (ps/Da), p = c/a <= 1.

    This is the orientation average (M_axial + 2 M_transverse)/3 of a prolate spheroid's translational
    mobility tensor (what a freely rotating spheroid's diffusivity measures), not the mobility along any
    one axis. p = 1 gives Stokes' 1/(6 pi mu a).
    """
    p = np.asarray(p, dtype=float)
    if np.any(p <= 0) or np.any(p > 1):
        raise ValueError('perrinMobility: the aspect ratio p = c/a must be in (0, 1], not %s' % (p,))
    e2 = 1 - p ** 2
    e = np.sqrt(e2)
    # ln((1+e)/p)/e = artanh(e)/e; its series 1 + e^2/3 + e^4/5 keeps p -> 1 exact.
    with np.errstate(divide='ignore', invalid='ignore'):
        ratio = np.where(e > 1e-4, np.arctanh(np.minimum(e, 1 - 1e-16)) / np.where(e > 0, e, 1), 1 + e2 / 3 + e2 ** 2 / 5)
    return ratio / (6 * np.pi * viscosity * a)


def chwangWuRotationalMobility(a, b, viscosity):
    """Eq. (61) as printed: M_rot = 1/(8 pi mu a b^2 C_M), C_M = 4 q^3 / (3 (2q - (1 - q^2) ln((1+q)/(1-q)))),
    q = sqrt(1 - (b/a)^2) (ps/(Da nm^2)).

    It is the rotational mobility of a prolate spheroid (semi-axes a > b = c) about its symmetry axis,
    Kim & Karrila's X^C (spheroidMobilities' axialRotation); b = a gives 1/(8 pi mu a^3).
    """
    q = np.sqrt(1 - (np.asarray(b, dtype=float) / a) ** 2)
    return 1.0 / (8 * np.pi * viscosity * a * b ** 2 * _chwangWuCM(q))


def _chwangWuCM(q):
    q = np.asarray(q, dtype=float)
    with np.errstate(divide='ignore', invalid='ignore'):
        exact = 4 * q ** 3 / (3 * (2 * q - (1 - q ** 2) * np.log((1 + q) / (1 - q))))
    # Series about the sphere (q -> 0), where the closed form cancels catastrophically: 1 - q^2/5 + ...
    series = 1 / (1 + q ** 2 / 5 + 3 * q ** 4 / 35 + q ** 6 / 21)
    return np.where(q > 2e-2, exact, series)


def spheroidMobilities(a, c, viscosity):
    """The four mobilities of a prolate spheroid (semi-axes a >= c = b), in closed form.

    Returns a dict: 'axialTranslation', 'transverseTranslation' (ps/Da), 'axialRotation' (spin about the
    symmetry axis), 'transverseRotation' (about an equatorial axis) (ps/(Da nm^2)). From Kim & Karrila's
    Table 3.4 with e = sqrt(1 - c^2/a^2), L = ln((1+e)/(1-e)):
        X^A = 8/3 e^3 / (-2e + (1+e^2) L),       Y^A = 16/3 e^3 / (2e + (3e^2 - 1) L),
        X^C = 4/3 e^3 (1-e^2) / (2e - (1-e^2) L), Y^C = 4/3 e^3 (2-e^2) / (-2e + (1+e^2) L),
    resistances 6 pi mu a X^A etc. and 8 pi mu a^3 X^C etc. (Taylor series near the sphere, e < 0.02).
    """
    if not 0 < c <= a:
        raise ValueError('spheroidMobilities: need 0 < c <= a (a prolate spheroid), not a = %r, c = %r' % (a, c))
    e = np.sqrt(1 - (c / a) ** 2)
    if e < 2e-2:
        # Taylor series of the mobility factors 1/X in e^2 (exact to O(e^8)), where the closed forms cancel.
        e2 = e * e
        factors = [1 + 2 / 5 * e2 + 9 / 35 * e2 ** 2 + 4 / 21 * e2 ** 3, 1 + 3 / 10 * e2 + 6 / 35 * e2 ** 2 + 5 / 42 * e2 ** 3,
                   1 + 6 / 5 * e2 + 9 / 7 * e2 ** 2 + 4 / 3 * e2 ** 3, 1 + 9 / 10 * e2 + 99 / 140 * e2 ** 2 + 457 / 840 * e2 ** 3]
        xa, ya, xc, yc = (1 / f for f in factors)
    else:
        L = np.log((1 + e) / (1 - e))
        xa = 8 / 3 * e ** 3 / (-2 * e + (1 + e ** 2) * L)
        ya = 16 / 3 * e ** 3 / (2 * e + (3 * e ** 2 - 1) * L)
        xc = 4 / 3 * e ** 3 * (1 - e ** 2) / (2 * e - (1 - e ** 2) * L)
        yc = 4 / 3 * e ** 3 * (2 - e ** 2) / (-2 * e + (1 + e ** 2) * L)
    translation = 6 * np.pi * viscosity * a
    rotation = 8 * np.pi * viscosity * a ** 3
    return {'axialTranslation': 1 / (translation * xa), 'transverseTranslation': 1 / (translation * ya),
            'axialRotation': 1 / (rotation * xc), 'transverseRotation': 1 / (rotation * yc)}


def ellipsoidMobilities(semiAxes, viscosity):
    """Translational and rotational mobilities along the body axes of any ellipsoid, by quadrature.

    Jeffery (1922) / Perrin (1934): with Delta(s) = sqrt((a1^2+s)(a2^2+s)(a3^2+s)),
    chi = int_0^inf ds/Delta, alpha_i = int_0^inf ds/((a_i^2+s) Delta): the drag along axis i is
    16 pi mu / (chi + a_i^2 alpha_i), the torque about axis i 16 pi mu (a_j^2 + a_k^2) / (3 (a_j^2 alpha_j + a_k^2 alpha_k)).
    Returns (translational (3,), rotational (3,)) mobilities.
    """
    axes = np.asarray(semiAxes, dtype=float)
    squares = axes ** 2

    def delta(s):
        return np.sqrt(np.prod(squares + s))

    # s = t^2 / (1 - t)^2 maps [0, 1) onto [0, inf) and tames the algebraic tails.
    def quad(g):
        def integrand(t):
            s = (t / (1 - t)) ** 2
            return g(s) * 2 * t / (1 - t) ** 3
        return integrate.quad(integrand, 0, 1, epsabs=0, epsrel=1e-12, limit=200)[0]

    chi = quad(lambda s: 1 / delta(s))
    alpha = np.array([quad(lambda s, i=i: 1 / ((squares[i] + s) * delta(s))) for i in range(3)])
    translation = (chi + squares * alpha) / (16 * np.pi * viscosity)
    rotation = np.empty(3)
    for i in range(3):
        j, k = [n for n in range(3) if n != i]
        rotation[i] = 3 * (squares[j] * alpha[j] + squares[k] * alpha[k]) / (16 * np.pi * viscosity * (squares[j] + squares[k]))
    return translation, rotation


def perrinAspectRatio(mobility, a, viscosity):
    """The aspect ratio p in (0, 1] at which Perrin's Eq. (60) with semi-major axis a (nm) gives `mobility`
    (the orientation-averaged translational mobility, ps/Da). Raises ValueError if no prolate spheroid of that
    length has it (mobility below Stokes' 1/(6 pi mu a), or above Perrin's value at p = 1e-6)."""
    target = float(mobility)
    f = lambda p: perrinMobility(a, p, viscosity) - target
    low, high = 1e-6, 1.0
    if f(high) > 0 or f(low) < 0:
        raise ValueError('perrinAspectRatio: no prolate spheroid with a = %g nm has the mobility %g ps/Da '
                         '(Perrin spans %g to %g)' % (a, target, perrinMobility(a, high, viscosity), perrinMobility(a, low, viscosity)))
    return optimize.brentq(f, low, high, xtol=1e-14, rtol=1e-12)


def equivalentSpheroid(axialMobility, transverseMobility, viscosity):
    """The prolate spheroid (a, p) with a measured body's axial and transverse translational mobilities (ps/Da).

    The ratio M_axial / M_transverse (>= 1 for a prolate body) fixes p alone, then the size a follows. The
    orientation average of the pair is Perrin's Eq. (60) at (a, p). Returns (a (nm), p).
    """
    ratio = axialMobility / transverseMobility

    def anisotropy(p):
        m = spheroidMobilities(1.0, p, 1.0)
        return m['axialTranslation'] / m['transverseTranslation']

    if not 1 < ratio < anisotropy(1e-4):
        raise ValueError('equivalentSpheroid: the ratio M_axial/M_transverse = %g is not that of a prolate spheroid' % ratio)
    p = optimize.brentq(lambda q: anisotropy(q) - ratio, 1e-4, 1 - 1e-12, xtol=1e-14, rtol=1e-12)
    a = spheroidMobilities(1.0, p, viscosity)['axialTranslation'] / axialMobility
    return a, p


# --- walls ---------------------------------------------------------------------------------------------

def faxenParallel(x, order=5):
    """Single-wall parallel mobility over M0 for x = a/l: Faxen's 1 - 9/16 x + 1/8 x^3 - 45/256 x^4 - 1/16 x^5
    (order 5) or its first order 1 - 9/16 x (order 1)."""
    x = np.asarray(x, dtype=float)
    if order == 1:
        return 1 - 9 / 16 * x
    if order != 5:
        raise ValueError('faxenParallel: order 1 or 5, not %r' % (order,))
    return 1 - 9 / 16 * x + x ** 3 / 8 - 45 / 256 * x ** 4 - x ** 5 / 16


def perpendicularSeries(x, order=3):
    """Single-wall perpendicular mobility over M0 for x = a/l: 1 - 9/8 x (order 1) or 1 - 9/8 x + 1/2 x^3
    (order 3, the leading terms of Brenner's exact result)."""
    x = np.asarray(x, dtype=float)
    if order == 1:
        return 1 - 9 / 8 * x
    if order != 3:
        raise ValueError('perpendicularSeries: order 1 or 3, not %r' % (order,))
    return 1 - 9 / 8 * x + x ** 3 / 2


def brennerPerpendicular(x, terms=200):
    """Brenner's (1961) exact single-wall perpendicular mobility over M0 for x = a/l < 1:
    1/lambda, lambda = 4/3 sinh(alpha) sum_{n>=1} n(n+1)/((2n-1)(2n+3))
    [(2 sinh((2n+1) alpha) + (2n+1) sinh(2 alpha)) / (4 sinh^2((n+1/2) alpha) - (2n+1)^2 sinh^2(alpha)) - 1],
    cosh(alpha) = l/a. Its expansion is 1 - 9/8 x + 1/2 x^3 - ..."""
    x = np.atleast_1d(np.asarray(x, dtype=float))
    if np.any(x <= 0) or np.any(x >= 1):
        raise ValueError('brennerPerpendicular: need 0 < a/l < 1, not %s' % (x,))
    alpha = np.arccosh(1 / x)[:, None]
    n = np.arange(1, terms + 1)[None, :]
    # Numerator and denominator divided by exp((2n+1) alpha), so that nothing overflows far from the wall
    # (where the bracket tends to 0 and the sum converges).
    decay = np.exp(-(2 * n + 1) * alpha)
    numerator = 1 - decay ** 2 + (2 * n + 1) * np.sinh(2 * alpha) * decay
    denominator = (1 - decay) ** 2 - (2 * n + 1) ** 2 * np.sinh(alpha) ** 2 * decay
    bracket = numerator / denominator - 1
    lam = 4 / 3 * np.sinh(alpha[:, 0]) * np.sum(n * (n + 1) / ((2 * n - 1) * (2 * n + 3)) * bracket, axis=1)
    result = 1 / lam
    return result if result.size > 1 else float(result[0])


def faxenMidplaneParallel(x):
    """A sphere midway between two walls moving parallel to them, over M0, x = a/l with l half the gap (Faxen):
    1 - 1.004 x + 0.418 x^3 + 0.21 x^4 - 0.169 x^5 (Happel & Brenner, Eq. 7-4.39)."""
    x = np.asarray(x, dtype=float)
    return 1 - 1.004 * x + 0.418 * x ** 3 + 0.21 * x ** 4 - 0.169 * x ** 5


def lsaMobility(M0, a, l, width, direction='parallel', singleWall='first-order'):
    """Two-wall linear superposition approximation: M = M0 / (1/m(a/l) + 1/m(a/(L - l)) - 1).

    M0:        the unbounded mobility (ps/Da), a: the sphere's radius (nm), l: its centre's distance to the
               nearer wall (nm), width: the gap L between the walls (nm)
    direction: 'parallel' or 'perpendicular' to the walls
    singleWall: m, the single-wall mobility over M0: 'first-order' (1 - 9/16 x parallel, 1 - 9/8 x
               perpendicular: the LSA of Eqs. 62-63 with the coefficients assigned correctly), or
               'higher-order' (faxenParallel's 5th order, Brenner's exact series perpendicular)
    """
    forms = {('parallel', 'first-order'): lambda x: faxenParallel(x, order=1),
             ('parallel', 'higher-order'): faxenParallel,
             ('perpendicular', 'first-order'): lambda x: perpendicularSeries(x, order=1),
             ('perpendicular', 'higher-order'): brennerPerpendicular}
    if (direction, singleWall) not in forms:
        raise ValueError('lsaMobility: direction parallel/perpendicular and singleWall first-order/higher-order, '
                         'not %r, %r' % (direction, singleWall))
    m = forms[(direction, singleWall)]
    l = np.asarray(l, dtype=float)
    return M0 / (1 / m(a / l) + 1 / m(a / (width - l)) - 1)



# --- two walls, exact to third order: the slit's point-force reflection --------------------------------
#
# A point force F at height z0 between no-slip walls z = 0 and z = H, in horizontal Fourier modes (wave number
# k): the vertical velocity obeys mu (D^2 - k^2)^2 w = k^2 F_z delta(z - z0) + i k.F_h delta'(z - z0), the
# vertical vorticity mu (D^2 - k^2) omega = (i k x F_h).e_z delta(z - z0); at the walls w = Dw = omega = 0.
# The free-space solution is (1 + k|s|) e^{-k|s|} / (4 mu k) (perpendicular force), s = z - z0, and
# -i k_x s e^{-k|s|} / (4 mu k), -i k_y e^{-k|s|} / (2 mu k) (force along x: w and omega); the walls add the
# homogeneous solutions e^{-kz}, z e^{-kz}, e^{-k(H-z)}, (H-z) e^{-k(H-z)} (w) and e^{-kz}, e^{-k(H-z)}
# (omega) that cancel it there. Horizontally u_h = i k Dw / k^2 + i (k_y, -k_x) omega / k^2: for a force along
# x, with w = -i k_x W and omega = -i k_y Omega, the x velocity averaged over the direction of k is
# (DW + Omega) / 2. The reflected velocity at
# the source, G_R = (1/2 pi) int_0^inf u_R(k) k dk, is the first reflection of a small sphere's Stokeslet;
# Faxen's law and the sphere's own a^2/6 Laplacian term add (a^2/3) Laplacian(G_R) (the reflected field is
# symmetric in source and field point). For a sphere of radius a this gives the mobility exactly to O(a^3):
#     M / M0 = 1 + 6 pi mu a [G_R + a^2/3 Laplacian G_R] + O(a^4),
# the next term being the reflection of the stresslet that the reflected strain induces (not computed here).
# Checks (tests/python/test_hydrodynamics.py): one wall, 9/16 x - 1/8 x^3 (Faxen) and 9/8 x - 1/2 x^3
# (Lorentz; Brenner's series); mid-channel parallel, Faxen's 1.004 x - 0.418 x^3.
#
# Two more orders. A translating sphere's field is (1 + a^2/6 Laplacian) of its Stokeslet and Faxen's law
# averages the reflected field over the sphere in the same way, so the reflection enters as
# (1 + a^2/6 Lap_x)(1 + a^2/6 Lap_y) G_R(x, y) at x = y = the centre: its a^4/36 Lap_x Lap_y G_R term is O(x^5).
# At O(x^4) the one other term is the stresslet S = -(20/3) pi mu a^3 E that the reflected strain E induces on
# the rigid, torque-free sphere; its own reflection, evaluated at the centre, is by the symmetry of G_R the
# contraction of S with the strain of the reflection of a force along the probed direction, so it lowers the
# mobility by (20/3) pi mu a^3 |E|^2 per unit force squared. Everything further (the stresslet's reflection
# strained again, the quadratic part of the reflected field, the Faxen terms of the stresslet's reflection) is
# O(x^6). In the Fourier modes, Lap_x acts on the field profile as D^2 - k^2, Lap_y on the source height z0 of
# the free field's wall values as d^2/dz0^2 - k^2 (which annihilates every e^{-k|s|} and leaves -2k times the
# coefficient of |s| e^{-k|s|}), and the toroidal part is harmonic in both. By symmetry only E_xz survives at the
# source for a force along x (E_xz = (d_z u_x + d_x w)/2, angle averages (DU_L + DU_T)/2 and i k w_L/2), and for a
# force along z only E = diag(-Dw/2, -Dw/2, Dw) (|E|^2 = 3/2 (Dw)^2).

def _slitPoloidal(k, H, values):
    """Coefficients of e^{-kz}, z e^{-kz}, e^{-k(H-z)}, (H-z) e^{-k(H-z)} with the given (w(0), Dw(0), w(H), Dw(H))."""
    e = np.exp(-k * H)
    matrix = np.array([[1, 0, e, H * e],
                       [-k, 1, k * e, (k * H - 1) * e],
                       [e, H * e, 1, 0],
                       [-k * e, (1 - k * H) * e, k, -1]])
    return np.linalg.solve(matrix, values)


def _slitBasis(k, z, H):
    """The four poloidal basis functions at z and their first three derivatives, shape (4, 4): [derivative, function]."""
    a, b, u = np.exp(-k * z), np.exp(-k * (H - z)), H - z
    return np.array([[a, z * a, b, u * b],
                     [-k * a, (1 - k * z) * a, k * b, (k * u - 1) * b],
                     [k * k * a, (k * k * z - 2 * k) * a, k * k * b, (k * k * u - 2 * k) * b],
                     [-k ** 3 * a, (3 * k * k - k ** 3 * z) * a, k ** 3 * b, (k ** 3 * u - 3 * k * k) * b]])


def _slitReflectionIntegrand(k, z0, H, direction, laplacian):
    """k u_R(k) / (2 pi) at the source (mu = 1, unit force), or the same of the reflected field's Laplacian."""
    s0, s1 = z0, H - z0
    basis = _slitBasis(k, z0, H)
    if direction == 'perpendicular':
        free = [(1 + k * s0) * np.exp(-k * s0) / (4 * k), k * s0 * np.exp(-k * s0) / 4,
                (1 + k * s1) * np.exp(-k * s1) / (4 * k), -k * s1 * np.exp(-k * s1) / 4]
        c = _slitPoloidal(k, H, -np.asarray(free))
        value = c @ (basis[2] - k * k * basis[0]) if laplacian else c @ basis[0]
        return k * value / (2 * np.pi)
    # Along x: w = -i k_x W, omega = -i k_y Omega; u averaged over the direction of k is (DW + Omega)/2.
    free = [-s0 * np.exp(-k * s0) / (4 * k), (1 - k * s0) * np.exp(-k * s0) / (4 * k),
            s1 * np.exp(-k * s1) / (4 * k), (1 - k * s1) * np.exp(-k * s1) / (4 * k)]
    c = _slitPoloidal(k, H, -np.asarray(free))
    if laplacian:
        # Omega_R solves (D^2 - k^2) Omega_R = 0: its Laplacian vanishes.
        return k * 0.5 * (c @ (basis[3] - k * k * basis[1])) / (2 * np.pi)
    e = np.exp(-k * H)
    ab = np.linalg.solve(np.array([[1, e], [e, 1]]), [-np.exp(-k * s0) / (2 * k), -np.exp(-k * s1) / (2 * k)])
    omega = ab[0] * np.exp(-k * z0) + ab[1] * np.exp(-k * s1)
    return k * 0.5 * (c @ basis[1] + omega) / (2 * np.pi)


def twoWallReflectionCoefficients(l, width, direction='parallel'):
    """(c1, c3): a sphere of radius a centred at distance l from one wall of a slit of width L moves with
    M/M0 = 1 - c1 x + c3 x^3 + O(x^4), x = a/l, along ('parallel') or across ('perpendicular') the walls.

    Exact coefficients from the slit's point-force reflection (the comment above): c1 = -6 pi mu l G_R,
    c3 = 2 pi mu l^3 Laplacian(G_R), by quadrature over the horizontal wave number. One wall (L -> inf):
    9/16, 1/8 and 9/8, 1/2. Mid-channel (l = L/2), parallel: Faxen's 1.004, 0.418 (Happel & Brenner 7-4.39).
    """
    if direction not in ('parallel', 'perpendicular'):
        raise ValueError('twoWallReflectionCoefficients: direction parallel or perpendicular, not %r' % (direction,))
    if not 0 < l < width:
        raise ValueError('twoWallReflectionCoefficients: need 0 < l < width, not l = %r, width = %r' % (l, width))
    # Lengths in units of l (the result is dimensionless); the integrand decays like exp(-2 k min(z0, H - z0)).
    # The coefficients are O(0.1-1): an absolute floor of 1e-15 keeps quad from chasing the tails' round-off.
    H, z0 = width / l, 1.0
    near = min(z0, H - z0)
    edges = [1e-7 / near] + [x / near for x in (0.1, 1, 3, 10, 30, 100)]
    out = []
    for laplacian in (False, True):
        total = sum(integrate.quad(_slitReflectionIntegrand, lo, hi, args=(z0, H, direction, laplacian),
                                   epsabs=1e-15, epsrel=1e-11, limit=200)[0] for lo, hi in zip(edges[:-1], edges[1:]))
        out.append(total)
    return -6 * np.pi * out[0], 2 * np.pi * out[1]


def _slitFreeWallValues(k, z0, H, direction):
    """The free-space point force's poloidal wall values (w(0), Dw(0), w(H), Dw(H)) for a unit force across the
    walls ('perpendicular') or along k ('parallel', divided by i), and the coefficients of |s| e^{-k|s|} in each
    (what d^2/dz0^2 - k^2 turns into -2k e^{-k|s|})."""
    s0, s1 = z0, H - z0
    e0, e1 = np.exp(-k * s0), np.exp(-k * s1)
    if direction == 'perpendicular':
        values = np.array([(1 + k * s0) * e0 / (4 * k), k * s0 * e0 / 4, (1 + k * s1) * e1 / (4 * k), -k * s1 * e1 / 4])
        lapSource = np.array([-k * e0 / 2, -k * k * e0 / 2, -k * e1 / 2, k * k * e1 / 2])
    else:
        values = np.array([s0 * e0 / 4, -(1 - k * s0) * e0 / 4, -s1 * e1 / 4, -(1 - k * s1) * e1 / 4])
        lapSource = np.array([-k * e0 / 2, -k * k * e0 / 2, k * e1 / 2, -k * k * e1 / 2])
    return values, lapSource


def _slitStrainIntegrand(k, z0, H, direction):
    """k/(2 pi) times the angle-averaged reflected strain at the source (mu = 1, unit force): E_xz for a force along
    x, Dw for a force along z."""
    values, _ = _slitFreeWallValues(k, z0, H, direction)
    c = _slitPoloidal(k, H, -values)
    basis = _slitBasis(k, z0, H)
    if direction == 'perpendicular':
        return k * (c @ basis[1]) / (2 * np.pi)
    # Along x, with w_L = i W: U_L = (i/k) Dw_L = -D^2 W / k, i k w_L = -k W; the toroidal U_T = e^{-k|s|}/(2k) + ...
    e = np.exp(-k * H)
    ab = np.linalg.solve(np.array([[1, e], [e, 1]]), [-np.exp(-k * z0) / (2 * k), -np.exp(-k * (H - z0)) / (2 * k)])
    dUT = -k * ab[0] * np.exp(-k * z0) + k * ab[1] * np.exp(-k * (H - z0))
    exz = 0.5 * (0.5 * (-(c @ basis[2]) / k + dUT) - 0.5 * k * (c @ basis[0]))
    return k * exz / (2 * np.pi)


def _slitDoubleLaplacianIntegrand(k, z0, H, direction):
    """k/(2 pi) times the angle-averaged Lap_x Lap_y of the reflected Green's function at the source (mu = 1)."""
    _, lapSource = _slitFreeWallValues(k, z0, H, direction)
    c = _slitPoloidal(k, H, -lapSource)
    basis = _slitBasis(k, z0, H)
    if direction == 'perpendicular':
        return k * (c @ (basis[2] - k * k * basis[0])) / (2 * np.pi)
    # The x-x component averaged over the direction of k is U_L / 2 (the toroidal part is harmonic).
    return k * 0.5 * (-(c @ (basis[3] - k * k * basis[1])) / k) / (2 * np.pi)


def _slitQuadrature(integrand, l, width, direction):
    H, z0 = width / l, 1.0
    near = min(z0, H - z0)
    edges = [1e-7 / near] + [x / near for x in (0.1, 1, 3, 10, 30, 100)]
    return sum(integrate.quad(integrand, lo, hi, args=(z0, H, direction), epsabs=1e-15, epsrel=1e-11, limit=200)[0]
               for lo, hi in zip(edges[:-1], edges[1:]))


def twoWallSeriesCoefficients(l, width, direction='parallel'):
    """(c1, c3, c4, c5): a sphere of radius a centred at distance l from one wall of a slit of width L moves with
    M/M0 = 1 - c1 x + c3 x^3 - c4 x^4 - c5 x^5 + O(x^6), x = a/l, along ('parallel') or across ('perpendicular')
    the walls (the comment above twoWallReflectionCoefficients). c4 = 40 pi^2 |E|^2 (mu = 1, lengths in units of
    l, E the reflected strain per unit force) is zero at mid-channel, where the reflected flow is symmetric;
    c5 = -(pi/6) Lap_x Lap_y G_R. One wall: 45/256, 1/16 (parallel), 135/256, 1/8 (perpendicular)."""
    c1, c3 = twoWallReflectionCoefficients(l, width, direction)
    strain = _slitQuadrature(_slitStrainIntegrand, l, width, direction)
    c4 = 40 * np.pi ** 2 * (2 * strain ** 2 if direction == 'parallel' else 1.5 * strain ** 2)
    c5 = -np.pi / 6 * _slitQuadrature(_slitDoubleLaplacianIntegrand, l, width, direction)
    return c1, c3, c4, c5


def twoWallMobility(M0, a, l, width, direction='parallel', order=3):
    """The sphere's slit mobility exact to O(x^order), x = a/l: M0 (1 - c1 x + c3 x^3) for order 3
    (twoWallReflectionCoefficients), with - c4 x^4 for order 4 and - c5 x^5 for order 5
    (twoWallSeriesCoefficients). The error is the next order: for one wall perpendicular the x^6 coefficient is
    +0.78 (Brenner's series), so at x = 0.56 the order-5 series is 3% below Brenner's exact value (1.5% for order 4:
    the series is asymptotic, its terms alternate in size)."""
    if order not in (3, 4, 5):
        raise ValueError('twoWallMobility: order must be 3, 4 or 5, not %r' % (order,))
    x = a / l
    if order == 3:
        c1, c3 = twoWallReflectionCoefficients(l, width, direction)
        return M0 * (1 - c1 * x + c3 * x ** 3)
    c1, c3, c4, c5 = twoWallSeriesCoefficients(l, width, direction)
    return M0 * (1 - c1 * x + c3 * x ** 3 - c4 * x ** 4 - (c5 * x ** 5 if order == 5 else 0.0))

# --- periodic boxes ------------------------------------------------------------------------------------

def hasimotoCorrection(a, L):
    """M/M0 of a sphere of radius a in a cubic periodic box of side L (Hasimoto 1959):
    1 - 2.837297 a/L + 4.19 (a/L)^3."""
    x = np.asarray(a, dtype=float) / L
    return 1 - HASIMOTO_COEFFICIENT * x + 4.19 * x ** 3


def lateralPeriodicCorrection(heights, width, period, viscosity):
    """The excess translational mobility (ps/Da) parallel to the walls of a slit channel (walls z = 0 and
    z = width = H) periodic in x and y with the same period L, over the unbounded-in-x,y slit:

        Delta M = 3 <z (H - z)>^2 / (2 mu H^3 L^2),

    <> the mean over heights: the height of a point force, or the heights of the nodes a body's load is spread
    over equally (for a sphere's surface <z (H - z)> = z0 (H - z0) - a^2/3). Subtract it from a measured mobility. Exact up to the images' exponentially screened shear modes,
    ~ (6 pi a/H) exp(-pi L/H) relative (1e-2 at L = 1.5 H, 2e-3 at 2 H, 4e-6 at 4 H, the paper's 120/30); the
    perpendicular mobility has no 1/L^2 term (it converges like exp(-pi L/H)). At a fixed aspect L/H the
    screened remainder scales with a/H like the walls' own corrections, so an extrapolation in 1/H removes it.

    Derivation: in the horizontal Fourier series the slit's response u(k, z) to a horizontal point force is
    smooth in k except at k = 0, where it has the direction-dependent limit A k_y^2/k^2 + B k_x^2/k^2 (force
    along x): A = G(z0, z0) the shear response, B = A minus the flux-matched Poiseuille back-flow
    (incompressibility). The periodic sum differs from the integral (the unbounded slit) by its k = 0 term,
    the pressure-free mean flow A, minus the mean (A + B)/2 of the limit, all over L^2:
    (A - B)/(2 L^2) = (flux of the load) x (unit-flux Poiseuille profile at z0) / (2 L^2); with flux
    z0 (H - z0)/(2 mu) and profile 6 z0 (H - z0)/H^3 this is the formula. (The blob checks in
    tests/python/test_hydrodynamics.py confirm it to 1e-4.)
    """
    z, H = np.asarray(heights, dtype=float), float(width)
    mean = float(np.mean(z * (H - z)))
    return 3 * mean ** 2 / (2 * viscosity * H ** 3 * period ** 2)


def planeAveragedPairMobility(z0, z, width, viscosity, area):
    """The x-x mobility (ps/Da) of a point at height z in response to a force along x at height z0, averaged over
    their lateral separation in a slit channel (walls at 0 and width = H) periodic in x and y with cell area A:

        M(z; z0) = min(z0, z) (H - max(z0, z)) / (mu A H).

    Averaging over the lateral position keeps the k = 0 Fourier mode only: a force F/A spread over the plane
    z0, with no pressure gradient (its flow has no divergence), so mu u'' = -(F/A) delta(z - z0) with
    u(0) = u(H) = 0, a tent peaked at z0. On the staggered grid it holds exactly at heights more than a
    kernel's reach from z0 and from the walls (the Dirichlet second difference's Green's function is piecewise
    linear, and the kernel's spreading and interpolation reproduce linear functions); within it the tent's
    peak is rounded. By the
    generalised Stokes-Einstein relation, 2 kT M(z; z0) is the growth rate of the x-displacement covariance of
    two distinct particles of a suspension at equilibrium, averaged over pairs spread evenly over the plane, in
    the window after the channel's shear modes have relaxed and before the particles have moved far in z; it
    leaves out direct forces between the particles.
    """
    z0, z, H = np.asarray(z0, dtype=float), np.asarray(z, dtype=float), float(width)
    return np.minimum(z0, z) * (H - np.maximum(z0, z)) / (viscosity * area * H)


def lateralPeriodicRotationCorrection(height, width, period, viscosity):
    """The excess rotational mobility (ps/(Da nm^2)) about an axis parallel to the walls, from the same k = 0
    mean flow as lateralPeriodicCorrection: a torque is a force couple, whose flux is (H - 2 z0)/(2 mu) per
    unit torque, and the angular velocity samples -1/2 the Poiseuille profile's slope, 3 (H - 2 z0)/H^3:

        Delta M_rot = 3 (H - 2 z0)^2 / (4 mu H^3 L^2)  (zero at mid-channel; about an axis normal to the
        walls there is no such term).
    """
    z0, H = float(height), float(width)
    return 3 * (H - 2 * z0) ** 2 / (4 * viscosity * H ** 3 * period ** 2)


def extrapolateInverseSize(sizes, values, powers=(1, 3)):
    """Least-squares fit values = v_inf + sum_k c_k / size^k over the given powers; returns (v_inf, coefficients,
    rms residual). The finite-size corrections of a sphere in a box of size L at fixed shape go as a/L
    (the Oseen tensor's 1/r) and (a/L)^3 (the image flows' gradients); a rotation starts at (a/L)^3."""
    sizes = np.asarray(sizes, dtype=float)
    values = np.asarray(values, dtype=float)
    design = np.column_stack([np.ones_like(sizes)] + [sizes ** -float(k) for k in powers])
    if len(sizes) < design.shape[1]:
        raise ValueError('extrapolateInverseSize: %d sizes for %d parameters' % (len(sizes), design.shape[1]))
    coefficients, *_ = np.linalg.lstsq(design, values, rcond=None)
    residual = values - design @ coefficients
    return float(coefficients[0]), coefficients[1:], float(np.sqrt(np.mean(residual ** 2)))
