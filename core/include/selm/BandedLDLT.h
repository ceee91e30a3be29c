#ifndef SELM_BANDED_LDLT_H_
#define SELM_BANDED_LDLT_H_

#include <functional>
#include <vector>

namespace SELM {

/**
 * LDL^T factorisation of a small symmetric positive-definite banded matrix (no pivoting needed for SPD).
 * Factor once in initialize; solve costs O(n * bandwidth) and works on real or complex right-hand sides.
 * The factor is kept row by row, [1/d_i, l_i,i-1, ..., l_i,i-b], so a solve streams through one array.
 */
class BandedLDLT {
public:
    /** entry(i, j) is A(i, j) for 0 <= i - j <= bandwidth. Throws if A is not positive definite. */
    void factor(int n, int bandwidth, const std::function<double(int, int)>& entry);
    int size() const { return n_; }

    template <class T>
    void solve(T* x) const {
        if (b_ == 1)
            solveBand<1>(x);
        else if (b_ == 2)
            solveBand<2>(x);
        else
            solveGeneral(x);
    }

private:
    template <int B, class T>
    void solveBand(T* x) const {
        const double* f = factor_.data();
        for (int i = 1; i < n_; i++) {
            const double* row = f + (std::size_t) i * (B + 1);
            for (int d = 1; d <= B && d <= i; d++)
                x[i] -= row[d] * x[i - d];
        }
        for (int i = 0; i < n_; i++)
            x[i] *= f[(std::size_t) i * (B + 1)];
        for (int i = n_ - 2; i >= 0; i--)
            for (int d = 1; d <= B && i + d < n_; d++)
                x[i] -= f[(std::size_t) (i + d) * (B + 1) + d] * x[i + d];
    }
    template <class T>
    void solveGeneral(T* x) const {
        for (int i = 0; i < n_; i++)
            for (int j = (i > b_ ? i - b_ : 0); j < i; j++)
                x[i] -= lower(i, j) * x[j];
        for (int i = 0; i < n_; i++)
            x[i] *= factor_[(std::size_t) i * (b_ + 1)];
        for (int i = n_ - 1; i >= 0; i--)
            for (int j = i + 1; j <= i + b_ && j < n_; j++)
                x[i] -= lower(j, i) * x[j];
    }
    double lower(int i, int j) const { return factor_[(std::size_t) i * (b_ + 1) + (i - j)]; }
    double& lower(int i, int j) { return factor_[(std::size_t) i * (b_ + 1) + (i - j)]; }
    int n_ = 0, b_ = 0;
    std::vector<double> factor_;
};

} // namespace SELM

#endif
