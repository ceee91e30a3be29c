#include "selm/GridFields.h"
#include "selm/Vectorised.h"
#include <cmath>

namespace SELM {

namespace {
SELM_VECTORISED void addScaledRange(double* __restrict s, double a, const double* __restrict xs, std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; i++)
        s[i] += a * xs[i];
}
SELM_VECTORISED void addScaledIntoRange(const double* __restrict y, double a, const double* __restrict xs, double* __restrict out, std::size_t n) {
    for (std::size_t i = 0; i < n; i++)
        out[i] = y[i] + a * xs[i];
}
} // namespace

FaceField fromComponents(const std::vector<double>& u, const std::vector<double>& v, const std::vector<double>& w) {
    FaceField f;
    f[0].assign(u.begin(), u.end());
    f[1].assign(v.begin(), v.end());
    f[2].assign(w.begin(), w.end());
    return f;
}

void toComponents(const FaceField& f, std::vector<double>& u, std::vector<double>& v, std::vector<double>& w) {
    u.assign(f[0].begin(), f[0].end());
    v.assign(f[1].begin(), f[1].end());
    w.assign(f[2].begin(), f[2].end());
}

void addScaledInto(const FaceField& y, double a, const FaceField& x, FaceField& out) {
    for (int c = 0; c < 3; c++)
        addScaledIntoRange(y[c].data(), a, x[c].data(), out[c].data(), y[c].size());
}

void addScaled(FaceField& self, double a, const FaceField& x, const Parallel& parallel) {
    const std::size_t threads = parallel.numThreads();
    parallel.forRange(threads, [&](std::size_t begin, std::size_t end, int) {
        for (std::size_t t = begin; t < end; t++)
            for (int c = 0; c < 3; c++) {
                const std::size_t n = self[c].size();
                addScaledRange(self[c].data(), a, x[c].data(), n * t / threads, n * (t + 1) / threads);
            }
    });
}

SELM_VECTORISED double dot(const FaceField& a, const FaceField& b) {
    // Four partial sums, so that the additions do not wait on each other and the loop vectorises (the
    // summation order is fixed, so the result does not vary from run to run).
    double partial[4] = {0.0, 0.0, 0.0, 0.0};
    for (int c = 0; c < 3; c++) {
        const double* x = a[c].data();
        const double* y = b[c].data();
        const std::size_t n = a[c].size(), whole = n - n % 4;
        for (std::size_t i = 0; i < whole; i += 4)
            for (int k = 0; k < 4; k++)
                partial[k] += x[i + k] * y[i + k];
        for (std::size_t i = whole; i < n; i++)
            partial[i % 4] += x[i] * y[i];
    }
    return (partial[0] + partial[1]) + (partial[2] + partial[3]);
}

double dot(const std::vector<OpenMM::Vec3>& a, const std::vector<OpenMM::Vec3>& b) {
    double s = 0.0;
    for (std::size_t i = 0; i < a.size(); i++)
        s += a[i].dot(b[i]);
    return s;
}

double maxAbs(const FaceField& a) {
    double m = 0.0;
    for (int c = 0; c < 3; c++)
        for (double x : a[c]) {
            if (std::isnan(x))
                return x;
            m = std::max(m, std::abs(x));
        }
    return m;
}

void unpack(const double* flat, FaceField& f) {
    for (int c = 0; c < 3; c++) {
        std::copy(flat, flat + f[c].size(), f[c].begin());
        flat += f[c].size();
    }
}

void pack(const FaceField& f, double* flat) {
    for (int c = 0; c < 3; c++)
        flat = std::copy(f[c].begin(), f[c].end(), flat);
}

} // namespace SELM
