// libselmclcount: counts the OpenCL calls of a process (kernel launches; reads, writes and maps with their blocking
// flag and bytes; finishes; waits) by defining the loader's entry points and passing each call on to the real loader,
// libOpenCL.so.1. A library the program links (a DT_NEEDED entry) comes before the loader in the global symbol scope,
// so the OpenCL plugins OpenMM dlopens later bind to these definitions, as with LD_PRELOAD, without the environment
// variable. The loader is resolved with dlopen and not RTLD_NEXT: it is loaded after this library, by the plugins.
#define CL_TARGET_OPENCL_VERSION 120
#include "CLCount.h"
#include <CL/cl.h>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <dlfcn.h>

namespace {
std::atomic<long> launches{0}, reads{0}, readsBlocking{0}, writes{0}, writesBlocking{0}, maps{0}, mapsBlocking{0}, finishes{0}, waits{0},
    bytesRead{0}, bytesWritten{0};

void* loader() {
    static void* handle = [] {
        void* h = dlopen("libOpenCL.so.1", RTLD_NOW | RTLD_NOLOAD);
        return h ? h : dlopen("libOpenCL.so.1", RTLD_NOW);
    }();
    return handle;
}

// The loader's own definition of the entry point this function stands for; aborts, saying why, if there is none (a
// call reached here, so a plugin was linked against a loader: one that cannot be opened now is a broken install).
template <typename F> F real(const char* name) {
    void* h = loader();
    void* f = h ? dlsym(h, name) : nullptr;
    if (!f) {
        std::fprintf(stderr, "libselmclcount: no %s in the OpenCL ICD loader libOpenCL.so.1 (%s)\n", name, h ? "symbol missing" : dlerror());
        std::abort();
    }
    return reinterpret_cast<F>(f);
}
#define REAL(name) static const auto realFunction = real<decltype(&name)>(#name)
} // namespace

extern "C" {

void selmClCountsRead(SelmClCounts* c) {
    c->launches = launches;
    c->reads = reads;
    c->readsBlocking = readsBlocking;
    c->writes = writes;
    c->writesBlocking = writesBlocking;
    c->maps = maps;
    c->mapsBlocking = mapsBlocking;
    c->finishes = finishes;
    c->waits = waits;
    c->bytesRead = bytesRead;
    c->bytesWritten = bytesWritten;
}

cl_int clEnqueueNDRangeKernel(cl_command_queue q, cl_kernel k, cl_uint dim, const size_t* offset, const size_t* global, const size_t* local,
                              cl_uint numEvents, const cl_event* events, cl_event* event) {
    REAL(clEnqueueNDRangeKernel);
    launches++;
    return realFunction(q, k, dim, offset, global, local, numEvents, events, event);
}

cl_int clEnqueueTask(cl_command_queue q, cl_kernel k, cl_uint numEvents, const cl_event* events, cl_event* event) {
    REAL(clEnqueueTask);
    launches++;
    return realFunction(q, k, numEvents, events, event);
}

cl_int clEnqueueReadBuffer(cl_command_queue q, cl_mem b, cl_bool blocking, size_t offset, size_t size, void* p, cl_uint numEvents,
                           const cl_event* events, cl_event* event) {
    REAL(clEnqueueReadBuffer);
    reads++;
    readsBlocking += blocking ? 1 : 0;
    bytesRead += (long) size;
    return realFunction(q, b, blocking, offset, size, p, numEvents, events, event);
}

cl_int clEnqueueWriteBuffer(cl_command_queue q, cl_mem b, cl_bool blocking, size_t offset, size_t size, const void* p, cl_uint numEvents,
                            const cl_event* events, cl_event* event) {
    REAL(clEnqueueWriteBuffer);
    writes++;
    writesBlocking += blocking ? 1 : 0;
    bytesWritten += (long) size;
    return realFunction(q, b, blocking, offset, size, p, numEvents, events, event);
}

void* clEnqueueMapBuffer(cl_command_queue q, cl_mem b, cl_bool blocking, cl_map_flags flags, size_t offset, size_t size, cl_uint numEvents,
                         const cl_event* events, cl_event* event, cl_int* error) {
    REAL(clEnqueueMapBuffer);
    maps++;
    mapsBlocking += blocking ? 1 : 0;
    return realFunction(q, b, blocking, flags, offset, size, numEvents, events, event, error);
}

cl_int clFinish(cl_command_queue q) {
    REAL(clFinish);
    finishes++;
    return realFunction(q);
}

cl_int clWaitForEvents(cl_uint numEvents, const cl_event* events) {
    REAL(clWaitForEvents);
    waits++;
    return realFunction(numEvents, events);
}
}
