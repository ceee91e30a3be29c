"""Short noisy trajectories of every scheme family on each platform are those the committed code produced.

On a machine with the CPU features the pins were recorded with (the same FFTW codelets and vector paths), every
trajectory must match bit for bit; elsewhere its positions, velocities and fluid must agree to 1e-9 relative (the
round-off of different code paths over 20 steps).
"""
import json

import numpy as np
import pytest

from trajectory_pins import PIN_FILE, PLATFORMS, SCENES, STEPS, machineSignature, run

with open(PIN_FILE) as _f:
    PINS = json.load(_f)


@pytest.mark.parametrize('platform', list(PLATFORMS))
@pytest.mark.parametrize('scene', list(SCENES))
def test_trajectory_matches_its_pin(scene, platform):
    assert PINS['steps'] == STEPS
    pin = PINS['runs']['%s/%s' % (scene, platform)]
    now = run(scene, platform)
    np.testing.assert_allclose(now['positions'], pin['positions'], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(now['velocities'], pin['velocities'], rtol=1e-9, atol=1e-12)
    assert now['fluidSquareSum'] == pytest.approx(pin['fluidSquareSum'], rel=1e-9)
    if machineSignature() == PINS['signature']:
        assert now['sha256'] == pin['sha256'], 'the trajectory changed in its last bits'
