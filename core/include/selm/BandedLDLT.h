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
    int bandwidth() const { return b_; }
    /** The factor row by row, [1/d_i, l_i,i-1, ..., l_i,i-b] (bandwidth() + 1 numbers a row): for solves run elsewhere (a device). */
    const std::vector<double>& rows() const { return factor_; }

    template <class T>
    void solve(T* x) const {
        if (b_ == 1)
            solveBand<1>(x);
        else if (b_ == 2)
            solveBand<2>(x);
        else
            solveGeneral(x);
    }

    /**
     * Solves Lanes systems at once, factors[j] x[j] = b[j] in place; the factors must share size and bandwidth.
     * The recurrences of a solve are chains of dependent multiply-adds; run side by side they overlap.
     */
    template <int Lanes, class T>
    static void solveTogether(const BandedLDLT* const* factors, T* const* x) {
        const int b = factors[0]->b_;
        if (b == 1)
            solveBandTogether<1, Lanes>(factors, x);
        else if (b == 2)
            solveBandTogether<2, Lanes>(factors, x);
        else
            for (int j = 0; j < Lanes; j++)
                factors[j]->solve(x[j]);
    }

private:
    template <int B, int Lanes, class T>
    static void solveBandTogether(const BandedLDLT* const* factors, T* const* x) {
        const int n = factors[0]->n_;
        const double* f[Lanes];
        for (int j = 0; j < Lanes; j++)
            f[j] = factors[j]->factor_.data();
        for (int i = 1; i < n; i++)
            for (int j = 0; j < Lanes; j++) {
                const double* row = f[j] + (std::size_t) i * (B + 1);
                for (int d = 1; d <= B && d <= i; d++)
                    x[j][i] -= row[d] * x[j][i - d];
            }
        for (int i = 0; i < n; i++)
            for (int j = 0; j < Lanes; j++)
                x[j][i] *= f[j][(std::size_t) i * (B + 1)];
        for (int i = n - 2; i >= 0; i--)
            for (int j = 0; j < Lanes; j++)
                for (int d = 1; d <= B && i + d < n; d++)
                    x[j][i] -= f[j][(std::size_t) (i + d) * (B + 1) + d] * x[j][i + d];
    }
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
