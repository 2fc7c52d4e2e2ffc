"""vmfer.Sampler: any sampler plugin, driven as the host drives it."""

import itertools

from . import _vmfer

_serials = itertools.count(1)


class Draw:
    """One batch drawn by a sampler: ``slots`` (uint64), ``weights``
    (float32 importance weights in (0, 1]) and ``generations`` (uint64, the
    generation each slot had when it was drawn), NumPy arrays of n entries.
    Hand it back to update() with the feedback about it."""

    __slots__ = ("slots", "weights", "generations", "_owner")

    def __init__(self, slots, weights, generations, owner=None):
        self.slots = slots
        self.weights = weights
        self.generations = generations
        self._owner = owner

    def __len__(self):
        return len(self.slots)

    def __repr__(self):
        return "Draw(n=%d)" % len(self.slots)


def _slots_of(draw, owner, who):
    """The slots and generations of a draw (or of any object with .slots
    and .generations); a Draw of another sampler is refused."""
    o = getattr(draw, "_owner", None)
    if o is not None and o != owner:
        raise ValueError(
            "%s: update: the draw came from another sampler (stale slots)" % who)
    try:
        return draw.slots, draw.generations
    except AttributeError:
        raise TypeError(
            "%s: update: expected a Draw (what sample() returned), got %s"
            % (who, type(draw).__name__)) from None


class Sampler:
    """A sampler plugin instance (``uniform``, ``per``, ``per-rank``,
    ``vmf-uncertainty``, ``vmf-rank``, or one a third party ships).

    ``capacity`` slots, 0 .. capacity - 1; draws of at most ``batch_size``;
    ``seed`` of its generator. ``num_critics`` and ``action_dim`` (K and A)
    make the stream deliver the per-critic action gradients, actor weights
    and actor actions that the vMF samplers learn from; TD errors are always
    delivered. The plugin's own parameters are keyword arguments, checked as
    the program checks a TOML table (same messages). ``paths`` adds plugin
    folders or files to the search path (vmfer.plugins()).

    Like the program, a sampler learns only from feedback about the slots
    it drew; feedback about a slot that was inserted again since the draw
    is ignored (its generation no longer matches).
    """

    def __init__(self, plugin, capacity, batch_size=256, seed=0,
                 num_critics=None, action_dim=None, paths=None,
                 **plugin_params):
        from . import _paths
        self._args = dict(plugin=plugin, capacity=capacity,
                          batch_size=batch_size, seed=seed,
                          num_critics=num_critics, action_dim=action_dim,
                          paths=paths, plugin_params=dict(plugin_params))
        self._core = _vmfer._Sampler(
            plugin, capacity, batch_size, seed, num_critics or 0,
            action_dim or 0, dict(plugin_params), _paths(paths))
        self._serial = next(_serials)
        self.plugin = plugin
        self.capacity = capacity
        self.batch_size = batch_size
        self.num_critics = num_critics
        self.action_dim = action_dim

    @property
    def feedback(self):
        """The feedback kinds the sampler learns from (empty for uniform)."""
        return list(self._core.feedback)

    @property
    def batches_per_draw(self):
        """Batches to draw per actor update, the trained one included (the
        refresh extension; vmf samplers' ``batches_per_actor_update``): for
        each actor update draw this many batches in turn, give each its
        feedback before drawing the next, and train on the last."""
        return self._core.batches_per_draw

    @property
    def size(self):
        """Slots inserted so far."""
        return self._core.size

    @property
    def closed(self):
        return self._core.closed

    def __len__(self):
        return self._core.size

    def insert(self, slots, generations=None):
        """Tells the sampler that ``slots`` hold new transitions. Each
        slot's generation goes up by one (or is taken from
        ``generations``)."""
        self._core.insert(slots, generations)

    def sample(self, n=None, progress=0.0):
        """Draws n slots (batch_size by default) with replacement. progress,
        in [0, 1], is the fraction of the run done (PER's annealed beta)."""
        s, w, g = self._core.sample(n, progress)
        return Draw(s, w, g, self._serial)

    def update(self, draw, td_errors=None, action_gradients=None,
               actor_weights=None, actor_actions=None):
        """Feedback about a draw: td_errors (n,) for PER; action_gradients
        (K, n, A), critic-major, and actor_weights (n, K) for the vMF
        samplers (without weights the first critic drives, as TD3's loss).
        float32 arrays. Kinds the sampler does not learn from are checked
        and ignored."""
        slots, gens = _slots_of(draw, self._serial, "sampler '%s'" % self.plugin)
        self._core.update(slots, gens, td_errors, action_gradients,
                          actor_weights, actor_actions)

    def metrics(self, flush=True):
        """The means of what the sampler reported (kappa_mean, r_mean,
        ess_frac, beta, ...) since the last flush."""
        return self._core.metrics(flush)

    def save(self):
        """The whole state (priorities, generations, generator) as bytes."""
        return self._core.save()

    def load(self, state):
        """Restores a state saved by a sampler of the same plugin, capacity
        and shapes; a refused state leaves this one unchanged."""
        self._core.load(state)

    def close(self):
        """Destroys the instance; any later call raises RunError."""
        self._core.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __reduce__(self):
        return (_restore, (self._args, self.save()))

    def __repr__(self):
        return "vmfer.Sampler(%r, capacity=%d, batch_size=%d)" % (
            self.plugin, self.capacity, self.batch_size)


def _restore(args, state):
    args = dict(args)
    params = args.pop("plugin_params")
    s = Sampler(**args, **params)
    s.load(state)
    return s
