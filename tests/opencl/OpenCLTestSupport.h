#ifndef SELM_OPENCL_TEST_SUPPORT_H_
#define SELM_OPENCL_TEST_SUPPORT_H_

// What the OpenCL tests share: whether OpenMM has an OpenCL platform here, with the SELM kernels registered on it.

#include "../reference/SELMTestSystems.h"
#include <gtest/gtest.h>
#include <map>
#include <string>

extern "C" void registerSELMOpenCLKernelFactories();

namespace SELM {
namespace Test {

/** Whether OpenMM has an OpenCL platform on this machine (an OpenCL driver is installed); registers the SELM kernels. */
inline bool openclAvailable() {
    loadPlugins();
    static const bool available = [] {
        registerSELMOpenCLKernelFactories();
        try {
            OpenMM::Platform::getPlatformByName("OpenCL");
            return true;
        } catch (const OpenMM::OpenMMException&) {
            return false;
        }
    }();
    return available;
}

/** A platform's properties: on OpenCL its Precision. */
inline std::map<std::string, std::string> properties(const std::string& platform, const std::string& precision = "double") {
    if (platform == "OpenCL")
        return {{"Precision", precision}};
    return {};
}

} // namespace Test
} // namespace SELM

#define REQUIRE_OPENCL()                                                                                                \
    if (!SELM::Test::openclAvailable())                                                                                \
    GTEST_SKIP() << "OpenMM has no OpenCL platform on this machine (no OpenCL driver: apt-get install pocl-opencl-icd)"

#endif
