"""The package on a machine without OpenMM: a child Python in which `import openmm` raises ImportError (a
meta-path finder installed before anything else is imported) imports openmmselm and its analysis modules, runs
analyses on small synthetic data with known answers, and gets a clear ImportError naming openmm where it touches
the integrator. The child's checks are the assertions; the parent asserts that it passed them all."""
import os
import subprocess
import sys
import textwrap

CHILD = textwrap.dedent(r'''
    import sys

    class NoOpenMM:
        """Refuses openmm and its submodules, as on a machine where it is not installed."""
        def find_spec(self, name, path=None, target=None):
            if name == 'openmm' or name.startswith('openmm.') or name == 'simtk' or name.startswith('simtk.'):
                raise ImportError('No module named %r (hidden by test_without_openmm)' % name)
            return None

    sys.meta_path.insert(0, NoOpenMM())
    try:
        import openmm  # noqa: F401
        raise SystemExit('the finder did not hide openmm')
    except ImportError:
        pass

    import json, os, tempfile
    import numpy as np

    import openmmselm
    from openmmselm.paper import analysis, continuum, report, rodreport
    from openmmselm.physics import constants, hydrodynamics
    from openmmselm.tools import recorder

    try:
        openmmselm.FLUID_SCHEMES  # the core's table, through the plugin
        raise SystemExit('FLUID_SCHEMES without OpenMM')
    except ImportError as error:
        assert 'OpenMM' in str(error), error

    # Beads whose x velocity is their height: each bin's mean is the mean height of its samples, exactly.
    rng = np.random.default_rng(1)
    z = rng.uniform(0.0, 4.0, size=(400, 10))          # (frames, particles)
    profile = analysis.velocityProfile(z, z.copy(), 4.0, nBins=4, nBlocks=4)
    bins = np.minimum((z // 1.0).astype(int), 3)
    expected = np.array([z[bins == k].mean() for k in range(4)])
    assert np.allclose(profile.vx, expected, rtol=0, atol=1e-12), (profile.vx, expected)
    assert profile.count.sum() == z.size

    # A rod moving at constant velocity 0.5 nm/ps along x: MSD_x(tau) = (0.5 tau)^2 exactly.
    times = np.arange(200) * 0.1
    centres = np.zeros((200, 1, 3))
    centres[:, 0, 0] = 0.5 * times
    curve = analysis.translationalMsd(centres, times, [1, 5, 10], axis=0, nBlocks=4)
    assert np.allclose(curve.mean, (0.5 * curve.lagTimes) ** 2, rtol=1e-12), curve.mean

    assert abs(hydrodynamics.stokesMobility(1.0, constants.WATER_VISCOSITY) * 6 * np.pi * 602.2 - 1) < 1e-15

    # A saved recording reads back, and the report page builds, without OpenMM.
    folder = tempfile.mkdtemp()
    prefix = os.path.join(folder, 'run')
    np.savez(prefix + '_00000.npz', steps=np.arange(3), times=np.arange(3) * 0.5, positions=np.ones((3, 2, 3)))
    with open(prefix + '_meta.json', 'w') as f:
        json.dump({'stepSize': 0.5}, f)
    trajectory = recorder.loadTrajectory(prefix)
    assert trajectory.meta == {'stepSize': 0.5} and trajectory['positions'].shape == (3, 2, 3)
    page = report.buildReport(os.path.join(folder, 'report.html'), [report.ReportSection('a section', notes=['note'])])
    assert 'a section' in open(page, encoding='utf-8').read()
    assert callable(rodreport.buildRodReport)
    assert abs(continuum.fluidLayerAutocorrelation(6, 1.0, 0.1, [0])[0] - 1).max() < 1e-14

    for name in ('SELMChannelIntegrator', 'SELMError'):
        try:
            getattr(openmmselm, name)
            raise SystemExit('openmmselm.%s did not raise' % name)
        except ImportError as error:
            assert 'OpenMM' in str(error) and 'openmm' in str(error), str(error)
    try:
        from openmmselm import SELMChannelIntegrator  # noqa: F401
        raise SystemExit('from openmmselm import SELMChannelIntegrator did not raise')
    except ImportError as error:
        assert 'openmm' in str(error)
    assert not any(m == 'openmm' or m.startswith('openmm.') for m in sys.modules), sorted(sys.modules)
    print('without openmm: all checks passed')
''')


def test_analysis_works_and_the_integrator_says_it_needs_openmm_where_openmm_is_missing():
    result = subprocess.run([sys.executable, '-c', CHILD], capture_output=True, text=True,
                            env=dict(os.environ, MPLBACKEND='Agg'))
    assert result.returncode == 0, result.stdout + result.stderr
    assert 'without openmm: all checks passed' in result.stdout
