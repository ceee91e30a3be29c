#ifndef SELM_PESKIN_KERNEL_H_
#define SELM_PESKIN_KERNEL_H_

#include <string>

namespace SELM {

/**
 * Peskin's regularised delta function in one dimension, in units of the grid spacing (paper Eq. 9-10,
 * Peskin 2002). The 4-point kernel satisfies sum_j phi(x - j) = 1 and sum_j phi(x - j)^2 = 3/8 for every x.
 */
class PeskinKernel {
public:
    enum class Type { FourPoint };
    static constexpr int MaxWidth = 6;

    explicit PeskinKernel(Type type = Type::FourPoint);
    Type type() const { return type_; }
    std::string name() const;
    /** Number of grid points the kernel touches in one direction. */
    int width() const { return width_; }
    double phi(double r) const;
    /**
     * Weights of the width() grid points nearest to x (x in grid units, the points at the integers):
     * first receives the index of the first point, w[m] = phi(x - first - m).
     */
    void weights(double x, int& first, double* w) const;

private:
    Type type_;
    int width_;
};

} // namespace SELM

#endif
