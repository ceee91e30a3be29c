#ifndef SELM_CHANNEL_GRID_H_
#define SELM_CHANNEL_GRID_H_

#include <cstddef>

namespace SELM {

/**
 * The staggered (MAC) grid of a slit channel: Nx x Ny x Nz cells of side h, periodic in x and y,
 * no-slip walls at z = 0 and z = Nz*h (paper Sec. 3, Fig. 1 and Fig. A1).
 *
 * Where the unknowns live (C order, index k along z runs fastest, i along x slowest):
 *   u[i,j,k] at (i h,         (j+1/2) h, (k+1/2) h)   i<Nx, j<Ny, k<Nz
 *   v[i,j,k] at ((i+1/2) h,   j h,       (k+1/2) h)
 *   w[i,j,k] at ((i+1/2) h,   (j+1/2) h, (k+1) h)     k<Nz-1: the wall faces carry w = 0 and are not stored
 *   p[i,j,k] at ((i+1/2) h,   (j+1/2) h, (k+1/2) h)   cell centres
 * So every array is a stack of z-columns; the column length is Nz for u, v, p and Nz-1 for w.
 */
struct ChannelGrid {
    int nx = 0, ny = 0, nz = 0;
    double h = 1.0;  ///< grid spacing (nm)

    ChannelGrid() = default;
    ChannelGrid(int nx, int ny, int nz, double h) : nx(nx), ny(ny), nz(nz), h(h) {}

    /** Number of z-levels stored for velocity component c (0 = u, 1 = v, 2 = w). */
    int columnLength(int c) const { return c == 2 ? nz - 1 : nz; }
    std::size_t numColumns() const { return (std::size_t) nx * ny; }
    std::size_t numCells() const { return numColumns() * nz; }
    std::size_t numComponent(int c) const { return numColumns() * columnLength(c); }
    std::size_t numFaces() const { return numComponent(0) + numComponent(1) + numComponent(2); }
    /** Complex modes of one xy transform of a real field (FFTW r2c layout: Nx x (Ny/2+1)). */
    std::size_t numModes() const { return (std::size_t) nx * (ny / 2 + 1); }
    int nyHalf() const { return ny / 2 + 1; }

    std::size_t index(int c, int i, int j, int k) const { return ((std::size_t) i * ny + j) * columnLength(c) + k; }
    std::size_t cell(int i, int j, int k) const { return ((std::size_t) i * ny + j) * nz + k; }

    double lengthX() const { return nx * h; }
    double lengthY() const { return ny * h; }
    double lengthZ() const { return nz * h; }
    double cellVolume() const { return h * h * h; }

    /**
     * Dimension of the discretely divergence-free subspace: every face minus the rank Nx Ny Nz - 1 of
     * the divergence (its range is the zero-mean cell fields). Each such mode carries kT/2 at equilibrium.
     */
    std::size_t numDivergenceFreeModes() const { return numFaces() - (numCells() - 1); }

    bool operator==(const ChannelGrid& o) const { return nx == o.nx && ny == o.ny && nz == o.nz && h == o.h; }
    bool operator!=(const ChannelGrid& o) const { return !(*this == o); }
};

} // namespace SELM

#endif
