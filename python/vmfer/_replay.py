"""vmfer.ReplayBuffer: transitions, and the samplers of the two streams."""

import itertools

from . import _vmfer

_serials = itertools.count(1)
_STREAMS = {"critic": 0, "actor": 1}


class Batch:
    """A minibatch: obs (n, obs_dim), action (n, action_dim), reward (n,),
    next_obs (n, obs_dim), terminated (n,), truncated (n,) and weights (n,),
    float32 NumPy arrays (torch.from_numpy takes them without a copy);
    slots and generations (uint64); stream, "critic" or "actor"."""

    __slots__ = ("obs", "action", "reward", "next_obs", "terminated",
                 "truncated", "weights", "slots", "generations", "stream",
                 "_owner")

    def __init__(self, arrays, stream, owner=None):
        (self.obs, self.action, self.reward, self.next_obs, self.terminated,
         self.truncated, self.weights, self.slots, self.generations) = arrays
        self.stream = stream
        self._owner = owner

    def __len__(self):
        return len(self.slots)

    def __repr__(self):
        return "Batch(stream=%r, n=%d)" % (self.stream, len(self.slots))


class ReplayBuffer:
    """A ring of ``capacity`` transitions (observation, action, reward, next
    observation, terminated, truncated) with a sampler for critic batches
    and, unless ``actor_sampler`` is "same" (the actor trains on the critic
    batch), another for actor batches, as ``vmfer train`` runs them: the
    critic stream delivers TD errors (and, with "same", the algorithm's
    kinds); the actor stream the action gradients, actor weights and actor
    actions of ``num_critics`` critics. Each sampler's seed is derived from
    ``seed`` as the program derives it from run.seed. Plugin parameters go
    in ``critic_params`` and ``actor_params`` (dicts, checked as the
    [critic_sampler] and [actor_sampler] tables are).
    """

    def __init__(self, capacity, obs_dim, action_dim, critic_sampler="uniform",
                 actor_sampler="same", seed=0, batch_size=256,
                 num_critics=None, critic_params=None, actor_params=None,
                 paths=None):
        from . import _paths
        self._args = dict(capacity=capacity, obs_dim=obs_dim,
                          action_dim=action_dim, critic_sampler=critic_sampler,
                          actor_sampler=actor_sampler, seed=seed,
                          batch_size=batch_size, num_critics=num_critics,
                          critic_params=dict(critic_params or {}),
                          actor_params=dict(actor_params or {}), paths=paths)
        self._core = _vmfer._Replay(
            capacity, obs_dim, action_dim, critic_sampler, actor_sampler,
            seed, batch_size, num_critics or 0, dict(critic_params or {}),
            dict(actor_params or {}), _paths(paths))
        self._serial = next(_serials)
        self.capacity = capacity
        self.obs_dim = obs_dim
        self.action_dim = action_dim
        self.batch_size = batch_size
        self.critic_sampler = critic_sampler
        self.actor_sampler = actor_sampler

    def __len__(self):
        return self._core.size

    @property
    def size(self):
        """Transitions held (at most capacity)."""
        return self._core.size

    @property
    def closed(self):
        return self._core.closed

    def feedback(self, stream="critic"):
        """The feedback kinds the stream's sampler learns from."""
        return list(self._core.feedback(_STREAMS[stream]))

    @property
    def actor_batches_per_update(self):
        """Actor batches per actor update (the actor sampler's refresh
        extension; 1 with "same")."""
        if self.actor_sampler == "same":
            return 1
        return self._core.batches_per_draw(1)

    def add(self, obs, action, reward, next_obs, terminated, truncated=False):
        """Writes one transition (obs of shape (obs_dim,)) or m of them
        ((m, obs_dim), rewards and flags of shape (m,)) to the next slots of
        the ring and tells the samplers; returns the slots (uint64)."""
        return self._core.add(obs, action, reward, next_obs, terminated,
                              truncated)

    def sample(self, n=None, progress=0.0):
        """A critic batch from the critic sampler (n = batch_size by
        default; progress in [0, 1] is the fraction of the run done)."""
        return Batch(self._core.sample(0, n, progress), "critic", self._serial)

    def sample_actor(self, n=None, progress=0.0):
        """An actor batch from the actor sampler. With a refresh extension
        (actor_batches_per_update > 1) draw that many in turn per actor
        update, each after the previous one's feedback."""
        return Batch(self._core.sample(1, n, progress), "actor", self._serial)

    def update(self, batch, td_errors=None, action_gradients=None,
               actor_weights=None, actor_actions=None):
        """Feedback about a batch, passed to the sampler of its stream (see
        Sampler.update)."""
        o = getattr(batch, "_owner", None)
        if o is not None and o != self._serial:
            raise ValueError("replay: update: the batch came from another "
                             "replay buffer (stale slots)")
        self._core.update(_STREAMS[batch.stream], batch.slots,
                          batch.generations, td_errors, action_gradients,
                          actor_weights, actor_actions)

    def metrics(self, flush=True):
        """The samplers' metrics since the last flush, named as train.csv's
        columns ("critic_sampler/beta", "actor_sampler/kappa_mean", ...)."""
        return self._core.metrics(flush)

    def save(self):
        """The transitions, generations and both samplers' states as bytes."""
        return self._core.save()

    def load(self, state):
        """Restores what save() returned (same capacity, shapes, samplers);
        a refused state leaves the buffer unchanged."""
        self._core.load(state)

    def close(self):
        self._core.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __reduce__(self):
        return (_restore, (self._args, self.save()))

    def __repr__(self):
        return "vmfer.ReplayBuffer(capacity=%d, obs_dim=%d, action_dim=%d, " \
               "critic_sampler=%r, actor_sampler=%r)" % (
                   self.capacity, self.obs_dim, self.action_dim,
                   self.critic_sampler, self.actor_sampler)


def _restore(args, state):
    r = ReplayBuffer(**args)
    r.load(state)
    return r
