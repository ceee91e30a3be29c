#include "selm/ConjugateGradients.h"
#include <sstream>

namespace SELM {

std::string conjugateGradientFailure(const ConjugateGradientResult& result, double tolerance) {
    if (result.status == ConjugateGradientResult::Status::NotFinite)
        return "the drag exchange produced a non-finite residual; the state is not finite";
    std::ostringstream m;
    m << "the drag exchange did not converge in " << result.iterations << " iterations (relative residual " << result.residualNorm / result.rhsNorm
      << ", tolerance " << tolerance << ")";
    return m.str();
}

} // namespace SELM
