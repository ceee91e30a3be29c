#ifndef SELM_BENCH_DENSE_CONJUGATE_GRADIENT_H_
#define SELM_BENCH_DENSE_CONJUGATE_GRADIENT_H_

#include <Eigen/Dense>
#include <functional>

// Preconditioned CG on an SPD matrix (dense, or diagonal: an Eigen type with A * vector), as the benchmarks compare
// preconditioners: the iterations to a relative residual |r| <= tolerance |b| from x = 0 (-1 if 1000 do not reach it).
using Preconditioner = std::function<Eigen::VectorXd(const Eigen::VectorXd&)>;

template <class Matrix>
int conjugateGradientIterations(const Matrix& A, const Eigen::VectorXd& b, const Preconditioner& precondition, double tolerance) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(b.size()), r = b, z = precondition(r), d = z;
    double rz = r.dot(z);
    for (int iteration = 1; iteration <= 1000; iteration++) {
        const Eigen::VectorXd q = A * d;
        const double alpha = rz / d.dot(q);
        x += alpha * d;
        r -= alpha * q;
        if (r.norm() <= tolerance * b.norm())
            return iteration;
        z = precondition(r);
        const double rzNew = r.dot(z);
        d = z + (rzNew / rz) * d;
        rz = rzNew;
    }
    return -1;
}

#endif
