"""vmfer.Sampler: every shipped sampler from Python, against the same calls
made from C++ (sampler_draws), state round trips, and bad input."""

import pickle

import numpy as np
import pytest

import vmfer
from conftest import A, K, N, SAMPLERS, VMF, cpp_draws, feed, grad_feedback, \
    td_feedback

PARAMS = {
    "uniform": {},
    "per": {"alpha": 0.7, "beta0": 0.5, "beta_anneal": False, "eps": 1e-5},
    "per-rank": {"alpha": 0.6, "beta0": 0.3},
    "vmf-uncertainty": {"initial_priority": "max",
                        "batches_per_actor_update": 2},
    "vmf-rank": {"alpha": 0.8, "initial_priority": "one"},
}


def make(plugin, capacity=500, seed=1, **params):
    return vmfer.Sampler(plugin, capacity=capacity, batch_size=N, seed=seed,
                         num_critics=K, action_dim=A, **params)


def filled(plugin, capacity=500, seed=1, **params):
    s = make(plugin, capacity, seed, **params)
    s.insert(np.arange(capacity, dtype=np.uint64))
    return s


def run(s, rounds, start=0):
    """Draws and feedback as sampler_draws makes them; the draws."""
    out = []
    for r in range(start, start + rounds):
        d = s.sample(progress=0.25)
        out.append((d.slots.copy(), d.weights.copy()))
        feed(s, d, r)
    return out


@pytest.mark.parametrize("plugin", SAMPLERS)
def test_created_with_params_insert_sample_update(plugin):
    s = filled(plugin, **PARAMS[plugin])
    assert s.size == 500 and len(s) == 500
    d = s.sample()
    assert d.slots.dtype == np.uint64 and d.slots.shape == (N,)
    assert d.weights.dtype == np.float32 and d.weights.shape == (N,)
    assert d.generations.dtype == np.uint64 and (d.generations == 1).all()
    assert (d.slots < 500).all()
    assert ((d.weights > 0) & (d.weights <= 1)).all()
    assert len(s.sample(7)) == 7
    feed(s, d, 0)
    wants = {"uniform": [], "per": ["vmfer.feedback.td-error/1"],
             "per-rank": ["vmfer.feedback.td-error/1"]}
    if plugin in wants:
        assert s.feedback == wants[plugin]
    else:
        assert "vmfer.feedback.action-gradients/1" in s.feedback


@pytest.mark.parametrize("plugin", SAMPLERS)
def test_draws_equal_the_cpp_draws(plugin):
    theirs = cpp_draws(plugin, 300, 7, 20)
    mine = run(filled(plugin, capacity=300, seed=7), 20)
    assert len(theirs) == len(mine) == 20
    for (ts, tw), (ms, mw) in zip(theirs, mine):
        np.testing.assert_array_equal(ms, ts)
        np.testing.assert_array_equal(mw, tw)


def test_same_seed_same_draws_other_seed_other_draws():
    for plugin in SAMPLERS:
        a = run(filled(plugin, seed=3), 5)
        b = run(filled(plugin, seed=3), 5)
        c = run(filled(plugin, seed=4), 5)
        assert all((x[0] == y[0]).all() for x, y in zip(a, b))
        assert not all((x[0] == y[0]).all() for x, y in zip(a, c))


def test_refresh_loop_of_vmf_uncertainty_as_the_host_drives_it():
    s = filled("vmf-uncertainty", capacity=300, seed=7,
               batches_per_actor_update=3)
    assert s.batches_per_draw == 3
    assert filled("vmf-rank").batches_per_draw == 1
    mine = []
    for r in range(10):  # actor updates
        for b in range(s.batches_per_draw):
            d = s.sample(progress=0.25)
            mine.append(d.slots.copy())
            feed(s, d, r)  # refresh (b < 2) or the trained batch's feedback
    theirs = cpp_draws("vmf-uncertainty", 300, 7, 10, 3)
    assert len(mine) == len(theirs) == 30
    for m, (t, _) in zip(mine, theirs):
        np.testing.assert_array_equal(m, t)


@pytest.mark.parametrize("plugin", SAMPLERS)
def test_save_load_and_pickle_give_identical_next_draws(plugin):
    s = filled(plugin, **PARAMS[plugin])
    run(s, 5)
    state = s.save()
    assert isinstance(state, bytes)
    copy = pickle.loads(pickle.dumps(s))
    fresh = make(plugin, **PARAMS[plugin])
    fresh.load(state)
    assert fresh.size == s.size
    expected = run(s, 5, start=5)
    for other in (copy, fresh):
        got = run(other, 5, start=5)
        for (es, ew), (gs, gw) in zip(expected, got):
            np.testing.assert_array_equal(gs, es)
            np.testing.assert_array_equal(gw, ew)


def test_metrics_as_the_sampler_reports_them():
    per = filled("per")
    run(per, 3)
    m = per.metrics()
    assert {"beta", "ess_frac", "priority_mean"} <= set(m)
    assert m["beta"] == pytest.approx(0.4 + 0.6 * 0.25)
    assert per.metrics() == {}  # flushed
    v = filled("vmf-uncertainty")
    run(v, 3)
    m = v.metrics(flush=False)
    assert {"kappa_mean", "kappa_min", "r_mean", "ess_frac"} <= set(m)
    assert 0 <= m["r_mean"] <= 1 and 0 < m["ess_frac"] <= 1
    assert v.metrics(flush=False) == m


def test_actor_weights_default_to_the_first_critic():
    a, b = filled("vmf-rank"), filled("vmf-rank")
    for r in range(5):
        da, db = a.sample(), b.sample()
        np.testing.assert_array_equal(da.slots, db.slots)
        g = grad_feedback(da.slots, r)
        a.update(da, action_gradients=g)
        w = np.zeros((N, K), np.float32)
        w[:, 0] = 1
        b.update(db, action_gradients=g, actor_weights=w)
    np.testing.assert_array_equal(a.sample().slots, b.sample().slots)


def test_feedback_about_an_overwritten_slot_is_ignored():
    a, b = filled("per", capacity=50), filled("per", capacity=50)
    da, db = a.sample(), b.sample()
    for s in (a, b):
        s.insert(np.arange(50))  # every slot written again
        assert (s.sample().generations == 2).all()
    a.update(da, td_errors=np.full(N, 100.0, np.float32))  # stale: ignored
    np.testing.assert_array_equal(run(a, 3)[0][0], run(b, 3)[0][0])


def twins(plugin):
    return filled(plugin, **PARAMS[plugin]), filled(plugin, **PARAMS[plugin])


def assert_same_future(a, b):
    for (xs, xw), (ys, yw) in zip(run(a, 3), run(b, 3)):
        np.testing.assert_array_equal(xs, ys)
        np.testing.assert_array_equal(xw, yw)


@pytest.mark.parametrize("plugin", ["per", "per-rank"] + VMF)
def test_non_finite_feedback_raises_and_changes_nothing(plugin):
    a, b = twins(plugin)
    d, _ = a.sample(), b.sample()
    if plugin in VMF:
        g = grad_feedback(d.slots, 0)
        g[1, 5, 2] = np.nan
        bad = dict(action_gradients=g)
        g2 = grad_feedback(d.slots, 0)
        g2[0, 0, 0] = np.inf
        worse = dict(action_gradients=g2)
    else:
        t = td_feedback(d.slots, 0)
        t[3] = np.nan
        bad = dict(td_errors=t)
        t2 = td_feedback(d.slots, 0)
        t2[0] = np.inf
        worse = dict(td_errors=t2)
    for fb in (bad, worse):
        with pytest.raises(vmfer.RunError) as e:
            a.update(d, **fb)
        assert "update failed (VMFER_ERROR_NOT_FINITE)" in str(e.value)
        assert str(e.value).startswith("sampler '%s'" % plugin)
    assert_same_future(a, b)


def test_wrong_dtypes_and_shapes_raise_and_change_nothing():
    a, b = twins("per")
    d, _ = a.sample(), b.sample()
    with pytest.raises(TypeError, match="td_errors: expected float32 values"):
        a.update(d, td_errors=np.ones(N))  # float64
    with pytest.raises(ValueError, match=r"td_errors: expected shape \(n,\) "
                                         r"= \(64,\), got \(63,\)"):
        a.update(d, td_errors=np.ones(N - 1, np.float32))
    with pytest.raises(TypeError, match="slots: expected integer values"):
        a.insert(np.ones(3, np.float32))
    with pytest.raises(ValueError, match="negative"):
        a.insert(np.array([-1, 2]))
    with pytest.raises(vmfer.RunError, match="outside the replay capacity"):
        a.insert(np.array([5, 500]))
    with pytest.raises(ValueError, match="negative"):
        a.update(d, td_errors=-np.ones(N, np.float32))
    with pytest.raises(ValueError, match="outside 1 .. batch_size 64"):
        a.sample(65)
    with pytest.raises(ValueError, match="pass td_errors"):
        a.update(d)
    assert_same_future(a, b)
    v, w = twins("vmf-uncertainty")
    d, dw = v.sample(), w.sample()
    with pytest.raises(ValueError, match=r"action_gradients: expected shape "
                                         r"\(num_critics, n, action_dim\) = "
                                         r"\(2, 64, 3\), got \(64, 2, 3\)"):
        v.update(d, action_gradients=np.zeros((N, K, A), np.float32))
    with pytest.raises(ValueError, match="actor weights summing to"):
        v.update(d, action_gradients=grad_feedback(d.slots, 0),
                 actor_weights=np.full((N, K), 0.7, np.float32))
    # strided input is read correctly (a copy is made)
    g = np.ascontiguousarray(np.transpose(grad_feedback(d.slots, 0), (1, 0, 2)))
    v.update(d, action_gradients=np.transpose(g, (1, 0, 2)))
    w.update(dw, action_gradients=grad_feedback(dw.slots, 0))
    assert_same_future(v, w)


def test_stale_slots_raise():
    a, other = filled("per"), filled("per")
    d = other.sample()
    with pytest.raises(ValueError, match="another sampler"):
        a.update(d, td_errors=np.ones(N, np.float32))
    s = make("per", capacity=100)
    s.insert(np.arange(10))
    d = s.sample()

    class Fake:
        slots = np.arange(50, 50 + N, dtype=np.uint64)
        generations = np.ones(N, np.uint64)
    with pytest.raises(ValueError, match="holds no transition"):
        s.update(Fake(), td_errors=np.ones(N, np.float32))
    Fake.slots = np.full(N, 100, np.uint64)
    with pytest.raises(ValueError, match="outside the replay capacity 100"):
        s.update(Fake(), td_errors=np.ones(N, np.float32))
    s.update(d, td_errors=np.ones(N, np.float32))


def test_empty_sampler_and_closed_sampler():
    s = make("per")
    with pytest.raises(vmfer.RunError,
                       match="no transition has been inserted"):
        s.sample()
    s.insert([1, 2, 3])
    s.close()
    assert s.closed
    for call in (lambda: s.sample(), lambda: s.insert([4]), s.save,
                 lambda: s.metrics()):
        with pytest.raises(vmfer.RunError, match="closed"):
            call()


def program_message(*overrides):
    """The message `vmfer train` gives for the overrides (exit code 2).
    run.steps = 1 makes a configuration that passed by mistake stop at once
    (below the warm-up), with another message."""
    import subprocess
    import tempfile
    from conftest import built
    args = [built("VMFER_EXE"), "train", "--set", "run.steps=1"]
    for o in overrides:
        args += ["--set", o]
    with tempfile.TemporaryDirectory() as cwd:
        p = subprocess.run(args, capture_output=True, text=True, cwd=cwd,
                           timeout=120)
    assert p.returncode == 2, p.stderr
    return p.stderr


def tail(message):
    """A message without its position (file:line:col, --set ..., keyword)."""
    return message[message.index(": [") + 2:].strip()


def test_parameters_are_checked_with_the_programs_messages():
    cases = [
        ("per", {"alpha": 11}, "critic_sampler.alpha=11"),
        ("per", {"alph": 0.5}, "critic_sampler.alph=0.5"),
        ("per", {"beta_anneal": 1}, "critic_sampler.beta_anneal=1"),
        ("vmf-rank", {"initial_priority": "mx"},
         'critic_sampler.initial_priority="mx"'),
        ("vmf-uncertainty", {"batches_per_actor_update": 0},
         "critic_sampler.batches_per_actor_update=0"),
        ("uniform", {"alpha": 1.0}, "critic_sampler.alpha=1.0"),
    ]
    for plugin, params, override in cases:
        with pytest.raises(vmfer.ConfigError) as e:
            vmfer.ReplayBuffer(100, 3, 3, critic_sampler=plugin,
                               critic_params=params)
        theirs = program_message("critic_sampler.plugin=" + plugin, override)
        assert tail(str(e.value)) in theirs, (str(e.value), theirs)
        key = next(iter(params))
        assert str(e.value).startswith(key + "=")
    with pytest.raises(vmfer.ConfigError) as e:
        vmfer.Sampler("per", capacity=10, alph=0.5)
    assert "[sampler] unknown key 'alph' for sampler 'per'; did you mean " \
           "'alpha'?" in str(e.value)


def test_unknown_plugin_has_the_programs_message():
    with pytest.raises(vmfer.ConfigError) as e:
        vmfer.ReplayBuffer(10, 3, 3, critic_sampler="pr")
    theirs = program_message("critic_sampler.plugin=pr")
    assert tail(str(e.value)) in theirs
    assert "did you mean 'per'?" in str(e.value)
    with pytest.raises(vmfer.ConfigError, match="'td3' is an algorithm "
                                                "plugin, not a sampler"):
        vmfer.Sampler("td3", capacity=10)


def test_vmf_needs_an_ensemble():
    with pytest.raises(vmfer.ConfigError, match="needs the per-critic action "
                                                "gradients"):
        vmfer.Sampler("vmf-rank", capacity=10)
    with pytest.raises(vmfer.ConfigError, match="at least 2 critics"):
        vmfer.Sampler("vmf-rank", capacity=10, num_critics=1, action_dim=2)


def test_load_refuses_foreign_states_and_keeps_its_own():
    a, b = twins("per")
    with pytest.raises(vmfer.ConfigError, match="not a state saved by"):
        a.load(b"garbage")
    with pytest.raises(vmfer.ConfigError, match="saved by sampler 'per-rank'"):
        a.load(filled("per-rank").save())
    state = b.save()
    with pytest.raises(vmfer.ConfigError, match="cut short"):
        a.load(state[:-10])
    assert_same_future(a, b)


def test_torch_tensors_cross_without_copies():
    torch = pytest.importorskip("torch")
    s = filled("vmf-uncertainty")
    d = s.sample()
    slots = torch.from_numpy(d.slots.astype(np.int64))
    assert slots.shape == (N,)
    g = torch.from_numpy(grad_feedback(d.slots, 0))
    s.update(d, action_gradients=g)  # a CPU tensor, through numpy.asarray
    s.update(d, action_gradients=g.numpy())
    with pytest.raises(TypeError, match="float32"):
        s.update(d, action_gradients=g.double())
