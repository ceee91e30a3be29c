"""Loads the plugin: OpenMM, the API library with the SWIG module, and the kernel plugins (imported by
openmmselm.loadPlugins on first need, so that the rest of the package works without OpenMM)."""
try:
    import openmm as _mm
except ImportError as error:
    raise ImportError('openmmselm.SELMChannelIntegrator needs OpenMM 7.7 (the Python module openmm), which cannot be '
                      'imported here (%s); the analysis of saved data (openmmselm.paper.analysis, ...) works without '
                      'it' % error) from error

from . import _paths
from ._errors import SELMError
from .selm import SELMChannelIntegrator

_KERNEL_PLUGINS = ('OpenMMSELMReference', 'OpenMMSELMCPU')


def _loadKernelPlugins():
    """The kernel plugins register their kernels on the platforms OpenMM's own plugins (loaded by `import openmm`)
    made. Installed into OpenMM's plugin folder (_paths.PLUGIN_DIRECTORY None) `import openmm` loaded them."""
    if _paths.PLUGIN_DIRECTORY is None:
        directory = _mm.Platform.getDefaultPluginsDirectory()
        loaded = list(_mm.pluginLoadedLibNames)
    else:
        directory = _paths.PLUGIN_DIRECTORY
        loaded = _mm.Platform.loadPluginsFromDirectory(directory)
    if not all(any(lib in name for name in loaded) for lib in _KERNEL_PLUGINS):
        raise ImportError('openmmselm: could not load its kernel plugins %s from %s: %s'
                          % (_KERNEL_PLUGINS, directory, list(_mm.Platform.getPluginLoadFailures())))


def _adoptingDeserializer(original):
    def deserialize(*args, **kwargs):
        return SELMChannelIntegrator._adopt(original(*args, **kwargs))
    deserialize._selmOriginal = original
    return staticmethod(deserialize)


def _teachXmlSerializer():
    """XmlSerializer.deserialize / clone return plain openmm.Integrator proxies for classes openmm does not
    know; wrap them so that a SELMChannelIntegrator comes back as one."""
    for name in ('_deserializeIntegrator', '_cloneIntegrator'):
        original = getattr(_mm.XmlSerializer, name)
        if not hasattr(original, '_selmOriginal'):
            setattr(_mm.XmlSerializer, name, _adoptingDeserializer(original))


_loadKernelPlugins()
_teachXmlSerializer()

# The names each setting takes, from the core's one table (SchemeNames.cpp); getSchemeDescription says what each is.
FLUID_SCHEMES = tuple(SELMChannelIntegrator.getSchemeNames('fluidScheme'))
EXCHANGE_SCHEMES = tuple(SELMChannelIntegrator.getSchemeNames('exchangeScheme'))
KERNELS = tuple(SELMChannelIntegrator.getSchemeNames('kernel'))
THERMAL_FORCINGS = tuple(SELMChannelIntegrator.getSchemeNames('thermalForcing'))
FLUID_STEP_OVERLAPS = tuple(SELMChannelIntegrator.getSchemeNames('fluidStepOverlap'))

__all__ = ['SELMChannelIntegrator', 'SELMError', 'FLUID_SCHEMES', 'EXCHANGE_SCHEMES', 'KERNELS', 'THERMAL_FORCINGS',
           'FLUID_STEP_OVERLAPS']
