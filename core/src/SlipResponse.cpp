#include "selm/SlipResponse.h"
#include <Eigen/Dense>
#include <cmath>

namespace SELM {

using OpenMM::Vec3;

SlipResponse::SlipResponse(const KernelCoupling& coupling, PressureProjection& projection, double fluidDensity)
    : coupling_(coupling), projection_(projection), inverseDensity_(1.0 / fluidDensity), scratch_(coupling.grid()) {}

void SlipResponse::apply(const std::vector<double>& inverseMass, const std::vector<Vec3>& q, std::vector<Vec3>& out, FaceField& fluidShare) {
    fluidShare.resize(coupling_.grid());
    coupling_.spread(q, fluidShare);
    projection_.project(fluidShare);
    coupling_.interpolate(fluidShare, interpolated_);
    out.resize(q.size());
    for (std::size_t p = 0; p < q.size(); p++)
        out[p] = q[p] * inverseMass[p] + interpolated_[p] * inverseDensity_;
}

double SlipResponse::largestEigenvalue(const std::vector<double>& inverseMass, int iterations) {
    const std::size_t n = inverseMass.size();
    if (n == 0)
        return 0.0;
    // Lanczos with full reorthogonalisation: a few dozen products give the top Ritz value to high accuracy.
    const int m = (int) std::min<std::size_t>(iterations, 3 * n);
    std::vector<std::vector<Vec3>> basis;
    std::vector<Vec3> q(n), w;
    for (std::size_t p = 0; p < n; p++)
        q[p] = Vec3(1.0 + 0.37 * std::sin(1.0 + p), 1.0 + 0.29 * std::cos(2.0 + p), 1.0 + 0.31 * std::sin(3.0 * p + 0.5));
    auto dotv = [](const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
        double s = 0.0;
        for (std::size_t i = 0; i < a.size(); i++)
            s += a[i].dot(b[i]);
        return s;
    };
    double norm = std::sqrt(dotv(q, q));
    for (auto& x : q)
        x *= 1.0 / norm;
    Eigen::MatrixXd T = Eigen::MatrixXd::Zero(m, m);
    int k = 0;
    for (; k < m; k++) {
        basis.push_back(q);
        apply(inverseMass, q, w, scratch_);
        for (int pass = 0; pass < 2; pass++)
            for (int j = 0; j <= k; j++) {
                const double c = dotv(w, basis[j]);
                if (pass == 0 && j >= k - 1)
                    T(j, k) = T(k, j) = c;
                for (std::size_t i = 0; i < n; i++)
                    w[i] -= basis[j][i] * c;
            }
        const double beta = std::sqrt(dotv(w, w));
        if (k + 1 < m)
            T(k + 1, k) = T(k, k + 1) = beta;
        if (beta <= 1e-14 * std::abs(T(k, k)))
            break;
        for (std::size_t i = 0; i < n; i++)
            q[i] = w[i] * (1.0 / beta);
    }
    const int size = std::min(k + 1, m);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(T.topLeftCorner(size, size));
    return eig.eigenvalues().maxCoeff();
}

} // namespace SELM
