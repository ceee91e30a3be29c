#ifndef OPENMM_SELM_CORE_ERRORS_H_
#define OPENMM_SELM_CORE_ERRORS_H_

#include "openmm/OpenMMException.h"
#include "selm/Error.h"
#include <string>

namespace SELM {

/**
 * Runs a call into the numerics core and rethrows the core's Error as the OpenMMException users see, with the
 * integrator's name in front (the core's messages do not name it).
 */
template <class Call>
auto callCore(Call&& call) -> decltype(call()) {
    try {
        return call();
    } catch (const Error& e) {
        throw OpenMM::OpenMMException(std::string("SELMChannelIntegrator: ") + e.what());
    }
}

} // namespace SELM

#endif
