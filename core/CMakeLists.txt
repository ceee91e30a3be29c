# The numerics core: grid, operators, transforms, projection, thermal forcing, kernel, drag exchange and
# time scheme. Every platform kernel uses it; it knows nothing of OpenMM's plumbing.
add_library(SELMCore OBJECT
    src/AvailableCpus.cpp
    src/BackgroundFluidStep.cpp
    src/BandedLDLT.cpp
    src/ChannelCheckpoint.cpp
    src/ChannelDynamics.cpp
    src/ChannelFlow.cpp
    src/CheckpointFormat.cpp
    src/ChannelParameters.cpp
    src/ChannelTransforms.cpp
    src/ColumnOrder.cpp
    src/ConjugateGradients.cpp
    src/CouplingLoops.cpp
    src/CoupledParticles.cpp
    src/DragExchange.cpp
    src/FluidScheme.cpp
    src/GridFields.cpp
    src/HostChannelDynamics.cpp
    src/HostStepBackend.cpp
    src/ImpulseSolver.cpp
    src/InertialSplitting.cpp
    src/KernelCoupling.cpp
    src/KernelStencil.cpp
    src/Lanczos.cpp
    src/ModeStokesSolver.cpp
    src/OverdampedStokesStep.cpp
    src/Parallel.cpp
    src/ParticleDrags.cpp
    src/PeskinKernel.cpp
    src/PressureProjection.cpp
    src/RandomStream.cpp
    src/SchemeNames.cpp
    src/SlipResponse.cpp
    src/SpectralThermalForcing.cpp
    src/StabilityLimits.cpp
    src/StaggeredOperators.cpp
    src/StateChecks.cpp
    src/SteadyVelocityProbe.cpp
    src/StepBackend.cpp
    src/StepNoise.cpp
    src/StochasticStressForcing.cpp
    src/ThermalForcing.cpp
    src/TimeStepScheme.cpp
    src/WallShearStress.cpp)
target_include_directories(SELMCore PUBLIC include ${FFTW_INCLUDE_DIR})
target_link_libraries(SELMCore PUBLIC OpenMM::OpenMM Eigen3::Eigen ${FFTW_THREADS_LIBRARY} ${FFTW_LIBRARY} Threads::Threads)
