"""How much of the wall time this host takes away from each of its CPUs, as a benchmark's context:

    /usr/bin/python3 bench/host_pauses.py [--seconds 3]

One process per CPU, pinned to it, reads the clock in a tight loop for the same few seconds. A gap of more than 50 us
between two reads is time the CPU did not run the loop: another process ran there, the kernel did, or the hypervisor
ran something else (so run it on an otherwise idle machine). The reads per second outside the pauses measure the
CPU's speed while it runs (the two vCPUs here have differed by 30-40%). A step of the CPU kernel on two threads waits
at each of its hundred or so joins for the slower thread, so it loses the pauses of either CPU: timings taken while
pauses exceed a few percent are not comparable with quiet ones.
"""
import argparse
import multiprocessing
import os
import time

GAP = 50e-6  # s: a clock loop's iteration takes under a microsecond, so a longer gap is a pause


def probeCpu(cpu, seconds, results):
    os.sched_setaffinity(0, {cpu})
    clock = time.perf_counter
    start = last = clock()
    lost, largest, pauses, reads = 0.0, 0.0, 0, 0
    while last - start < seconds:
        now = clock()
        reads += 1
        gap = now - last
        if gap > GAP:
            lost += gap
            largest = max(largest, gap)
            pauses += 1
        last = now
    results[cpu] = (lost / (last - start), largest, pauses, reads / (last - start - lost))


def measure(seconds=3.0):
    """{cpu: (fraction of wall time lost to pauses, largest pause in s, number of pauses, clock reads per running second)},
    all CPUs probed together."""
    cpus = sorted(os.sched_getaffinity(0))
    with multiprocessing.Manager() as manager:
        results = manager.dict()
        probes = [multiprocessing.Process(target=probeCpu, args=(cpu, seconds, results)) for cpu in cpus]
        for p in probes:
            p.start()
        for p in probes:
            p.join()
            if p.exitcode != 0:
                raise RuntimeError('host_pauses: the probe of a CPU failed (exit code %s)' % p.exitcode)
        return dict(results)


def describe(results):
    return '; '.join('CPU %d lost %.1f%% of the time to %d pauses over 50 us (largest %.1f ms), %.1f M clock reads/s' % (
        cpu, 100 * lost, pauses, 1e3 * largest, 1e-6 * speed) for cpu, (lost, largest, pauses, speed) in sorted(results.items()))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--seconds', type=float, default=3.0)
    print(describe(measure(parser.parse_args().seconds)))


if __name__ == '__main__':
    main()
