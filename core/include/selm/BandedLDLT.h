#ifndef SELM_BANDED_LDLT_H_
#define SELM_BANDED_LDLT_H_

#include <functional>
#include <vector>

namespace SELM {

/**
 * LDL^T factorisation of a small symmetric positive-definite banded matrix (no pivoting needed for SPD).
 * Factor once in initialize; solve costs O(n * bandwidth) and works on real or complex right-hand sides.
 */
class BandedLDLT {
public:
    /** entry(i, j) is A(i, j) for 0 <= i - j <= bandwidth. Throws if A is not positive definite. */
    void factor(int n, int bandwidth, const std::function<double(int, int)>& entry);
    int size() const { return n_; }

    template <class T>
    void solve(T* x) const {
        for (int i = 0; i < n_; i++)
            for (int j = (i > b_ ? i - b_ : 0); j < i; j++)
                x[i] -= lower(i, j) * x[j];
        for (int i = 0; i < n_; i++)
            x[i] /= d_[i];
        for (int i = n_ - 1; i >= 0; i--)
            for (int j = i + 1; j <= i + b_ && j < n_; j++)
                x[i] -= lower(j, i) * x[j];
    }

private:
    double lower(int i, int j) const { return l_[(std::size_t) i * b_ + (i - j - 1)]; }
    double& lower(int i, int j) { return l_[(std::size_t) i * b_ + (i - j - 1)]; }
    int n_ = 0, b_ = 0;
    std::vector<double> d_, l_;
};

} // namespace SELM

#endif
