#include "selm/PeskinKernel.h"
#include "selm/SchemeNames.h"
#include <cmath>
#include "selm/Error.h"
#include <sstream>

namespace SELM {

namespace {

double threePoint(double r) {
    r = std::abs(r);
    if (r <= 0.5)
        return (1.0 + std::sqrt(1.0 - 3.0 * r * r)) / 3.0;
    if (r <= 1.5) {
        const double s = 1.0 - r;
        return (5.0 - 3.0 * r - std::sqrt(std::max(0.0, 1.0 - 3.0 * s * s))) / 6.0;
    }
    return 0.0;
}

double fourPoint(double r) {
    r = std::abs(r);
    if (r < 1.0)
        return (3.0 - 2.0 * r + std::sqrt(1.0 + 4.0 * r - 4.0 * r * r)) / 8.0;
    if (r < 2.0)
        return (5.0 - 2.0 * r - std::sqrt(std::max(0.0, -7.0 + 12.0 * r - 4.0 * r * r))) / 8.0;
    return 0.0;
}

} // namespace

PeskinKernel::PeskinKernel(Type type) : type_(type), width_(selmKernelWidth((int) type)) {}

std::string PeskinKernel::name() const { return kernels().name(type_); }

double PeskinKernel::phi(double r) const {
    if (std::isnan(r))
        return r;  // the six-point branch below would take a NaN for a point index
    if (type_ == Type::ThreePoint)
        return threePoint(r);
    if (type_ == Type::FourPoint)
        return fourPoint(r);
    if (std::abs(r) >= 3.0)
        return 0.0;
    // Evaluate through the weight formula: r = frac + m with the point of weight w[2 + ...].
    const double shifted = r + 3.0;  // in (0, 6)
    const int cell = (int) std::floor(shifted);
    double w[6];
    selmSixPointWeights(shifted - cell, w);
    // w[m] is the weight at distance (frac + 2 - m); distance r corresponds to m = 2 - (cell - 3) = 5 - cell.
    return w[5 - cell];
}

// Out of line, so that the weights keep a small frame.
__attribute__((noinline, cold)) void PeskinKernel::refuseCoordinate(double x) const {
    std::ostringstream m;
    m << "kernel " << name() << ": coordinate " << x << " (grid units) cannot be located; it must be finite with |x| <= " << MaxCoordinate;
    throw Error(m.str());
}

void PeskinKernel::weights(double x, int& first, double* w) const {
    // The first point's index comes from floor(x): a NaN, an infinity or a value beyond int would make it undefined
    // (and an index read out of any array). One comparison per stencil axis.
    checkCoordinate(x);
    selmKernelWeights((int) type_, x, &first, w);
}

} // namespace SELM
