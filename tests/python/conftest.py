"""Shared helpers of the Python package's tests (run by ctest's `python`
test: PYTHONPATH points at the build tree's python/ folder, and
VMFER_SAMPLER_DRAWS, VMFER_EXE and VMFER_TEST_PLUGIN_DIR at what the build
made)."""

import os
import subprocess

import numpy as np
import pytest

SAMPLERS = ["uniform", "per", "per-rank", "vmf-uncertainty", "vmf-rank"]
VMF = ["vmf-uncertainty", "vmf-rank"]
K, A, N = 2, 3, 64  # the setup of sampler_draws.cpp


def built(name):
    path = os.environ.get(name)
    if not path:
        pytest.fail("%s is not set: run these tests through ctest" % name)
    return path


def td_feedback(slots, rnd):
    """sampler_draws.cpp's TD errors, in float32 as there."""
    s = slots.astype(np.uint64)
    return ((s * 37 + rnd * 11) % 101).astype(np.float32) / np.float32(100)


def grad_feedback(slots, rnd):
    """sampler_draws.cpp's action gradients (K, n, A)."""
    s = slots.astype(np.int64)[None, :, None]
    k = np.arange(K)[:, None, None]
    j = np.arange(A)[None, None, :]
    v = (k * 131 + s * 31 + j * 7 + rnd * 3) % 17 - 8
    return v.astype(np.float32) / np.float32(4)


def feed(sampler, draw, rnd):
    """The feedback sampler_draws.cpp gives the sampler, by its kinds."""
    kinds = sampler.feedback
    if kinds == ["vmfer.feedback.td-error/1"]:
        sampler.update(draw, td_errors=td_feedback(draw.slots, rnd))
    elif kinds:
        sampler.update(draw, action_gradients=grad_feedback(draw.slots, rnd))


def cpp_draws(plugin, capacity, seed, rounds, batches=1):
    """Lines of (slots, weights) of sampler_draws."""
    out = subprocess.run(
        [built("VMFER_SAMPLER_DRAWS"), plugin, str(capacity), str(seed),
         str(rounds), str(batches)],
        check=True, capture_output=True, text=True).stdout
    draws = []
    for line in out.splitlines():
        pairs = [p.split(":") for p in line.split()]
        draws.append((np.array([int(s) for s, _ in pairs], dtype=np.uint64),
                      np.array([float(w) for _, w in pairs], dtype=np.float32)))
    return draws
