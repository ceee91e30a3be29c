#include "selm/GridFields.h"
#include "selm/Vectorised.h"
#include <cmath>

namespace SELM {

SELM_VECTORISED void addScaled(FaceField& self, double a, const FaceField& x) {
    for (int c = 0; c < 3; c++) {
        double* __restrict s = self[c].data();
        const double* __restrict xs = x[c].data();
        const std::size_t n = self[c].size();
        for (std::size_t i = 0; i < n; i++)
            s[i] += a * xs[i];
    }
}

double dot(const FaceField& a, const FaceField& b) {
    double sum = 0.0;
    for (int c = 0; c < 3; c++)
        for (std::size_t i = 0; i < a[c].size(); i++)
            sum += a[c][i] * b[c][i];
    return sum;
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
