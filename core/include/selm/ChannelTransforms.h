#ifndef SELM_CHANNEL_TRANSFORMS_H_
#define SELM_CHANNEL_TRANSFORMS_H_

#include "selm/GridFields.h"
#include "selm/Parallel.h"
#include "selm/Slabs.h"
#include <array>
#include <complex>
#include <cstdint>
#include <vector>

namespace SELM {

using Complex = std::complex<double>;
/** A stack of xy spectra: mode (kx, ky) of level l at [(kx * (Ny/2+1) + ky) * columnLength + l]. */
using SpectralArray = std::vector<Complex, SimdAllocator<Complex>>;

/**
 * Every FFTW transform the channel needs (Appendix A), planned once for the grid:
 *  - DFT in x and y of a stack of z-columns (r2c / c2r, unnormalised), for column lengths Nz and Nz-1;
 *  - along z: DST-III (RODFT01, the inverse of DST-II) of u, v columns and DST-I (RODFT00) of w columns, to
 *    synthesise fields that are odd about the walls.
 * Plans are executed on the caller's arrays (FFTW new-array execute), so every array passed in must
 * come from SimdAllocator and have the size of the grid component it stands for.
 */
class ChannelTransforms {
public:
    /**
     * Deterministic planning (FFTW_ESTIMATE) gives the same algorithm in every process, hence bit-identical
     * trajectories; measured planning (FFTW_MEASURE) picks faster plans by timing them, and patient planning
     * (FFTW_PATIENT, for the serial xy transforms; measured otherwise) times more of them: seconds more, once per
     * grid and process (FFTW keeps its wisdom), for faster xy transforms (BenchCore's XYTransforms,
     * bench/results/design_choices.md).
     */
    enum class Planning { Deterministic, Measured, Patient };
    /**
     * With a team of several threads the plans are FFTW's threaded ones, and FFTW runs their loops on the team
     * (fftw_threads_set_callback), so that a step has one set of threads and one cheap hand-off. The team must
     * outlive the transforms.
     */
    explicit ChannelTransforms(const ChannelGrid& grid, Planning planning = Planning::Deterministic, const Parallel& parallel = Parallel::serial());
    ~ChannelTransforms();
    ChannelTransforms(const ChannelTransforms&) = delete;
    ChannelTransforms& operator=(const ChannelTransforms&) = delete;

    const ChannelGrid& grid() const { return grid_; }
    /** A correctly sized spectral buffer for columns of the given length. */
    SpectralArray makeSpectrum(int columnLength) const;

    void forwardXY(int columnLength, const double* in, Complex* out) const;
    /** Destroys its input, as FFTW's multi-dimensional c2r does. */
    void inverseXY(int columnLength, Complex* in, double* out) const;
    /**
     * The xy transform of a stack of Nz-long columns (the pressure's) in its two passes, shared among a team's members
     * (slabs()): forwardRows(s) is the y pass (r2c along y) of slab s's x rows, which reads and writes those rows only;
     * once every slab's y pass is done, forwardModes(s) is the x pass (c2c along x) of block s's ky, in place. The
     * inverse: inverseModes(s), in place, then, once every block's is done, inverseRows(s), the c2r y pass of slab s's
     * rows, which destroys those rows of its input. FFTW's xy plans are these two passes, so with deterministic
     * planning the results are forwardXY's and inverseXY's bit for bit. With a team of several threads only
     * (hasSlabTransforms()); one execution of each pass of slab 0 counts as one forwardXY or inverseXY.
     * Their spectrum is ky-major (slabModeOffset), not in the SpectralArray order: a block of ky is one contiguous part
     * of the array, so that members working on their blocks never write the same stretch of memory, and the data pass
     * from one member's cache to another's only in the transposes between the two passes.
     */
    bool hasSlabTransforms() const { return slabPlans_.size() > 0; }
    /** Where mode (kx, ky)'s Nz levels start in the slab passes' spectrum. */
    std::size_t slabModeOffset(int kx, int ky) const { return ((std::size_t) ky * grid_.nx + kx) * grid_.nz; }
    const Slabs& slabs() const { return slabs_; }
    void forwardRows(int slab, const double* in, Complex* out) const;
    void forwardModes(int slab, Complex* spectrum) const;
    void inverseModes(int slab, Complex* spectrum) const;
    void inverseRows(int slab, Complex* in, double* out) const;

    /** Component 0, 1: DST-III of length Nz; component 2: DST-I of length Nz-1. In place. */
    void sineSynthesisZ(int component, double* data) const;
    /**
     * The same synthesis along z of the modes of a stack of xy spectra, split into real columns: column 2m holds
     * the real parts of mode m's levels, column 2m+1 the imaginary parts (2 numModes() columns of the
     * component's length, from SimdAllocator). In place.
     */
    void sineSynthesisZModes(int component, double* splitModes) const;
    /**
     * The same synthesis as a matrix, Y_k = sum_j S[k len + j] X_j (len the component's column length): FFTW's
     * RODFT01 (DST-III) for u, v and RODFT00 (DST-I) for w, for syntheses run elsewhere (a device).
     */
    static std::vector<double> sineSynthesisMatrix(const ChannelGrid& grid, int component);

    /** The transforms, for counting and timing them (the lower bound of a step is their summed time). */
    enum Kind { ForwardXY, ForwardXYw, InverseXY, InverseXYw, SineIII, SineI, SineIIIModes, SineIModes, NumKinds };
    using Counts = std::array<std::uint64_t, NumKinds>;
    /** How many of each transform have been executed so far. */
    const Counts& executionCounts() const { return counts_; }
    /** Seconds per execution of each transform with these plans, on scratch arrays (the minimum of `repeats`). */
    std::array<double, NumKinds> timePerExecution(int repeats = 20) const;

private:
    int slot(int columnLength) const;
    mutable Counts counts_{};
    ChannelGrid grid_;
    const Parallel& parallel_;
    std::array<void*, NumKinds> plans_{};  // FFTW plans, by kind
    Slabs slabs_;
    // By slab: the plans of forwardRows, forwardModes, inverseModes, inverseRows (null for an empty share).
    std::vector<std::array<void*, 4>> slabPlans_;
};

} // namespace SELM

#endif
