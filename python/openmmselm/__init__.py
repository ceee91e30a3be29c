"""openmm-selm: fluctuating hydrodynamics of particles in slit channels, as an OpenMM integrator.

    import openmmselm
    integrator = openmmselm.SELMChannelIntegrator(stepSize, temperature, gridSize, gridSpacing,
                                                  fluidDensity, fluidViscosity, drag)

Importing the package loads its kernel plugin into OpenMM and teaches openmm.XmlSerializer to hand back
SELMChannelIntegrator objects.
"""
import os as _os

import openmm as _mm

# The kernel plugins (Reference, CPU) live in a directory of their own; OpenMM's default plugins (the CPU
# platform) are loaded by `import openmm` first, so the plugins can register their kernels on every platform.
_pluginDirectory = _os.path.join(_os.path.dirname(__file__), 'plugins')
_loaded = _mm.Platform.loadPluginsFromDirectory(_pluginDirectory)
if not all(any(lib in name for name in _loaded) for lib in ('OpenMMSELMReference', 'OpenMMSELMCPU')):
    _failures = _mm.Platform.getPluginLoadFailures()
    raise ImportError('openmmselm: could not load its kernel plugin from %s: %s' % (_pluginDirectory, list(_failures)))

from ._errors import SELMError
from .selm import SELMChannelIntegrator

# The names each setting takes, from the core's one table (SchemeNames.cpp); getSchemeDescription says what each is.
FLUID_SCHEMES = tuple(SELMChannelIntegrator.getSchemeNames('fluidScheme'))
EXCHANGE_SCHEMES = tuple(SELMChannelIntegrator.getSchemeNames('exchangeScheme'))
KERNELS = tuple(SELMChannelIntegrator.getSchemeNames('kernel'))
THERMAL_FORCINGS = tuple(SELMChannelIntegrator.getSchemeNames('thermalForcing'))
FLUID_STEP_OVERLAPS = tuple(SELMChannelIntegrator.getSchemeNames('fluidStepOverlap'))


def _adoptingDeserializer(original):
    def deserialize(*args, **kwargs):
        return SELMChannelIntegrator._adopt(original(*args, **kwargs))
    deserialize._selmOriginal = original
    return staticmethod(deserialize)


# XmlSerializer.deserialize / clone return plain openmm.Integrator proxies for classes openmm does not
# know; wrap them so that a SELMChannelIntegrator comes back as one.
for _name in ('_deserializeIntegrator', '_cloneIntegrator'):
    _original = getattr(_mm.XmlSerializer, _name)
    if not hasattr(_original, '_selmOriginal'):
        setattr(_mm.XmlSerializer, _name, _adoptingDeserializer(_original))

__all__ = ['SELMChannelIntegrator', 'SELMError', 'FLUID_SCHEMES', 'EXCHANGE_SCHEMES', 'KERNELS', 'THERMAL_FORCINGS', 'FLUID_STEP_OVERLAPS']
