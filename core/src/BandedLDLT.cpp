#include "selm/BandedLDLT.h"
#include <openmm/OpenMMException.h>
#include <string>

namespace SELM {

void BandedLDLT::factor(int n, int bandwidth, const std::function<double(int, int)>& entry) {
    n_ = n;
    b_ = bandwidth;
    d_.assign(n, 0.0);
    l_.assign((std::size_t) n * (bandwidth > 0 ? bandwidth : 1), 0.0);
    for (int i = 0; i < n; i++) {
        const int j0 = (i > b_ ? i - b_ : 0);
        for (int j = j0; j < i; j++) {
            double sum = entry(i, j);
            for (int k = j0; k < j; k++)
                if (j - k <= b_)
                    sum -= lower(i, k) * lower(j, k) * d_[k];
            lower(i, j) = sum / d_[j];
        }
        double diag = entry(i, i);
        for (int k = j0; k < i; k++)
            diag -= lower(i, k) * lower(i, k) * d_[k];
        if (!(diag > 0.0))
            throw OpenMM::OpenMMException("SELM: banded Stokes factor is not positive definite (pivot " + std::to_string(i) + ")");
        d_[i] = diag;
    }
}

} // namespace SELM
