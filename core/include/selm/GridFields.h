#ifndef SELM_GRID_FIELDS_H_
#define SELM_GRID_FIELDS_H_

#include "selm/ChannelGrid.h"
#include "selm/Parallel.h"
#include <openmm/Vec3.h>
#include <algorithm>
#include <array>
#include <cstddef>
#include <new>
#include <vector>

namespace SELM {

/** Allocator with FFTW's SIMD alignment, so that plans made once apply to every field (new-array execute). */
template <class T>
struct SimdAllocator {
    using value_type = T;
    SimdAllocator() = default;
    template <class U>
    SimdAllocator(const SimdAllocator<U>&) {}
    T* allocate(std::size_t n) {
        void* p = ::operator new(n * sizeof(T), std::align_val_t(64));
        return static_cast<T*>(p);
    }
    void deallocate(T* p, std::size_t) { ::operator delete(p, std::align_val_t(64)); }
    template <class U>
    bool operator==(const SimdAllocator<U>&) const { return true; }
    template <class U>
    bool operator!=(const SimdAllocator<U>&) const { return false; }
};

using GridArray = std::vector<double, SimdAllocator<double>>;
using CellField = GridArray;

/** A velocity (or force density) on the faces of the staggered grid: comp[0] = u, comp[1] = v, comp[2] = w. */
struct FaceField {
    std::array<GridArray, 3> comp;

    FaceField() = default;
    explicit FaceField(const ChannelGrid& g) { resize(g); }
    void resize(const ChannelGrid& g) {
        for (int c = 0; c < 3; c++)
            comp[c].assign(g.numComponent(c), 0.0);
    }
    void setZero() {
        for (auto& a : comp)
            std::fill(a.begin(), a.end(), 0.0);
    }
    GridArray& operator[](int c) { return comp[c]; }
    const GridArray& operator[](int c) const { return comp[c]; }
    std::size_t size() const { return comp[0].size() + comp[1].size() + comp[2].size(); }
};

/** this += a * x, component by component (self and x are different fields), over the team in contiguous shares. */
void addScaled(FaceField& self, double a, const FaceField& x, const Parallel& parallel = Parallel::serial());
/** out = y + a * x, component by component (out a third field, of y's size), with the bits of addScaled(y, a, x). */
void addScaledInto(const FaceField& y, double a, const FaceField& x, FaceField& out);
/** Sum over every face of a_f b_f (no volume factor). */
double dot(const FaceField& a, const FaceField& b);
/** Sum over particles of a_p . b_p (particle vectors: impulses, slips, Krylov vectors). */
double dot(const std::vector<OpenMM::Vec3>& a, const std::vector<OpenMM::Vec3>& b);
/** Largest |value| over all faces; NaN if any value is NaN. */
double maxAbs(const FaceField& a);
/** A face field from its three components (the API's u, v, w) and back. */
FaceField fromComponents(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w);
void toComponents(const FaceField& f, std::vector<double>& u, std::vector<double>& v, std::vector<double>& w);
/** Copies a flat vector (u, then v, then w) into a face field and back; used by tests and checkpoints. */
void unpack(const double* flat, FaceField& f);
void pack(const FaceField& f, double* flat);

} // namespace SELM

#endif
