#ifndef SELM_BENCH_RANDOM_TRIMERS_H_
#define SELM_BENCH_RANDOM_TRIMERS_H_

#include <cmath>
#include <openmm/Vec3.h>
#include <random>
#include <vector>

// Trimers as in Sec. 5.5 for the benchmarks: three beads 1 nm apart on a line of random direction (overlap
// ignored), centres uniform in the 60 x 30 nm cross-section and the channel's middle 16 nm, so that neighbours in
// column order write the same grid columns, as they do in the dense scene.
inline std::vector<OpenMM::Vec3> randomTrimers(int numTrimers, unsigned seed = 2) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> uniform(0, 1);
    std::normal_distribution<double> normal;
    std::vector<OpenMM::Vec3> x;
    for (int t = 0; t < numTrimers; t++) {
        const OpenMM::Vec3 centre(60 * uniform(rng), 30 * uniform(rng), 2 + 16 * uniform(rng));
        OpenMM::Vec3 d(normal(rng), normal(rng), normal(rng));
        d *= 1.0 / std::sqrt(d.dot(d));
        for (int b = -1; b <= 1; b++)
            x.push_back(centre + d * b);
    }
    return x;
}

#endif
