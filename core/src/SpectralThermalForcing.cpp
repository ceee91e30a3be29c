#include "selm/SpectralThermalForcing.h"
#include "selm/LaplacianSymbols.h"
#include <cmath>

namespace SELM {

GridArray SpectralThermalForcing::amplitudes(const ChannelGrid& g, int c) {
    // c2r is unnormalised: 1/sqrt(Nx Ny) makes the xy synthesis unitary. FFTW's RODFT01 / RODFT00
    // synthesise with 2 sin(...) (and (-1)^k for the last DST-III level), hence the z factors that
    // turn them into orthonormal sine bases.
    const double xyNorm = 1.0 / std::sqrt((double) g.nx * g.ny);
    const int len = g.columnLength(c);
    GridArray amplitude(g.numModes() * len);
    for (int kx = 0; kx < g.nx; kx++)
        for (int ky = 0; ky < g.nyHalf(); ky++) {
            const double kappa2 = LaplacianSymbols::horizontal(g, kx, ky);
            for (int l = 0; l < len; l++) {
                const int n = LaplacianSymbols::sineLevel(l);
                const double zNorm = (c < 2 && n == g.nz) ? 1.0 / std::sqrt((double) g.nz) : 1.0 / std::sqrt(2.0 * g.nz);
                const double lambda = kappa2 + LaplacianSymbols::vertical(g, n);
                amplitude[((std::size_t) kx * g.nyHalf() + ky) * len + l] = std::sqrt(lambda) * zNorm * xyNorm;
            }
        }
    return amplitude;
}

std::vector<SpectralThermalForcing::ModeNormals> SpectralThermalForcing::normalLayout(const ChannelGrid& g, int c) {
    // The normals of u come first, then v's, then w's; within a component the kept modes in order, each taking one
    // normal per level if it is real and two otherwise. In the planes ky = 0 and ky = Ny/2 the half spectrum holds
    // both k and its conjugate -k: the one with the larger kx is the conjugate of the other.
    std::vector<ModeNormals> layout(g.numModes());
    int next = 0;
    for (int component = 0; component <= c; component++) {
        const int len = g.columnLength(component);
        for (int kx = 0; kx < g.nx; kx++) {
            const int partner = (g.nx - kx) % g.nx;
            for (int ky = 0; ky < g.nyHalf(); ky++) {
                const bool selfConjugatePlane = (ky == 0 || 2 * ky == g.ny);
                if (selfConjugatePlane && partner < kx)
                    continue;
                const int m = kx * g.nyHalf() + ky, mp = partner * g.nyHalf() + ky;
                const bool real = selfConjugatePlane && partner == kx;
                if (component == c) {
                    layout[m] = ModeNormals{m, next, real ? ModeKind::Real : ModeKind::Pair};
                    if (selfConjugatePlane && !real)
                        layout[mp] = ModeNormals{m, next, ModeKind::Conjugate};
                }
                next += (real ? 1 : 2) * len;
            }
        }
    }
    return layout;
}

SpectralThermalForcing::SpectralThermalForcing(const ChannelTransforms& transforms) : transforms_(transforms) {
    const ChannelGrid& g = transforms.grid();
    for (int c = 0; c < 3; c++) {
        layout_[c] = normalLayout(g, c);
        amplitude_[c] = amplitudes(g, c);
    }
    spectrum_[0] = transforms.makeSpectrum(g.nz);
    spectrum_[1] = transforms.makeSpectrum(g.nz - 1);
    splitModes_[0].resize(2 * g.numModes() * g.nz);
    splitModes_[1].resize(2 * g.numModes() * (g.nz - 1));
}

void SpectralThermalForcing::fillCoefficients(int c, const double* normals, double scale) {
    const ChannelGrid& g = transforms_.grid();
    const double halfVariance = std::sqrt(0.5);
    const std::size_t len = g.columnLength(c);
    SpectralArray& spec = spectrum_[c == 2 ? 1 : 0];
    const GridArray& amp = amplitude_[c];
    for (std::size_t m = 0; m < g.numModes(); m++) {
        const ModeNormals& e = layout_[c][m];
        const double* xi = normals + e.first;
        for (std::size_t l = 0; l < len; l++) {
            const double a = scale * amp[e.source * len + l];
            if (e.kind == ModeKind::Real) {
                spec[m * len + l] = Complex(a * xi[l], 0.0);
            } else {
                const double re = halfVariance * xi[2 * l], im = halfVariance * xi[2 * l + 1];
                spec[m * len + l] = (e.kind == ModeKind::Pair ? Complex(a * re, a * im) : Complex(a * re, -a * im));
            }
        }
    }
}

void SpectralThermalForcing::generate(const double* normals, double scale, FaceField& out) {
    const ChannelGrid& g = transforms_.grid();
    if (out[0].size() != g.numComponent(0) || out[2].size() != g.numComponent(2))
        out.resize(g);
    for (int c = 0; c < 3; c++) {
        fillCoefficients(c, normals, scale);
        SpectralArray& spec = spectrum_[c == 2 ? 1 : 0];
        transforms_.inverseXY(g.columnLength(c), spec.data(), out[c].data());
        transforms_.sineSynthesisZ(c, out[c].data());
    }
}

void SpectralThermalForcing::addModes(const double* normals, double scale, SpectralArray* spectra) {
    const ChannelGrid& g = transforms_.grid();
    // r2c of the synthesised field is Nx Ny times its c2r input (which is Hermitian by construction).
    const double xyScale = (double) g.nx * g.ny;
    for (int c = 0; c < 3; c++) {
        fillCoefficients(c, normals, scale * xyScale);
        const Complex* spec = spectrum_[c == 2 ? 1 : 0].data();
        double* split = splitModes_[c == 2 ? 1 : 0].data();
        const std::size_t len = g.columnLength(c), numModes = g.numModes();
        for (std::size_t m = 0; m < numModes; m++)
            for (std::size_t l = 0; l < len; l++) {
                split[2 * m * len + l] = spec[m * len + l].real();
                split[(2 * m + 1) * len + l] = spec[m * len + l].imag();
            }
        transforms_.sineSynthesisZModes(c, split);
        Complex* target = spectra[c].data();
        for (std::size_t m = 0; m < numModes; m++)
            for (std::size_t l = 0; l < len; l++)
                target[m * len + l] += Complex(split[2 * m * len + l], split[(2 * m + 1) * len + l]);
    }
}

} // namespace SELM
