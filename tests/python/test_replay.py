"""vmfer.ReplayBuffer: transitions, the critic and actor streams, state."""

import pickle

import numpy as np
import pytest

import vmfer
from conftest import grad_feedback

OD, AD, K = 4, 3, 2


def transitions(m, start=0):
    i = np.arange(start, start + m, dtype=np.float32)
    obs = i[:, None] + np.arange(OD, dtype=np.float32) / 10
    act = -i[:, None] - np.arange(AD, dtype=np.float32) / 10
    return obs, act, i * 2, obs + 1000, (i % 7 == 0), (i % 5 == 0)


def buffer(capacity=200, critic="uniform", actor="same", **kw):
    return vmfer.ReplayBuffer(capacity, OD, AD, critic_sampler=critic,
                              actor_sampler=actor, batch_size=32, **kw)


def test_batches_hold_what_was_added():
    r = buffer()
    o, a, rew, no, te, tr = transitions(100)
    slots = r.add(o[0], a[0], rew[0], no[0], te[0], tr[0])  # one
    assert slots.tolist() == [0]
    slots = r.add(o[1:], a[1:], rew[1:], no[1:], te[1:], tr[1:])  # many
    assert slots.tolist() == list(range(1, 100)) and len(r) == 100
    b = r.sample()
    for name in ("obs", "action", "reward", "next_obs", "terminated",
                 "truncated", "weights"):
        arr = getattr(b, name)
        assert arr.dtype == np.float32 and arr.flags.c_contiguous, name
    assert b.obs.shape == (32, OD) and b.action.shape == (32, AD)
    assert b.reward.shape == (32,) and b.stream == "critic"
    k = b.slots.astype(int)
    np.testing.assert_array_equal(b.obs, o[k])
    np.testing.assert_array_equal(b.action, a[k])
    np.testing.assert_array_equal(b.reward, rew[k])
    np.testing.assert_array_equal(b.next_obs, no[k])
    np.testing.assert_array_equal(b.terminated, te[k].astype(np.float32))
    np.testing.assert_array_equal(b.truncated, tr[k].astype(np.float32))
    assert (b.weights == 1).all() and (b.generations == 1).all()


def test_the_ring_overwrites_and_counts_generations():
    r = buffer(capacity=50)
    for start in (0, 50, 100):
        r.add(*transitions(50, start))
    assert len(r) == 50
    b = r.sample()
    assert (b.generations == 3).all()
    assert (b.reward >= 200).all()  # only the last 50 remain


def test_critic_per_and_actor_vmf_as_the_host_runs_them():
    r = buffer(critic="per", actor="vmf-uncertainty", num_critics=K,
               critic_params={"alpha": 0.7},
               actor_params={"batches_per_actor_update": 3})
    r.add(*transitions(150))
    assert r.feedback("critic") == ["vmfer.feedback.td-error/1"]
    assert "vmfer.feedback.action-gradients/1" in r.feedback("actor")
    assert r.actor_batches_per_update == 3
    for step in range(4):
        c = r.sample(progress=step / 4)
        r.update(c, td_errors=np.abs(c.reward) / 100)
        for _ in range(r.actor_batches_per_update):
            b = r.sample_actor()
            assert b.stream == "actor"
            r.update(b, action_gradients=grad_feedback(b.slots, step)[:, :, :AD])
    m = r.metrics()
    assert "critic_sampler/beta" in m and "actor_sampler/kappa_mean" in m
    with pytest.raises(ValueError, match="delivers no TD errors"):
        r.update(r.sample_actor(), td_errors=np.ones(32, np.float32))


def test_same_actor_stream():
    r = buffer(critic="vmf-rank", actor="same", num_critics=K)
    r.add(*transitions(60))
    b = r.sample()
    r.update(b, action_gradients=grad_feedback(b.slots, 0)[:, :, :AD])
    with pytest.raises(ValueError, match='actor_sampler is "same"'):
        r.sample_actor()
    with pytest.raises(vmfer.ConfigError, match="has no meaning with plugin"):
        buffer(actor="same", actor_params={"alpha": 1})


def draws(r, rounds):
    out = []
    for i in range(rounds):
        c = r.sample()
        r.update(c, td_errors=(c.reward % 7) / 7)
        a = r.sample_actor()
        r.update(a, action_gradients=grad_feedback(a.slots, i)[:, :, :AD])
        out += [c.slots.copy(), a.slots.copy(), c.obs.copy()]
    return out


def test_save_load_and_pickle_keep_priorities():
    def make():
        return buffer(critic="per-rank", actor="vmf-rank", num_critics=K,
                      seed=5)
    r = make()
    r.add(*transitions(120))
    draws(r, 5)
    state = r.save()
    other = make()
    other.load(state)
    copy = pickle.loads(pickle.dumps(r))
    assert len(other) == len(copy) == 120
    expected = draws(r, 5)
    for x in (other, copy):
        for e, g in zip(expected, draws(x, 5)):
            np.testing.assert_array_equal(g, e)
    with pytest.raises(vmfer.ConfigError, match="not '"):
        buffer(critic="per", actor="vmf-rank", num_critics=K).load(state)
    with pytest.raises(vmfer.ConfigError, match="does not match"):
        vmfer.ReplayBuffer(120, OD + 1, AD, critic_sampler="per-rank",
                           actor_sampler="vmf-rank", num_critics=K).load(state)


def test_seeds_decide_the_draws():
    a, b, c = buffer(seed=1), buffer(seed=1), buffer(seed=2)
    for r in (a, b, c):
        r.add(*transitions(100))
    assert (a.sample().slots == b.sample().slots).all()
    assert not (a.sample().slots == c.sample().slots).all()


def test_bad_transitions_raise_and_change_nothing():
    r = buffer()
    o, a, rew, no, te, tr = transitions(10)
    with pytest.raises(ValueError, match=r"obs: expected shape \(obs_dim,\)"):
        r.add(o[0][:2], a[0], rew[0], no[0], te[0])
    with pytest.raises(ValueError, match=r"action: expected shape"):
        r.add(o, a[:5], rew, no, te, tr)
    with pytest.raises(TypeError, match="float32"):
        r.add(o.astype(np.float64), a, rew, no, te, tr)
    bad = o.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        r.add(bad, a, rew, no, te, tr)
    assert len(r) == 0
    r.close()
    with pytest.raises(vmfer.RunError, match="closed"):
        r.add(o, a, rew, no, te, tr)


def test_batches_feed_torch_without_copies():
    torch = pytest.importorskip("torch")
    r = buffer()
    r.add(*transitions(50))
    b = r.sample()
    t = torch.from_numpy(b.obs)
    t[0, 0] = 12345.0
    assert b.obs[0, 0] == 12345.0  # the same memory
    assert t.dtype == torch.float32
