# The CPU platform derives from the Reference platform, so the Reference kernel plugin registers itself on
# it and the CPU platform runs the same numerics core. A CPU-specific kernel (threads, measured FFTW plans)
# belongs here.
