#!/usr/bin/env python3
"""bench_samplers.py: the cost of one actor-stream step of every sampler
plugin from Python (vmfer.Sampler), beside the same calls from C++
(bench/samplers/bench_samplers), run by hand:

    PYTHONPATH=build/python /usr/bin/python3 bench/python/bench_samplers.py \\
        build/bin/bench_samplers [iterations] [repeats] [N ...]

As bench_samplers does it: for each sampler and N (default 1e5 and 1e6),
create with capacity N, batch 256, seed 1, K = 2 critics, d = 6; insert N
slots in batches of 256; give every slot one feedback (steady state); then
time `iterations` (default 2000) rounds of sample(256) and update(256 samples
of feedback about the slots just drawn). Feedback is TD errors |N(0,1)| for
per/per-rank and Gaussian action gradients for the vMF samplers, made
outside the timed region; uniform gets no update. The C++ program and the
Python rounds take turns, `repeats` times (default 3), with the same
iterations and sizes, so that a busy spell of the machine falls on both;
the table gives the median of each figure beside the target, Python <=
1.2 x C++ + 10 us.
"""

import statistics
import subprocess
import sys
import time

import numpy as np

import vmfer

BATCH, K, D = 256, 2, 6
IDS = ["uniform", "per", "per-rank", "vmf-uncertainty", "vmf-rank"]


def feedback(rng, td, n):
    if td:
        return {"td_errors": np.abs(rng.standard_normal(n)).astype(np.float32)}
    return {"action_gradients":
            rng.standard_normal((K, n, D)).astype(np.float32)}


def run(plugin, n, iterations):
    """Microseconds per sample(256) and per update(256) from Python."""
    s = vmfer.Sampler(plugin, capacity=n, batch_size=BATCH, seed=1,
                      num_critics=K, action_dim=D)
    td = s.feedback == ["vmfer.feedback.td-error/1"]
    rng = np.random.default_rng(5)
    for first in range(0, n, BATCH):
        s.insert(np.arange(first, min(first + BATCH, n), dtype=np.uint64))
    if s.feedback:
        for first in range(0, n, BATCH):
            m = min(BATCH, n - first)
            slots = np.arange(first, first + m, dtype=np.uint64)
            draw = vmfer.Draw(slots, None, np.ones(m, np.uint64))
            s.update(draw, **feedback(rng, td, m))
    sample_ns = update_ns = 0
    clock = time.perf_counter_ns
    for _ in range(iterations):
        a = clock()
        d = s.sample(BATCH, 0.5)
        b = clock()
        sample_ns += b - a
        if s.feedback:
            fb = feedback(rng, td, BATCH)
            c = clock()
            s.update(d, **fb)
            update_ns += clock() - c
    return sample_ns / 1e3 / iterations, update_ns / 1e3 / iterations


def cpp_figures(exe, iterations, sizes):
    """{(sampler, N): (sample us, update us)} from bench_samplers' table."""
    out = subprocess.run([exe, str(iterations)] + [str(n) for n in sizes],
                         check=True, capture_output=True, text=True).stdout
    figures = {}
    for line in out.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[0] in IDS:
            figures[(cells[0], int(cells[1]))] = (float(cells[2]),
                                                  float(cells[3]))
    return figures


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    exe = argv[1]
    iterations = int(argv[2]) if len(argv) > 2 else 2000
    repeats = int(argv[3]) if len(argv) > 3 else 3
    sizes = [int(float(x)) for x in argv[4:]] or [100000, 1000000]
    cpp, py = {}, {}
    for _ in range(repeats):
        for key, value in cpp_figures(exe, iterations, sizes).items():
            cpp.setdefault(key, []).append(value)
        for n in sizes:
            for plugin in IDS:
                py.setdefault((plugin, n), []).append(run(plugin, n,
                                                          iterations))
    med = statistics.median
    print("batch %d, K = %d, d = %d, %d timed rounds per row, median of %d "
          "turns\n" % (BATCH, K, D, iterations, repeats))
    print("| sampler | N | C++ sample + update (us) | Python sample (us) | "
          "Python update (us) | Python sample + update (us) | Python / C++ | "
          "target 1.2 x C++ + 10 (us) | met |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---|")
    for n in sizes:
        for plugin in IDS:
            c = med([s + u for s, u in cpp[(plugin, n)]])
            rows = py[(plugin, n)]
            ps, pu = med([s for s, _ in rows]), med([u for _, u in rows])
            p = med([s + u for s, u in rows])
            target = 1.2 * c + 10
            print("| %s | %d | %.1f | %.1f | %.1f | %.1f | %.2f | %.1f | %s |"
                  % (plugin, n, c, ps, pu, p, p / c, target,
                     "yes" if p <= target else "no"))


if __name__ == "__main__":
    main(sys.argv)
