/*
 * Portable numerics: plain functions written once and compiled twice, as C++ by the core (the host backend) and
 * as OpenMM's common kernel dialect by the device backend (platforms/common embeds these headers into its
 * programs, which define SELM_DEVICE_CODE). They use only what both languages share: double, 32- and 64-bit
 * unsigned integers, pointers to private arrays (and to global tables, SELM_GLOBAL), sqrt, floor, fabs, exp, log;
 * no namespaces, references, templates or the standard library.
 */
#ifndef SELM_PORTABLE_H_
#define SELM_PORTABLE_H_

#ifdef SELM_DEVICE_CODE
#define SELM_PORTABLE DEVICE
#define SELM_PORTABLE_RARE DEVICE
#define SELM_GLOBAL GLOBAL
typedef unsigned int selm_uint32;
typedef mm_ulong selm_uint64;
#else
#include <math.h>
#include <stdint.h>
#define SELM_PORTABLE inline
/* A rare path kept out of line on the host, so that the common path around it stays small enough to inline. */
#define SELM_PORTABLE_RARE __attribute__((noinline, cold)) inline
#define SELM_GLOBAL
typedef uint32_t selm_uint32;
typedef uint64_t selm_uint64;
#endif

#endif
