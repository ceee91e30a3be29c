// Every SELM program: no contraction of a * b + c into one fused operation, so that the device rounds as the
// core does on the host (whose build does not contract), and the differences stay at round-off.
#pragma OPENCL FP_CONTRACT OFF
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
