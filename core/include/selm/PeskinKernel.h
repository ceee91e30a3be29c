#ifndef SELM_PESKIN_KERNEL_H_
#define SELM_PESKIN_KERNEL_H_

#include "selm/portable/StencilRule.h"
#include <string>
#include <vector>

namespace SELM {

/**
 * Peskin's regularised delta functions in one dimension, in units of the grid spacing (paper Eqs. 9-10).
 * Every kernel has sum_j phi(x - j) = 1 and zero first moment for all x, and a constant sum of squares
 * (the grid-translation invariance that makes the blob's mobility nearly position independent):
 *   peskin3  3-point (Roma, Peskin & Berger 1999)              sum phi^2 = 1/2
 *   peskin4  4-point (Peskin 2002), the default                sum phi^2 = 3/8
 *   peskin6  6-point C^3 (Bao, Kaye & Peskin 2016), zero third moment and second moment K = 59/60 - sqrt(29)/20
 * Wider kernels give smoother, more translation-invariant coupling and a larger blob, at (width/4)^3 the cost.
 */
class PeskinKernel {
public:
    /** The values are the portable code's kernel numbers (PeskinWeights.h). */
    enum class Type { ThreePoint = SELM_PESKIN3, FourPoint = SELM_PESKIN4, SixPoint = SELM_PESKIN6 };
    static constexpr int MaxWidth = SELM_MAX_KERNEL_WIDTH;
    /** The largest |x| (grid units) weights() accepts: first and first + MaxWidth stay far inside int. */
    static constexpr double MaxCoordinate = 1 << 30;

    explicit PeskinKernel(Type type = Type::FourPoint);
    Type type() const { return type_; }
    /** Its name in the API (SchemeNames.h). */
    std::string name() const;
    /** Number of grid points the kernel touches in one direction. */
    int width() const { return width_; }
    /** phi(r) at one distance r (grid units). */
    double phi(double r) const;
    /**
     * Weights of the width() grid points nearest to x (x in grid units, the points at the integers):
     * first receives the index of the first point, w[m] = phi(x - first - m). Throws Error unless
     * |x| <= MaxCoordinate (so that first is a well-defined int; NaN and infinities are refused).
     */
    void weights(double x, int& first, double* w) const;
    /** Throws Error unless |x| <= MaxCoordinate (the check of weights()). */
    void checkCoordinate(double x) const {
        if (!(x <= MaxCoordinate && x >= -MaxCoordinate))
            refuseCoordinate(x);
    }

private:
    [[noreturn]] void refuseCoordinate(double x) const;
    Type type_;
    int width_;
};

} // namespace SELM

#endif
