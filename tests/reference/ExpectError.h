#ifndef SELM_TEST_EXPECT_ERROR_H_
#define SELM_TEST_EXPECT_ERROR_H_

#include "openmm/OpenMMException.h"
#include <gtest/gtest.h>
#include <string>
#include <vector>

namespace SELM {
namespace Test {

// Runs f and checks that it throws an OpenMMException whose message contains every fragment.
template <class F>
void expectError(F f, const std::vector<std::string>& fragments) {
    try {
        f();
        ADD_FAILURE() << "no exception; expected one mentioning '" << fragments[0] << "'";
    } catch (const OpenMM::OpenMMException& e) {
        const std::string message = e.what();
        for (const std::string& s : fragments)
            EXPECT_NE(message.find(s), std::string::npos) << "'" << s << "' not in: " << message;
    }
}

} // namespace Test
} // namespace SELM

#endif
