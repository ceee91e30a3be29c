"""The README's Python code runs as printed: each ```python block of README.md runs on its own, and the quick
start's printed numbers agree with theory."""
import os
import re
import subprocess
import sys

import pytest

README = os.path.join(os.path.dirname(__file__), '..', '..', 'README.md')


def pythonBlocks():
    with open(README) as f:
        return re.findall(r'^```python\n(.*?)^```', f.read(), flags=re.S | re.M)


def runBlock(code, cwd):
    result = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, cwd=cwd, env=os.environ, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def number(pattern, text):
    match = re.search(pattern, text)
    assert match, 'the quick start no longer prints %r:\n%s' % (pattern, text)
    return [float(g) for g in match.groups()]


def test_readme_has_a_quick_start_and_its_other_python_blocks_run(tmp_path):
    blocks = pythonBlocks()
    assert blocks, 'README.md has no ```python block'
    for code in blocks[1:]:  # the first, the quick start, is checked below
        runBlock(code, str(tmp_path))


def test_quick_start_samples_gibbs_boltzmann_and_the_wall_slows_a_bead(tmp_path):
    out = runBlock(pythonBlocks()[0], str(tmp_path))
    # <x^2> K/kT of two trapped beads over 1000 steps; its standard error (batch means) is printed with it, about 0.07.
    x2, se = number(r'<x\^2> K/kT = ([-0-9.]+) \+- ([0-9.]+)', out)
    assert 0 < se < 0.2 and abs(x2 - 1) < 4 * se
    # One snapshot of the fluid's kinetic energy per mode: a chi-squared mean of standard error sqrt(2/modes), about 0.018.
    ke, se = number(r'kinetic energy per mode / \(kT/2\) = ([-0-9.]+) \+- ([0-9.]+)', out)
    assert 0 < se < 0.05 and abs(ke - 1) < 4 * se
    # Deterministic: the wall lowers the parallel mobility of the bead 2.5 nm from it (its slip 1/drag is unchanged):
    # the README's "about 0.92" (printed 0.921). Without the walls' effect it would be 1 (both beads alike).
    ratio, = number(r'mobility at z = 2.5 nm / at mid-channel = ([0-9.]+)', out)
    assert ratio == pytest.approx(0.92, abs=0.005)
    assert 'Potential Energy' in out  # OpenMM's StateDataReporter reports from inside the SELM run
