#include "selm/PeskinKernel.h"
#include <cmath>

namespace SELM {

PeskinKernel::PeskinKernel(Type type) : type_(type), width_(4) {}

std::string PeskinKernel::name() const { return "peskin4"; }

double PeskinKernel::phi(double r) const {
    r = std::abs(r);
    if (r < 1.0)
        return (3.0 - 2.0 * r + std::sqrt(1.0 + 4.0 * r - 4.0 * r * r)) / 8.0;
    if (r < 2.0)
        return (5.0 - 2.0 * r - std::sqrt(-7.0 + 12.0 * r - 4.0 * r * r)) / 8.0;
    return 0.0;
}

void PeskinKernel::weights(double x, int& first, double* w) const {
    first = (int) std::floor(x - 0.5 * width_) + 1;
    for (int m = 0; m < width_; m++)
        w[m] = phi(x - (first + m));
}

} // namespace SELM
