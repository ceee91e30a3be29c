#ifndef SELM_STAGGERED_OPERATORS_H_
#define SELM_STAGGERED_OPERATORS_H_

#include "selm/GridFields.h"
#include "selm/Parallel.h"

namespace SELM {

/**
 * The discrete operators of the paper's Eqs. (12)-(15) on the channel grid, with the wall rows
 * built in: w vanishes on the wall faces, and u, v are odd about the walls (ghost value -u), which
 * is what makes the face Laplacian diagonal in the DST-II basis of Appendix A.
 */
namespace StaggeredOperators {

/** (D u)_cell = sum_d (u_{cell+e_d/2} - u_{cell-e_d/2}) / h   (Eq. 12). */
void divergence(const ChannelGrid& g, const FaceField& u, CellField& div, const Parallel& parallel = Parallel::serial());
/** The same on the cells of the x rows [first, last) only (div already sized); reads u's rows first to last. */
void divergence(const ChannelGrid& g, const FaceField& u, CellField& div, int first, int last);

/** G = -D^T: (G p)_face = (p_{cell on the + side} - p_{cell on the - side}) / h (Eq. 13); no wall rows (Eq. 23). */
void gradient(const ChannelGrid& g, const CellField& p, FaceField& grad, const Parallel& parallel = Parallel::serial());

/** out += scale * G p (the projection's correction, without a gradient field of its own). */
void addGradient(const ChannelGrid& g, const CellField& p, double scale, FaceField& out, const Parallel& parallel = Parallel::serial());
/** The same on the faces of the x rows [first, last) only; reads p's rows first - 1 to last - 1. */
void addGradient(const ChannelGrid& g, const CellField& p, double scale, FaceField& out, int first, int last);

/** out = a * out + b * Lf u, with Lf the face Laplacian of Eq. (14) and its no-slip wall rows. */
void applyFaceLaplacian(const ChannelGrid& g, const FaceField& u, double b, FaceField& out, double a = 0.0, const Parallel& parallel = Parallel::serial());

} // namespace StaggeredOperators
} // namespace SELM

#endif
