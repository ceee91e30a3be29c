#ifndef SELM_BENCH_CLCOUNT_H
#define SELM_BENCH_CLCOUNT_H
// What a process asks of its OpenCL device, counted by libselmclcount (CLCount.cpp): a program linked against that
// library (ahead of the ICD loader, which OpenMM's OpenCL plugin brings in when it is loaded) sees every OpenCL call
// of the plugins it loads pass through it.

extern "C" {
struct SelmClCounts {
    long launches;       // clEnqueueNDRangeKernel and clEnqueueTask
    long reads, readsBlocking, writes, writesBlocking;
    long maps, mapsBlocking;
    long finishes, waits;  // clFinish, clWaitForEvents
    long bytesRead, bytesWritten;
};
/** The counts since the process started. */
void selmClCountsRead(SelmClCounts* counts);
}

/** The calls that make the host wait for the device: blocking reads, writes and maps, finishes and waits. */
inline long selmClSynchronisations(const SelmClCounts& c) { return c.readsBlocking + c.writesBlocking + c.mapsBlocking + c.finishes + c.waits; }

#endif
