// The counter-based generator: Philox4x32-10 known answers (Random123's kat_vectors), and its normals.
#include "selm/RandomStream.h"
#include <algorithm>
#include <cmath>
#include <gtest/gtest.h>
#include <vector>

using namespace SELM;

TEST(RandomStream, PhiloxKnownAnswers) {
    struct Kat {
        std::uint32_t ctr[4], key[2], expected[4];
    };
    const Kat kats[] = {
        {{0, 0, 0, 0}, {0, 0}, {0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8}},
        {{0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff}, {0xffffffff, 0xffffffff}, {0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd}},
        {{0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344}, {0xa4093822, 0x299f31d0}, {0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1}},
    };
    for (const Kat& k : kats) {
        std::uint32_t out[4];
        RandomStream::philoxBlock(k.ctr, k.key, out);
        for (int i = 0; i < 4; i++)
            EXPECT_EQ(out[i], k.expected[i]);
    }
}

TEST(RandomStream, NormalsAreReproducibleAndIndependentOfHowTheyAreSplit) {
    RandomStream a(42), b(42);
    std::vector<double> x(1001), y(1001);
    a.fillNormals(7, 3, x.size(), x.data());
    b.fillNormals(7, 3, 0, 500, y.data());
    b.fillNormals(7, 3, 500, 501, y.data() + 500);
    for (std::size_t i = 0; i < x.size(); i++)
        EXPECT_EQ(x[i], y[i]);
    std::vector<double> z(1001);
    RandomStream(43).fillNormals(7, 3, z.size(), z.data());
    EXPECT_NE(x[0], z[0]);
}

TEST(RandomStream, NormalMoments) {
    // 2e6 normals: standard errors 7e-4 (mean), 1e-3 (variance), 2.4e-3 (kurtosis/3 - 1 scaled); 5 SE bounds.
    const std::size_t n = 2000000;
    std::vector<double> x(n);
    RandomStream(1).fillNormals(0, 0, n, x.data());
    double m1 = 0, m2 = 0, m4 = 0, lag = 0;
    for (std::size_t i = 0; i < n; i++) {
        m1 += x[i];
        m2 += x[i] * x[i];
        m4 += x[i] * x[i] * x[i] * x[i];
        if (i > 0)
            lag += x[i] * x[i - 1];
    }
    m1 /= n;
    m2 /= n;
    m4 /= n;
    lag /= n - 1;
    EXPECT_NEAR(m1, 0.0, 5 * std::sqrt(1.0 / n));
    EXPECT_NEAR(m2, 1.0, 5 * std::sqrt(2.0 / n));
    EXPECT_NEAR(m4, 3.0, 5 * std::sqrt(96.0 / n));
    EXPECT_NEAR(lag, 0.0, 5 * std::sqrt(1.0 / n));
}

TEST(RandomStream, NormalDistributionFunction) {
    // Kolmogorov-Smirnov against the normal CDF, and the tail mass beyond 3 (the ziggurat's tail and wedges):
    // 2e6 samples, critical KS distance at the 1e-4 level 1.95/sqrt(n); tail SE sqrt(p(1-p)/n) = 3.7e-5.
    const std::size_t n = 2000000;
    std::vector<double> x(n);
    RandomStream(9).fillNormals(3, 1, n, x.data());
    std::sort(x.begin(), x.end());
    double ks = 0;
    for (std::size_t i = 0; i < n; i += 97) {
        const double cdf = 0.5 * std::erfc(-x[i] / std::sqrt(2.0));
        ks = std::max(ks, std::abs(cdf - (i + 0.5) / n));
    }
    EXPECT_LT(ks, 1.95 / std::sqrt((double) n));
    std::size_t beyond3 = 0;
    for (double v : x)
        beyond3 += (std::abs(v) > 3.0);
    const double p = std::erfc(3.0 / std::sqrt(2.0));
    EXPECT_NEAR(beyond3 / (double) n, p, 4 * std::sqrt(p * (1 - p) / n));
}

TEST(RandomStream, BatchedGeneratorReproducesTheBlockByBlockDefinition) {
    // Values from the block-by-block Philox (the known-answer one above) and the ziggurat, recorded before the
    // blocks were batched for vector units: normals i of (seed 1, step 3, stream 2), across chunk boundaries.
    const std::pair<int, double> golden[] = {{0, 0.25257435819944463},  {1, 0.41381155260247388},  {5, 1.124358322359003},
                                             {255, 1.4542658567727922}, {256, 2.6450691423325545}, {511, 0.10662738299868274},
                                             {599, 1.9264250743012048}};
    std::vector<double> x(600);
    RandomStream(1).fillNormals(3, 2, x.size(), x.data());
    for (const auto& g : golden)
        EXPECT_NEAR(x[g.first], g.second, 1e-15 * std::abs(g.second)) << "normal " << g.first;
}
