#ifndef SELM_ERROR_H_
#define SELM_ERROR_H_

#include <stdexcept>
#include <string>

namespace SELM {

/**
 * What the core throws for bad input and for a run that went wrong (unstable, a particle outside the channel).
 * The message says what and why but not who: the API layer rethrows it as OpenMM::OpenMMException with the
 * integrator's name in front, so the core needs nothing of OpenMM's plumbing to report an error.
 */
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& message) : std::runtime_error(message) {}
};

} // namespace SELM

#endif
