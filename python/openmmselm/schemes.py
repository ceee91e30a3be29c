"""The names the integrator accepts for each of its options, in the order its error messages list them.

They are here, in plain Python, so that code that only reads saved data can use them without OpenMM;
tests/python/test_integrator.py checks them against what the compiled plugin accepts and lists."""

#: SELMChannelIntegrator.setFluidScheme
FLUID_SCHEMES = ('crank-nicolson', 'euler-maruyama', 'steady-stokes')
#: SELMChannelIntegrator.setExchangeScheme
EXCHANGE_SCHEMES = ('midpoint', 'backward-euler', 'explicit')
#: SELMChannelIntegrator.setKernel
KERNELS = ('peskin3', 'peskin4', 'peskin6')
#: SELMChannelIntegrator.setThermalForcing
THERMAL_FORCINGS = ('spectral', 'stochastic-stress')
