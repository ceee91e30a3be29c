#include "selm/BandedLDLT.h"
#include "selm/Error.h"
#include <string>

namespace SELM {

void BandedLDLT::factor(int n, int bandwidth, const std::function<double(int, int)>& entry) {
    n_ = n;
    b_ = bandwidth;
    factor_.assign((std::size_t) n * (bandwidth + 1), 0.0);
    std::vector<double> d(n);
    for (int i = 0; i < n; i++) {
        const int j0 = (i > b_ ? i - b_ : 0);
        for (int j = j0; j < i; j++) {
            double sum = entry(i, j);
            for (int k = j0; k < j; k++)
                if (j - k <= b_)
                    sum -= lower(i, k) * lower(j, k) * d[k];
            lower(i, j) = sum / d[j];
        }
        double diag = entry(i, i);
        for (int k = j0; k < i; k++)
            diag -= lower(i, k) * lower(i, k) * d[k];
        if (!(diag > 0.0))
            throw Error("banded Stokes factor is not positive definite (pivot " + std::to_string(i) + ")");
        d[i] = diag;
        factor_[(std::size_t) i * (b_ + 1)] = 1.0 / diag;
    }
}

} // namespace SELM
