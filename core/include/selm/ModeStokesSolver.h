#ifndef SELM_MODE_STOKES_SOLVER_H_
#define SELM_MODE_STOKES_SOLVER_H_

#include "selm/BandedLDLT.h"
#include "selm/ChannelTransforms.h"
#include "selm/Parallel.h"
#include <vector>

namespace SELM {

/**
 * Exact solution of the (unsteady or steady) Stokes saddle-point problem
 *     (alpha - beta Lf) u + G p = r,    D u = 0,
 * on the channel grid, one horizontal Fourier mode (kx, ky) at a time.
 *
 * With walls, P and Lf do not commute, so "Helmholtz solve, then project" is not exact. But x and y are
 * periodic, so the system splits into Nx * Ny independent problems in z. For each mode, with
 * a = (e^{i theta_x} - 1)/h, b = (e^{i theta_y} - 1)/h and kappa^2 = |a|^2 + |b|^2 (the horizontal
 * symbol of -L), write the horizontal velocity as the divergence part s = a u + b v and the transverse
 * part t = -conj(b) u + conj(a) v. Then t decouples, A t = r_t with A = alpha + beta (kappa^2 - Lz)
 * tridiagonal, and eliminating p and s = -Dz w leaves one pentadiagonal SPD system for w,
 *     (kappa^2 A_w + Dz^T A Dz) w = kappa^2 r_w - Dz^T (a r_u + b r_v).
 * Both are factored once in configure(); a solve is O(Nz) per mode and D u = 0 holds to round-off.
 * The mean mode (kappa = 0) has w = 0 and A u = r_u, A v = r_v.
 */
class ModeStokesSolver {
public:
    explicit ModeStokesSolver(const ChannelGrid& grid, const Parallel& parallel = Parallel::serial());
    /** Factors every mode for (alpha - beta Lf); alpha = rho/dt, beta = mu/2 for Crank-Nicolson, alpha = 0, beta = mu for steady Stokes. */
    void configure(double alpha, double beta);
    double alpha() const { return alpha_; }
    double beta() const { return beta_; }
    /** In place: the xy spectra of r (stacks of z-columns, as ChannelTransforms produces) become those of u. */
    void solve(SpectralArray& su, SpectralArray& sv, SpectralArray& sw) const;
    /** In place: s <- (a + b Lf) s, mode by mode (Lf with its no-slip wall rows). */
    void applyHelmholtz(double a, double b, SpectralArray& su, SpectralArray& sv, SpectralArray& sw) const;

    /** One mode's symbols and factors, as configure() made them (kx * (Ny/2+1) + ky), for solves run elsewhere (a device). */
    struct Mode {
        double kappa2;
        Complex a, b;
        BandedLDLT horizontal;  // A, size Nz
        BandedLDLT vertical;    // kappa^2 A_w + Dz^T A Dz, size Nz-1
    };
    const std::vector<Mode>& modes() const { return modes_; }

private:
    static constexpr int Lanes = 4;  // modes solved side by side
    struct Scratch {
        std::vector<Complex> rs, rt, rw;  // Lanes columns each
    };
    void solveMode(const Mode& m, Complex* ru, Complex* rv, Complex* rw, Scratch& scratch, int lane) const;
    // A mode's solve around its two banded solves: the right-hand sides of t and w into the scratch, then u from them.
    void prepareMode(const Mode& m, const Complex* ru, const Complex* rv, const Complex* rw, Scratch& scratch, int lane) const;
    void finishMode(const Mode& m, Complex* ru, Complex* rv, Complex* rw, const Scratch& scratch, int lane) const;
    ChannelGrid grid_;
    const Parallel& parallel_;
    double alpha_ = 0.0, beta_ = 0.0;
    std::vector<Mode> modes_;
    mutable std::vector<Scratch> scratch_;  // one per thread
};

/**
 * The same exact solve between real-space face fields: xy transforms of the right-hand side, the per-mode
 * solves, and the inverse transforms (plans and buffers made once).
 */
class ChannelStokesSolver {
public:
    ChannelStokesSolver(const ChannelTransforms& transforms, double alpha, double beta, const Parallel& parallel = Parallel::serial());
    /** u = solution of (alpha - beta Lf) u + G p = rhs, D u = 0; u may be the same object as rhs. */
    void solve(const FaceField& rhs, FaceField& u);

    // The same in steps, for right-hand sides assembled in mode space (the Crank-Nicolson step):
    /** The xy spectra of a face field into the solver's buffers. */
    void toModes(const FaceField& f);
    SpectralArray* modes() { return spectrum_; }
    const ModeStokesSolver& modeSolver() const { return modes_; }
    /** Solves mode by mode in the buffers, then transforms back (normalised) into u: solveModes(), then modesInto(u). */
    void solveModesInto(FaceField& u);
    void solveModes();
    /** The buffers' spectra transformed back (normalised) into u; the buffers are overwritten. */
    void modesInto(FaceField& u);

private:
    const ChannelTransforms& transforms_;
    const Parallel& parallel_;
    ModeStokesSolver modes_;
    SpectralArray spectrum_[3];
};

} // namespace SELM

#endif
