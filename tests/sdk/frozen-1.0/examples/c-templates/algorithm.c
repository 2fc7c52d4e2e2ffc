/*
 * algorithm.c -- a template for an algorithm plugin in plain C11.
 *
 * "c-random": a fixed random linear policy that explores and learns
 * nothing, with all the calls of a learning algorithm in place.
 *
 *   policy    a_j = c_j + h_j * clamp(b_j + sum_k W_jk s_k, -1, 1)
 *             (c and h the centre and half-width of the action box; W
 *             drawn at create from the seed, b = 0)
 *   explore   deterministic = 0 adds noise * h_j * U(-1, 1), clipped to
 *             the box
 *   critic    the constant Q = 0, so the TD error of a transition is
 *             delta = r + gamma (1 - terminated) Q(s', a') - Q(s, a) = r,
 *             and update_critic reports |r|
 *   schedule  an actor update after every actor_every critic updates
 *
 * Copy the file, replace the policy and the two update functions with a
 * real learner, and keep the parts every algorithm needs: one instance
 * struct that holds everything (`vmfer check` runs two instances at once),
 * batches checked for their shape and for non-finite values, a
 * last_error() message per instance, save()/load() of the whole state, and
 * the descriptor, factory and entry at the end. An ensemble algorithm that
 * can make feedback for samplers (vMFER's action gradients) would also
 * offer the extension of vmfer/ext/algorithm-feedback.h from
 * get_extension(); this one offers none. It uses only <vmfer/vmfer.h> and
 * the C standard library.
 */
#include <inttypes.h>
#include <math.h> /* isfinite (a macro: no libm needed) */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <vmfer/vmfer.h>

#define PLUGIN_ID "c-random"
/* The first bytes of every state blob: the id, padded with NULs, then the
 * layout version. load() refuses a blob that starts otherwise. */
#define STATE_VERSION ((uint32_t)1)
#define TAG_SIZE 16

/* --- the instance --------------------------------------------------------- */

/* Everything one instance owns. The function table comes first and its
 * plugin_data points back to this struct. */
typedef struct linear {
  vmfer_algorithm_t table;
  vmfer_algorithm_info_t info;
  char error[256];          /* what last_error() returns */
  const vmfer_host_t *host; /* valid until destroy(): for host->metric */

  /* The setup and the parameters, copied at create (both are gone after
   * create). */
  uint32_t obs_dim, action_dim, max_batch_size;
  float *low, *high; /* action_dim each */
  double noise;
  int64_t actor_every;

  /* What save() writes and load() restores. */
  float *weights; /* action_dim x obs_dim, row j for action j */
  float *bias;    /* action_dim */
  uint64_t rng[4];
  uint64_t critic_updates, actor_updates;
} linear_t;

static linear_t *linear_of(const vmfer_algorithm_t *self) {
  return (linear_t *)self->plugin_data;
}

/* Records a message for last_error() and returns status, so that a failing
 * call is `return fail(a, VMFER_ERROR_..., "what: %d", value);`. */
static int32_t fail(linear_t *a, int32_t status, const char *format, ...) {
  va_list args;
  va_start(args, format);
  vsnprintf(a->error, sizeof a->error, format, args);
  va_end(args);
  return status;
}

/* --- a random generator --------------------------------------------------- */

/* xoshiro256** (Blackman and Vigna 2018), seeded through splitmix64. Its
 * output depends on nothing but the seed, unlike rand(). */
static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

static void rng_seed(uint64_t state[4], uint64_t seed) {
  for (int i = 0; i < 4; ++i) {
    uint64_t z = (seed += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    state[i] = z ^ (z >> 31);
  }
}

static uint64_t rng_next(uint64_t s[4]) {
  const uint64_t result = rotl(s[1] * 5, 7) * 9;
  const uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
  return result;
}

/* Uniform in [lo, hi), from the top 53 bits. */
static double rng_uniform(uint64_t s[4], double lo, double hi) {
  const double u = (double)(rng_next(s) >> 11) * (1.0 / 9007199254740992.0);
  return lo + (hi - lo) * u;
}

static double clamp(double value, double lo, double hi) {
  return value < lo ? lo : value > hi ? hi : value;
}

/* --- checking what the host hands in -------------------------------------- */

/* Index of the first non-finite entry of v[0 .. n), or n. */
static uint64_t first_not_finite(const float *v, uint64_t n) {
  for (uint64_t i = 0; i < n; ++i)
    if (!isfinite(v[i])) return i;
  return n;
}

/* The batch must be there, match the setup and hold finite numbers only;
 * the message names the array and the entry. */
static int32_t check_batch(linear_t *a, const char *call,
                           const vmfer_batch_t *b) {
  if (b == NULL)
    return fail(a, VMFER_ERROR_INVALID_ARGUMENT, "%s: the batch is NULL", call);
  if (b->size == 0 || b->size > a->max_batch_size)
    return fail(a, VMFER_ERROR_INVALID_ARGUMENT,
                "%s: a batch of %" PRIu32 " transitions (1 .. %" PRIu32 ")",
                call, b->size, a->max_batch_size);
  if (b->obs_dim != a->obs_dim || b->action_dim != a->action_dim)
    return fail(a, VMFER_ERROR_INVALID_ARGUMENT,
                "%s: a batch of obs_dim %" PRIu32 " and action_dim %" PRIu32
                "; the setup has %" PRIu32 " and %" PRIu32,
                call, b->obs_dim, b->action_dim, a->obs_dim, a->action_dim);
  const uint64_t n = b->size;
  const struct {
    const char *name;
    const float *data;
    uint64_t count;
  } arrays[] = {{"obs", b->obs, n * a->obs_dim},
                {"action", b->action, n * a->action_dim},
                {"reward", b->reward, n},
                {"next_obs", b->next_obs, n * a->obs_dim},
                {"terminated", b->terminated, n},
                {"weight", b->weight, b->weight ? n : 0}};
  for (size_t k = 0; k < sizeof arrays / sizeof arrays[0]; ++k) {
    const uint64_t i = first_not_finite(arrays[k].data, arrays[k].count);
    if (i < arrays[k].count)
      return fail(a, VMFER_ERROR_NOT_FINITE, "%s: batch %s[%" PRIu64 "] is %f",
                  call, arrays[k].name, i, (double)arrays[k].data[i]);
  }
  return VMFER_OK;
}

/* --- the algorithm's functions -------------------------------------------- */

static const vmfer_algorithm_info_t *linear_info(
    const vmfer_algorithm_t *self) {
  return &linear_of(self)->info;
}

static const char *linear_last_error(const vmfer_algorithm_t *self) {
  return linear_of(self)->error;
}

static int32_t linear_act(const vmfer_algorithm_t *self, uint32_t n,
                          const float *obs, int32_t deterministic,
                          float *action_out) {
  linear_t *a = linear_of(self);
  const uint64_t i = first_not_finite(obs, (uint64_t)n * a->obs_dim);
  if (i < (uint64_t)n * a->obs_dim)
    return fail(a, VMFER_ERROR_NOT_FINITE, "act: obs[%" PRIu64 "] is %f", i,
                (double)obs[i]);
  for (uint32_t s = 0; s < n; ++s) {
    const float *o = obs + (size_t)s * a->obs_dim;
    float *out = action_out + (size_t)s * a->action_dim;
    for (uint32_t j = 0; j < a->action_dim; ++j) {
      const double lo = a->low[j], hi = a->high[j];
      const double centre = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
      double m = a->bias[j];
      for (uint32_t k = 0; k < a->obs_dim; ++k)
        m += (double)a->weights[(size_t)j * a->obs_dim + k] * o[k];
      double value = centre + half * clamp(m, -1.0, 1.0);
      if (!deterministic)
        value += a->noise * half * rng_uniform(a->rng, -1.0, 1.0);
      /* Inside the box also after rounding to float. */
      float f = (float)clamp(value, lo, hi);
      out[j] = f < a->low[j] ? a->low[j] : f > a->high[j] ? a->high[j] : f;
    }
  }
  return VMFER_OK;
}

static int32_t linear_update_critic(const vmfer_algorithm_t *self,
                                    const vmfer_batch_t *batch,
                                    float *td_error_out) {
  linear_t *a = linear_of(self);
  const int32_t st = check_batch(a, "update_critic", batch);
  if (st != VMFER_OK) return st; /* nothing has changed */
  /* A real critic would take its gradient step here, after computing the
   * TD errors with the parameters before the step. */
  double sum = 0.0;
  for (uint32_t i = 0; i < batch->size; ++i) {
    const float r = batch->reward[i];
    const float td = r < 0 ? -r : r;
    if (td_error_out) td_error_out[i] = td;
    sum += td;
  }
  ++a->critic_updates;
  /* train.csv gets the mean over each logging interval as the column
   * algorithm/abs_td_error. */
  a->host->metric(a->host, "abs_td_error", sum / batch->size);
  return VMFER_OK;
}

static int32_t linear_actor_update_due(const vmfer_algorithm_t *self,
                                       int32_t *due_out) {
  linear_t *a = linear_of(self);
  if (a->critic_updates == 0)
    return fail(a, VMFER_ERROR_INVALID_STATE,
                "actor_update_due: no critic update has been made yet");
  *due_out = a->critic_updates % (uint64_t)a->actor_every == 0;
  return VMFER_OK;
}

static int32_t linear_update_actor(const vmfer_algorithm_t *self,
                                   const vmfer_batch_t *batch) {
  linear_t *a = linear_of(self);
  const int32_t st = check_batch(a, "update_actor", batch);
  if (st != VMFER_OK) return st;
  /* A real actor would take its gradient step here (and update its target
   * networks). */
  ++a->actor_updates;
  return VMFER_OK;
}

/* No extension: an ensemble algorithm would return its
 * vmfer.algorithm.feedback/1 table for VMFER_EXT_ALGORITHM_FEEDBACK and
 * list that id and the kinds it makes in its descriptor's offers. */
static const void *linear_get_extension(const vmfer_algorithm_t *self,
                                        const char *id) {
  (void)self;
  (void)id;
  return NULL;
}

/* --- save and load -------------------------------------------------------- */

/* The stream reports success as "all size bytes"; anything else is a
 * failure that save() and load() turn into VMFER_ERROR_IO. */
static int put(const vmfer_ostream_t *out, const void *data, uint64_t size) {
  return size == 0 || out->write(out, data, size) == (int64_t)size;
}
static int get(const vmfer_istream_t *in, void *data, uint64_t size) {
  return size == 0 || in->read(in, data, size) == (int64_t)size;
}

/* The blob: tag, version, the shape and parameters it was saved with, the
 * policy, the generator, the counters. In the machine's byte order. */
static int32_t linear_save(const vmfer_algorithm_t *self,
                           const vmfer_ostream_t *out) {
  linear_t *a = linear_of(self);
  char tag[TAG_SIZE] = PLUGIN_ID;
  const uint32_t version = STATE_VERSION;
  const uint64_t nw = (uint64_t)a->action_dim * a->obs_dim;
  if (!put(out, tag, sizeof tag) || !put(out, &version, sizeof version) ||
      !put(out, &a->obs_dim, sizeof a->obs_dim) ||
      !put(out, &a->action_dim, sizeof a->action_dim) ||
      !put(out, &a->noise, sizeof a->noise) ||
      !put(out, &a->actor_every, sizeof a->actor_every) ||
      !put(out, a->weights, nw * sizeof(float)) ||
      !put(out, a->bias, a->action_dim * sizeof(float)) ||
      !put(out, a->rng, sizeof a->rng) ||
      !put(out, &a->critic_updates, sizeof a->critic_updates) ||
      !put(out, &a->actor_updates, sizeof a->actor_updates))
    return fail(a, VMFER_ERROR_IO, "save: the stream refused the state");
  return VMFER_OK;
}

/* Reads into new arrays and replaces the instance's only when the whole
 * blob was valid: a refused load leaves the instance as it was. */
static int32_t linear_load(const vmfer_algorithm_t *self,
                           const vmfer_istream_t *in) {
  linear_t *a = linear_of(self);
  char tag[TAG_SIZE], expected[TAG_SIZE] = PLUGIN_ID;
  uint32_t version = 0, obs_dim = 0, action_dim = 0;
  double noise = 0;
  int64_t actor_every = 0;
  if (!get(in, tag, sizeof tag) || memcmp(tag, expected, sizeof tag) != 0)
    return fail(a, VMFER_ERROR_IO, "load: not a state of " PLUGIN_ID);
  if (!get(in, &version, sizeof version) || version != STATE_VERSION)
    return fail(a, VMFER_ERROR_IO,
                "load: state layout %" PRIu32 ", expected %" PRIu32, version,
                STATE_VERSION);
  if (!get(in, &obs_dim, sizeof obs_dim) ||
      !get(in, &action_dim, sizeof action_dim) ||
      !get(in, &noise, sizeof noise) ||
      !get(in, &actor_every, sizeof actor_every))
    return fail(a, VMFER_ERROR_IO, "load: the state is truncated");
  if (obs_dim != a->obs_dim || action_dim != a->action_dim ||
      noise != a->noise || actor_every != a->actor_every)
    return fail(a, VMFER_ERROR_IO,
                "load: the state was saved with obs_dim %" PRIu32
                ", action_dim %" PRIu32 ", noise = %g, actor_every = %" PRId64
                "; this instance has %" PRIu32 ", %" PRIu32 ", %g, %" PRId64,
                obs_dim, action_dim, noise, actor_every, a->obs_dim,
                a->action_dim, a->noise, a->actor_every);

  const uint64_t nw = (uint64_t)a->action_dim * a->obs_dim;
  float *weights = malloc(nw * sizeof *weights);
  float *bias = malloc(a->action_dim * sizeof *bias);
  uint64_t rng[4] = {0}, critic_updates = 0, actor_updates = 0;
  int32_t st = VMFER_OK;
  if (!weights || !bias)
    st = fail(a, VMFER_ERROR_OUT_OF_MEMORY, "load: out of memory");
  else if (!get(in, weights, nw * sizeof *weights) ||
           !get(in, bias, a->action_dim * sizeof *bias) ||
           !get(in, rng, sizeof rng) ||
           !get(in, &critic_updates, sizeof critic_updates) ||
           !get(in, &actor_updates, sizeof actor_updates))
    st = fail(a, VMFER_ERROR_IO, "load: the state is truncated");
  else if (first_not_finite(weights, nw) < nw ||
           first_not_finite(bias, a->action_dim) < a->action_dim)
    st = fail(a, VMFER_ERROR_IO, "load: the state is corrupt");
  if (st == VMFER_OK) {
    memcpy(a->weights, weights, nw * sizeof *weights);
    memcpy(a->bias, bias, a->action_dim * sizeof *bias);
    memcpy(a->rng, rng, sizeof rng);
    a->critic_updates = critic_updates;
    a->actor_updates = actor_updates;
  }
  free(weights);
  free(bias);
  return st;
}

static void free_linear(linear_t *a) {
  if (!a) return;
  free(a->low);
  free(a->high);
  free(a->weights);
  free(a->bias);
  free(a);
}

static void linear_destroy(const vmfer_algorithm_t *self) {
  free_linear(linear_of(self));
}

/* --- descriptor, factory and entry ---------------------------------------- */

/* The parameter schema. The host validates the user's values against it
 * (types, ranges) and hands create() every value, defaults filled in. */
static const vmfer_param_desc_t kParams[] = {
    {.name = "noise",
     .doc = "exploration noise, as a fraction of the action box's half-width",
     .type = VMFER_PARAM_FLOAT,
     .flags = VMFER_PARAM_HAS_MIN | VMFER_PARAM_HAS_MAX,
     .default_float = 0.3,
     .min = 0.0,
     .max = 1.0},
    {.name = "actor_every",
     .doc = "critic updates per actor update",
     .type = VMFER_PARAM_INT,
     .flags = VMFER_PARAM_HAS_MIN | VMFER_PARAM_HAS_MAX,
     .default_int = 2,
     .min = 1,
     .max = 1000}};

/* Designated initialisers: every member not named is zero or NULL, which is
 * what offers, needs and reserved must be here. */
static const vmfer_plugin_desc_t kDescriptor = {
    .id = PLUGIN_ID,
    .name = "Random linear policy (C template)",
    .version = "1.0.0",
    .description =
        "A fixed random linear policy, clipped to the action box, with "
        "uniform exploration noise; learns nothing and reports |r| as the "
        "TD errors of a critic that is 0 everywhere. A template of an "
        "algorithm plugin in plain C (examples/c-templates/algorithm.c).",
    .params = kParams,
    .param_count = sizeof kParams / sizeof kParams[0]};

static uint32_t factory_count(const vmfer_algorithm_factory_t *factory) {
  (void)factory;
  return 1;
}

static const vmfer_plugin_desc_t *factory_descriptor(
    const vmfer_algorithm_factory_t *factory, uint32_t index) {
  (void)factory;
  return index == 0 ? &kDescriptor : NULL;
}

static int32_t factory_create(const vmfer_algorithm_factory_t *factory,
                              const char *plugin_id,
                              const vmfer_algorithm_setup_t *setup,
                              const vmfer_params_t *params,
                              const vmfer_host_t *host,
                              const vmfer_algorithm_t **instance_out,
                              char *error, uint32_t error_size) {
  (void)factory;
  *instance_out = NULL;
  if (strcmp(plugin_id, PLUGIN_ID) != 0) {
    snprintf(error, error_size, "this library has no algorithm '%s'",
             plugin_id);
    return VMFER_ERROR_INVALID_ARGUMENT;
  }
  linear_t *a = calloc(1, sizeof *a);
  const uint64_t nw = (uint64_t)setup->action_dim * setup->obs_dim;
  if (a) {
    a->low = malloc(setup->action_dim * sizeof(float));
    a->high = malloc(setup->action_dim * sizeof(float));
    a->weights = malloc(nw * sizeof(float));
    a->bias = calloc(setup->action_dim, sizeof(float)); /* b = 0 */
  }
  if (!a || !a->low || !a->high || !a->weights || !a->bias) {
    free_linear(a);
    snprintf(error, error_size, "out of memory");
    return VMFER_ERROR_OUT_OF_MEMORY;
  }
  /* The values satisfy the schema; a getter fails only when the name or the
   * type does not match it, which is a bug of this file. */
  int32_t st = params->get_float(params, "noise", &a->noise);
  if (st == VMFER_OK)
    st = params->get_int(params, "actor_every", &a->actor_every);
  if (st != VMFER_OK) {
    free_linear(a);
    snprintf(error, error_size, "cannot read a parameter of the schema");
    return VMFER_ERROR_INTERNAL;
  }

  a->host = host;
  a->obs_dim = setup->obs_dim;
  a->action_dim = setup->action_dim;
  a->max_batch_size = setup->max_batch_size;
  memcpy(a->low, setup->action_low, setup->action_dim * sizeof(float));
  memcpy(a->high, setup->action_high, setup->action_dim * sizeof(float));
  /* One critic (the constant 0) and one critic update per environment
   * step, as TD3 and SAC. */
  a->info.num_critics = 1;
  a->info.critic_updates_per_step = 1;
  /* W uniform in [-1, 1] / obs_dim, from the setup's seed: two instances
   * with the same seed act alike. */
  rng_seed(a->rng, setup->seed);
  for (uint64_t i = 0; i < nw; ++i)
    a->weights[i] =
        (float)(rng_uniform(a->rng, -1.0, 1.0) / (double)setup->obs_dim);

  /* Every function pointer is set: the host refuses a table with a NULL. */
  a->table.plugin_data = a;
  a->table.info = linear_info;
  a->table.last_error = linear_last_error;
  a->table.act = linear_act;
  a->table.update_critic = linear_update_critic;
  a->table.actor_update_due = linear_actor_update_due;
  a->table.update_actor = linear_update_actor;
  a->table.get_extension = linear_get_extension;
  a->table.save = linear_save;
  a->table.load = linear_load;
  a->table.destroy = linear_destroy;
  *instance_out = &a->table;
  return VMFER_OK;
}

static const vmfer_algorithm_factory_t kFactory = {
    .count = factory_count,
    .descriptor = factory_descriptor,
    .create = factory_create};

/* Nothing to acquire for the whole library. */
static int32_t entry_init(const char *library_path, char *error,
                          uint32_t error_size) {
  (void)library_path;
  (void)error;
  (void)error_size;
  return VMFER_OK;
}

static void entry_deinit(void) {}

static const void *entry_get_factory(const char *factory_id) {
  return strcmp(factory_id, VMFER_ALGORITHM_FACTORY_ID) == 0 ? &kFactory : NULL;
}

/* The one exported symbol. */
VMFER_EXPORT const vmfer_entry_t vmfer_entry = {
    .abi_version = VMFER_ABI_VERSION_INIT,
    .init = entry_init,
    .deinit = entry_deinit,
    .get_factory = entry_get_factory};
