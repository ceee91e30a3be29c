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

// Bao, Kaye & Peskin (2016): for the fractional offset r in [0, 1) the six weights of the points at
// distances r+2, r+1, r, r-1, r-2, r-3 follow from the moment conditions and one quadratic equation.
void sixPointWeights(double r, double* w) {
    const double K = 59.0 / 60.0 - std::sqrt(29.0) / 20.0;
    const double r2 = r * r, r3 = r2 * r;
    const double alpha = 28.0;
    const double beta = 9.0 / 4.0 - 1.5 * (K + r2) + (22.0 / 3.0 - 7.0 * K) * r - (7.0 / 3.0) * r3;
    const double gamma = 0.25 * ((161.0 / 36.0 - 59.0 / 6.0 * K + 5.0 * K * K) * 0.5 * r2 + (-109.0 / 24.0 + 5.0 * K) / 3.0 * r2 * r2 + (5.0 / 18.0) * r3 * r3);
    const double pm3 = (-beta + std::sqrt(std::max(0.0, beta * beta - 4.0 * alpha * gamma))) / (2.0 * alpha);  // sign(3/2 - K) = +1
    w[5] = pm3;
    w[4] = -3.0 * pm3 - 1.0 / 16.0 + 0.125 * (K + r2) + (3.0 * K - 1.0) * r / 12.0 + r3 / 12.0;
    w[3] = 2.0 * pm3 + 0.25 + (4.0 - 3.0 * K) * r / 6.0 - r3 / 6.0;
    w[2] = 2.0 * pm3 + 5.0 / 8.0 - 0.25 * (K + r2);
    w[1] = -3.0 * pm3 + 0.25 - (4.0 - 3.0 * K) * r / 6.0 + r3 / 6.0;
    w[0] = pm3 - 1.0 / 16.0 + 0.125 * (K + r2) - (3.0 * K - 1.0) * r / 12.0 - r3 / 12.0;
}

// Out of line, so that the weights keep a small frame.
[[noreturn]] __attribute__((noinline, cold)) void refuseCoordinate(const std::string& kernel, double x) {
    std::ostringstream m;
    m << "kernel " << kernel << ": coordinate " << x << " (grid units) cannot be located; it must be finite with |x| <= " << PeskinKernel::MaxCoordinate;
    throw Error(m.str());
}

} // namespace

PeskinKernel::PeskinKernel(Type type) : type_(type), width_(type == Type::ThreePoint ? 3 : type == Type::FourPoint ? 4 : 6) {}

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
    sixPointWeights(shifted - cell, w);
    // w[m] is the weight at distance (frac + 2 - m); distance r corresponds to m = 2 - (cell - 3) = 5 - cell.
    return w[5 - cell];
}

void PeskinKernel::weights(double x, int& first, double* w) const {
    // The first point's index comes from floor(x): a NaN, an infinity or a value beyond int would make it undefined
    // (and an index read out of any array). One comparison per stencil axis.
    if (!(std::abs(x) <= MaxCoordinate))
        refuseCoordinate(name(), x);
    if (type_ == Type::SixPoint) {
        const double base = std::floor(x);
        first = (int) base - 2;
        sixPointWeights(x - base, w);
        return;
    }
    // The square roots of the inner and outer branches are the same at every point of a stencil, so one
    // evaluation gives all the weights (the per-point phi would take one per point).
    if (type_ == Type::FourPoint) {
        const double base = std::floor(x), r = x - base;  // distances r+1, r, 1-r, 2-r
        const double q = std::sqrt(1.0 + 4.0 * r - 4.0 * r * r);
        first = (int) base - 1;
        w[0] = (3.0 - 2.0 * r - q) / 8.0;
        w[1] = (3.0 - 2.0 * r + q) / 8.0;
        w[2] = (1.0 + 2.0 * r + q) / 8.0;
        w[3] = (1.0 + 2.0 * r - q) / 8.0;
        return;
    }
    first = (int) std::floor(x - 0.5);
    const double t = x - (first + 1);  // in [-1/2, 1/2): distances 1+t, t, 1-t
    const double q = std::sqrt(1.0 - 3.0 * t * t);
    w[0] = (2.0 - 3.0 * t - q) / 6.0;
    w[1] = (1.0 + q) / 3.0;
    w[2] = (2.0 + 3.0 * t - q) / 6.0;
}

} // namespace SELM
