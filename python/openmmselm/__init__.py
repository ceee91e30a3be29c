"""openmm-selm: fluctuating hydrodynamics of particles in slit channels, as an OpenMM integrator.

    import openmmselm
    integrator = openmmselm.SELMChannelIntegrator(stepSize, temperature, gridSize, gridSpacing,
                                                  fluidDensity, fluidViscosity, drag)

The package:
    openmmselm                  SELMChannelIntegrator, SELMError, the scheme tables (FLUID_SCHEMES, ...), loadPlugins
    openmmselm.tools            what a user runs: run (python3 -m openmmselm.tools.run), recorder
    openmmselm.physics          reusable physics: models, mobility, hydrodynamics (theories), constants
    openmmselm.paper            the paper's reproduction: rods (the Sec. 5.5 scene), analysis, rodreport, report

The plugin libraries load when first needed: on the first use of SELMChannelIntegrator, SELMError or a scheme table, or by
loadPlugins(). Loading them registers the kernels with OpenMM and teaches openmm.XmlSerializer to hand back
SELMChannelIntegrator objects. Until then nothing imports OpenMM, so the analysis of saved data
(openmmselm.paper.analysis, report, rodreport, openmmselm.tools.recorder.loadTrajectory,
openmmselm.physics.hydrodynamics) works on a machine without it.
"""

from ._paths import VERSION as __version__

#: The names that need OpenMM and the compiled plugin; the scheme tables come from the core's one table
#: (SchemeNames.cpp) through SELMChannelIntegrator.getSchemeNames.
_PLUGIN_NAMES = ('SELMChannelIntegrator', 'SELMError', 'FLUID_SCHEMES', 'EXCHANGE_SCHEMES', 'KERNELS', 'THERMAL_FORCINGS',
                 'FLUID_STEP_OVERLAPS')


def loadPlugins():
    """Load the API library and the kernel plugins into OpenMM (once) and return the module that holds
    SELMChannelIntegrator and SELMError. ImportError, naming what is missing, where OpenMM or the plugin is."""
    from . import _plugin
    return _plugin


def __getattr__(name):
    if name in _PLUGIN_NAMES:
        value = getattr(loadPlugins(), name)
        globals()[name] = value
        return value
    raise AttributeError('module %r has no attribute %r' % (__name__, name))


def __dir__():
    return sorted(set(globals()) | set(_PLUGIN_NAMES))


__all__ = ['SELMChannelIntegrator', 'SELMError', 'FLUID_SCHEMES', 'EXCHANGE_SCHEMES', 'KERNELS', 'THERMAL_FORCINGS',
           'FLUID_STEP_OVERLAPS', 'loadPlugins']
