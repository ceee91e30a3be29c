"""The examples run (short versions) and produce what they promise."""
import os
import subprocess
import sys

import pytest

EXAMPLES = os.path.join(os.path.dirname(__file__), '..', '..', 'examples')


def run(script, *args, cwd=None):
    result = subprocess.run([sys.executable, os.path.join(EXAMPLES, script), *args], capture_output=True, text=True, cwd=cwd, env=os.environ)
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def test_xml_files_written_by_one_example_run_in_the_other(tmp_path):
    run('write_channel_xml.py', '--output', str(tmp_path))
    for name in ('system.xml', 'integrator.xml', 'state.xml'):
        assert (tmp_path / name).exists()
    out = run('run_from_xml.py', 'system.xml', 'integrator.xml', 'state.xml', '--steps', '50', '--report-interval', '10',
              '--final-state', 'final.xml', cwd=str(tmp_path))
    assert 'ran SELMChannelIntegrator' in out and '100.0%' in out
    assert (tmp_path / 'final.xml').exists()


def test_harmonic_trap_demo_short_run(tmp_path):
    out = run('harmonic_trap.py', '--steps', '300', '--equilibration', '10', '--output', str(tmp_path))
    assert 'position std' in out and 'velocity std' in out and 'explicit exchange is refused' in out
    assert (tmp_path / 'harmonic_trap.png').exists() and (tmp_path / 'harmonic_trap.csv').exists()
