#ifndef SELM_TEST_RANDOM_FIELDS_H_
#define SELM_TEST_RANDOM_FIELDS_H_

// Standard-normal test inputs: face fields and particle vectors.

#include "selm/GridFields.h"
#include <random>
#include <vector>

namespace SELM {
namespace Test {

inline FaceField randomFaceField(const ChannelGrid& g, std::mt19937& rng) {
    std::normal_distribution<double> normal;
    FaceField f(g);
    for (int c = 0; c < 3; c++)
        for (double& x : f[c])
            x = normal(rng);
    return f;
}

inline std::vector<OpenMM::Vec3> randomVectors(std::size_t n, std::mt19937& rng) {
    std::normal_distribution<double> normal;
    std::vector<OpenMM::Vec3> v(n);
    for (OpenMM::Vec3& x : v)
        x = OpenMM::Vec3(normal(rng), normal(rng), normal(rng));
    return v;
}

} // namespace Test
} // namespace SELM

#endif
