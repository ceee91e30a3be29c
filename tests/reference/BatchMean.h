#ifndef SELM_TEST_BATCH_MEAN_H_
#define SELM_TEST_BATCH_MEAN_H_

// The mean of a time series and its standard error from batch means, for the statistical tests.

#include <cmath>
#include <cstddef>
#include <vector>

namespace SELM {
namespace Test {

struct BatchMean {
    std::vector<double> samples;
    void add(double x) { samples.push_back(x); }
    double mean() const {
        double s = 0;
        for (double x : samples)
            s += x;
        return s / samples.size();
    }
    /** Standard error from 20 batch means (the samples are correlated in time). */
    double standardError() const {
        const int batches = 20;
        const std::size_t perBatch = samples.size() / batches;
        std::vector<double> means(batches, 0.0);
        for (int b = 0; b < batches; b++) {
            for (std::size_t i = 0; i < perBatch; i++)
                means[b] += samples[b * perBatch + i];
            means[b] /= perBatch;
        }
        double m = 0, v = 0;
        for (double x : means)
            m += x / batches;
        for (double x : means)
            v += (x - m) * (x - m) / (batches - 1);
        return std::sqrt(v / batches);
    }
};

} // namespace Test
} // namespace SELM

#endif
