"""What the figure examples (fig05, fig07, fig08, fig10, sec53) share: their common options (--output,
--platform, --quick), the output folder with the run's clock, the CSV and PNG writers, and the unbounded
mobility of a shell. Each example puts its own folder (examples/) first on sys.path, so `import figure_common`
finds this file.
"""
import argparse
import csv
import os
import time

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)

from openmmselm.physics.mobility import unboundedRigidMobility  # noqa: E402
from openmmselm.physics.models import ShellParameters, addShell  # noqa: E402

#: Channel widths (cells) over which the examples extrapolate a shell's unbounded mobility: --quick and full.
UNBOUNDED_HEIGHTS = {True: (24, 32, 48), False: (24, 32, 40, 48, 64)}


def optionParser(doc, defaultOutput, quickHelp):
    """The examples' parser with the options they all take; each adds its own and parses."""
    parser = argparse.ArgumentParser(description=doc.split('\n')[0])
    parser.add_argument('--output', default=defaultOutput, help='directory for the PNG and CSV files')
    # Reference: single-threaded, as fast as CPU on these grids and polite on a shared machine.
    parser.add_argument('--platform', default='Reference', help='OpenMM platform of every Context (Reference or CPU)')
    parser.add_argument('--quick', action='store_true', help='CI size: ' + quickHelp)
    return parser


class ExampleOutput:
    """An example's output folder (made if missing) and the clock of its run."""

    def __init__(self, folder):
        os.makedirs(folder, exist_ok=True)
        self.folder = folder
        self.start = time.time()

    def path(self, name):
        return os.path.join(self.folder, name)

    def seconds(self):
        """Seconds since the run started."""
        return time.time() - self.start

    def writeCsv(self, name, rows):
        """rows (dicts with the same keys, in column order) -> folder/name; returns the path."""
        path = self.path(name)
        with open(path, 'w', newline='') as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        return path

    def savePlot(self, fig, name):
        """Lay out, write folder/name at 120 dpi and close the figure; returns the path."""
        path = self.path(name)
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)
        return path


def unboundedShellMobility(level, platform, radius=None, semiAxes=None, **options):
    """openmmselm.physics.mobility.unboundedRigidMobility of the level-`level` shell (a sphere of `radius` or an
    ellipsoid of `semiAxes`, nm, Table 1's other parameters); options (heights, columns) go to it."""
    params = ShellParameters(level=level)

    def addBody(system, center):
        shell = addShell(system, center, radius=radius, semiAxes=semiAxes, params=params)
        return shell.indices, shell.positions

    return unboundedRigidMobility(addBody, params.drag, platform=platform, **options)
