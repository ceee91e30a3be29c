#ifndef SELM_LAPLACIAN_SYMBOLS_H_
#define SELM_LAPLACIAN_SYMBOLS_H_

#include "selm/ChannelGrid.h"
#include <cmath>

namespace SELM {

/**
 * Eigenvalues of the second differences on the channel grid, as positive numbers (the symbol of -L).
 * In x, y (periodic, Fourier mode k of N): 4/h^2 sin^2(pi k / N). In z the bases of Appendix A:
 * DCT-II level n = 0..Nz-1 for cell fields (Neumann), DST-II n = 1..Nz for u, v (odd about the walls),
 * DST-I n = 1..Nz-1 for w (zero on the wall faces); all three have 4/h^2 sin^2(pi n / (2 Nz)).
 */
namespace LaplacianSymbols {

inline double periodic(int k, int n, double h) {
    const double s = std::sin(M_PI * k / n);
    return 4.0 * s * s / (h * h);
}

inline double horizontal(const ChannelGrid& g, int kx, int ky) { return periodic(kx, g.nx, g.h) + periodic(ky, g.ny, g.h); }

/** z symbol of DCT/DST level n (n as in Appendix A, not a storage index). */
inline double vertical(const ChannelGrid& g, int n) {
    const double s = std::sin(M_PI * n / (2.0 * g.nz));
    return 4.0 * s * s / (g.h * g.h);
}

/** The z level n of storage index l of a sine-synthesised component: u, v hold n = l+1 (1..Nz), w holds n = l+1 (1..Nz-1). */
inline int sineLevel(int l) { return l + 1; }

} // namespace LaplacianSymbols
} // namespace SELM

#endif
