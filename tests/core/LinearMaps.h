#ifndef SELM_TEST_LINEAR_MAPS_H_
#define SELM_TEST_LINEAR_MAPS_H_

// Dense matrices of the core's linear operators, built column by column from unit vectors, so that
// identities can be checked to round-off on small grids.

#include "selm/GridFields.h"
#include <Eigen/Dense>
#include <functional>

namespace SELM {
namespace Test {

inline Eigen::MatrixXd matrixOf(int numIn, int numOut, const std::function<void(const double*, double*)>& apply) {
    Eigen::MatrixXd m(numOut, numIn);
    std::vector<double> in(numIn, 0.0), out(numOut);
    for (int j = 0; j < numIn; j++) {
        in[j] = 1.0;
        apply(in.data(), out.data());
        for (int i = 0; i < numOut; i++)
            m(i, j) = out[i];
        in[j] = 0.0;
    }
    return m;
}

/** Matrix of a map between face fields. */
inline Eigen::MatrixXd faceMatrix(const ChannelGrid& g, const std::function<void(FaceField&)>& inPlace) {
    const int n = (int) g.numFaces();
    return matrixOf(n, n, [&](const double* in, double* out) {
        FaceField f(g);
        unpack(in, f);
        inPlace(f);
        pack(f, out);
    });
}

inline double relativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / std::max(b.norm(), 1e-300); }

} // namespace Test
} // namespace SELM

#endif
