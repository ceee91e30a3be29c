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

} // namespace SELM
