#include "selm/Lanczos.h"
#include "selm/GridFields.h"
#include <algorithm>
#include <cmath>

namespace SELM {

using OpenMM::Vec3;

Eigen::VectorXd lanczosRitzValues(const ParticleOperator& apply, std::vector<Vec3> q, int steps) {
    const std::size_t n = q.size();
    const int m = (int) std::min<std::size_t>(steps, 3 * n);
    if (m == 0)
        return Eigen::VectorXd();
    const double norm = std::sqrt(dot(q, q));
    for (Vec3& x : q)
        x *= 1.0 / norm;
    std::vector<std::vector<Vec3>> basis;
    std::vector<Vec3> w;
    Eigen::MatrixXd T = Eigen::MatrixXd::Zero(m, m);
    int k = 0;
    for (; k < m; k++) {
        basis.push_back(q);
        apply(q, w);
        for (int pass = 0; pass < 2; pass++)
            for (int j = 0; j <= k; j++) {
                const double c = dot(w, basis[j]);
                if (pass == 0 && j >= k - 1)
                    T(j, k) = T(k, j) = c;
                for (std::size_t i = 0; i < n; i++)
                    w[i] -= basis[j][i] * c;
            }
        const double beta = std::sqrt(dot(w, w));
        if (k + 1 < m)
            T(k + 1, k) = T(k, k + 1) = beta;
        if (beta <= 1e-14 * std::abs(T(k, k)))
            break;
        for (std::size_t i = 0; i < n; i++)
            q[i] = w[i] * (1.0 / beta);
    }
    const int size = std::min(k + 1, m);
    return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(T.topLeftCorner(size, size)).eigenvalues();
}

double lanczosLargestEigenvalue(const ParticleOperator& apply, std::size_t n, int steps) {
    if (n == 0)
        return 0.0;
    std::vector<OpenMM::Vec3> start(n);
    for (std::size_t p = 0; p < n; p++)
        start[p] = OpenMM::Vec3(1.0 + 0.37 * std::sin(1.0 + p), 1.0 + 0.29 * std::cos(2.0 + p), 1.0 + 0.31 * std::sin(3.0 * p + 0.5));
    return lanczosRitzValues(apply, start, steps).maxCoeff();
}

} // namespace SELM
