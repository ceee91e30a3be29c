/*
 * Portable numerics: plain functions written once and compiled twice, as C++ by the core (the host backend) and
 * as OpenMM's common kernel dialect by the device backend (platforms/common embeds these headers into its
 * programs, which define SELM_DEVICE_CODE). They use only what both languages share: double, int, pointers to
 * private arrays, sqrt, floor, fabs, exp, log; no namespaces, references, templates or the standard library.
 */
#ifndef SELM_PORTABLE_H_
#define SELM_PORTABLE_H_

#ifdef SELM_DEVICE_CODE
#define SELM_PORTABLE DEVICE
#else
#include <math.h>
#define SELM_PORTABLE inline
#endif

#endif
