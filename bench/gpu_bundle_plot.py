"""Draws the timings of a GPU-bundle run (the rows.tsv its run.sh writes beside its table) as a PNG: one panel per
scene, ms per step of every configuration that ran (log scale), each bar labelled with its kernel launches and host
synchronisations per step where it ran on OpenCL.

    /usr/bin/python3 bench/gpu_bundle_plot.py DIR/results/rows.tsv OUT.png
"""
import argparse

import matplotlib
matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402

#: The table's order (bench/GpuBench.cpp, configRank): Langevin before SELM, double, mixed, single, then the CPU kernel.
ORDER = ['Langevin OpenCL double', 'SELM OpenCL double', 'Langevin OpenCL mixed', 'SELM OpenCL mixed', 'Langevin OpenCL single',
         'SELM OpenCL single']


def readRows(path):
    rows = []
    with open(path) as f:
        for line in f:
            fields = dict(field.split('=', 1) for field in line.rstrip('\n').split('\t') if '=' in field)
            if fields:
                rows.append(fields)
    return rows


def rank(config):
    if config in ORDER:
        return ORDER.index(config)
    return 100 - int(config.split()[2]) / 1000.0 if config.startswith('SELM CPU ') else 200


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('rows')
    parser.add_argument('png')
    options = parser.parse_args()
    timed = [r for r in readRows(options.rows) if r.get('kind') == 'time']
    if not timed:
        raise SystemExit('gpu_bundle_plot: %s has no timed rows' % options.rows)
    scenes = list(dict.fromkeys(r['part'] for r in timed))
    figure, axes = plt.subplots(len(scenes), 1, figsize=(9, 1.2 + 0.45 * max(len([r for r in timed if r['part'] == s]) for s in scenes) * len(scenes)),
                                squeeze=False)
    for ax, scene in zip(axes[:, 0], scenes):
        rows = sorted((r for r in timed if r['part'] == scene), key=lambda r: rank(r['config']))
        ms = [float(r['ms']) for r in rows]
        colours = ['tab:grey' if r['config'].startswith('Langevin') else 'tab:blue' if 'OpenCL' in r['config'] else 'tab:orange' for r in rows]
        y = range(len(rows))
        ax.barh(y, ms, color=colours)
        ax.set_yticks(list(y))
        ax.set_yticklabels([r['config'] for r in rows])
        ax.invert_yaxis()
        ax.set_xscale('log')
        ax.set_xlim(min(ms) / 2, max(ms) * 30)
        for i, r in enumerate(rows):
            label = '%.3g ms' % float(r['ms'])
            if 'launches' in r:
                label += ', %s launches, %s syncs' % (r['launches'], r['syncs'])
            ax.text(float(r['ms']) * 1.1, i, label, va='center', fontsize=8)
        ax.set_title(scene, fontsize=10)
        ax.set_xlabel('ms per step (best block)')
    device = next((r['device'] for r in timed if 'device' in r), '')
    figure.suptitle('SELM against OpenMM LangevinIntegrator%s' % (' on ' + device if device else ''), fontsize=10)
    figure.tight_layout()
    figure.savefig(options.png, dpi=120)


if __name__ == '__main__':
    main()
