/*
 * sampler.c -- a template for a replay sampler plugin in plain C11.
 *
 * "c-uniform": draws the stored transitions uniformly at random, with
 * replacement; every importance weight is 1. It consumes no feedback.
 *
 * The host owns the transitions, in a ring of `capacity` slots, and tells
 * the sampler which slots it wrote (insert). The sampler keeps what it needs
 * to draw slots: here the list of slots that hold a transition and a random
 * generator. A prioritised sampler would also keep a priority per slot,
 * name the feedback kinds it learns from in its info (e.g.
 * VMFER_FEEDBACK_TD_ERROR) and read their blocks in update().
 *
 * Copy the file, change the id and the drawing rule, and keep the parts
 * every sampler needs: one instance struct that holds everything (the host
 * runs a critic and an actor sampler, possibly two instances of this one),
 * slots beyond the capacity refused, a last_error() message per instance,
 * save()/load() of the whole state, and the descriptor, factory and entry
 * at the end. It uses only <vmfer/vmfer.h> and the C standard library.
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdint.h> /* SIZE_MAX */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <vmfer/vmfer.h>

#define PLUGIN_ID "c-uniform"
/* The first bytes of every state blob: the id, padded with NULs, then the
 * layout version. load() refuses a blob that starts otherwise. */
#define STATE_VERSION ((uint32_t)1)
#define TAG_SIZE 16

/* --- the instance --------------------------------------------------------- */

/* Everything one instance owns. The function table comes first and its
 * plugin_data points back to this struct. */
typedef struct uniform {
  vmfer_sampler_t table;
  char error[256]; /* what last_error() returns */

  uint64_t capacity; /* slots are 0 .. capacity - 1 */
  uint8_t *stored;   /* capacity flags: 1 where a slot holds a transition */
  uint64_t *filled;  /* the slots that hold one, in the order of insertion */
  uint64_t count;    /* entries of filled */
  uint64_t rng[4];   /* xoshiro256** state */
} uniform_t;

/* The sampler consumes no feedback kind, so the host never computes any for
 * it. Read-only, so every instance may return the same one. */
static const vmfer_sampler_info_t kInfo = {
    .feedback = NULL, .feedback_count = 0, .reserved = 0};

static uniform_t *uniform_of(const vmfer_sampler_t *self) {
  return (uniform_t *)self->plugin_data;
}

/* Records a message for last_error() and returns status, so that a failing
 * call is `return fail(u, VMFER_ERROR_..., "what: %d", value);`. */
static int32_t fail(uniform_t *u, int32_t status, const char *format, ...) {
  va_list args;
  va_start(args, format);
  vsnprintf(u->error, sizeof u->error, format, args);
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

/* Uniform in [0, n), n >= 1, without modulo bias: draws below 2^64 mod n
 * (which is (0 - n) % n in 64-bit arithmetic) are drawn again. */
static uint64_t rng_below(uint64_t s[4], uint64_t n) {
  const uint64_t threshold = (0 - n) % n;
  uint64_t r;
  do {
    r = rng_next(s);
  } while (r < threshold);
  return r % n;
}

/* --- the sampler's functions ---------------------------------------------- */

static const vmfer_sampler_info_t *uniform_info(const vmfer_sampler_t *self) {
  (void)self;
  return &kInfo;
}

static const char *uniform_last_error(const vmfer_sampler_t *self) {
  return uniform_of(self)->error;
}

static int32_t uniform_insert(const vmfer_sampler_t *self, uint32_t n,
                              const uint64_t *slot,
                              const uint64_t *generation) {
  uniform_t *u = uniform_of(self);
  (void)generation; /* uniform draws need no per-transition state */
  /* Check every slot before changing anything, so a refused insert leaves
   * the sampler as it was. */
  for (uint32_t i = 0; i < n; ++i)
    if (slot[i] >= u->capacity)
      return fail(u, VMFER_ERROR_INVALID_ARGUMENT,
                  "insert: slot[%" PRIu32 "] = %" PRIu64
                  " is beyond the capacity %" PRIu64,
                  i, slot[i], u->capacity);
  /* A slot written again (the ring wrapped around) is already in the list. */
  for (uint32_t i = 0; i < n; ++i)
    if (!u->stored[slot[i]]) {
      u->stored[slot[i]] = 1;
      u->filled[u->count++] = slot[i];
    }
  return VMFER_OK;
}

static int32_t uniform_sample(const vmfer_sampler_t *self, uint32_t n,
                              double progress, uint64_t *slot_out,
                              float *weight_out) {
  uniform_t *u = uniform_of(self);
  (void)progress; /* an annealed schedule would use the run's progress */
  if (u->count == 0)
    return fail(u, VMFER_ERROR_INVALID_STATE,
                "sample: no slot has been inserted yet");
  for (uint32_t i = 0; i < n; ++i) {
    slot_out[i] = u->filled[rng_below(u->rng, u->count)];
    weight_out[i] = 1.0f;
  }
  return VMFER_OK;
}

/* With no feedback kinds in its info the sampler is not sent feedback; a
 * call is still checked, as a sampler that learns would check it. */
static int32_t uniform_update(const vmfer_sampler_t *self,
                              const vmfer_feedback_t *feedback) {
  uniform_t *u = uniform_of(self);
  for (uint32_t i = 0; i < feedback->size; ++i)
    if (feedback->slot[i] >= u->capacity)
      return fail(u, VMFER_ERROR_INVALID_ARGUMENT,
                  "update: slot[%" PRIu32 "] = %" PRIu64
                  " is beyond the capacity %" PRIu64,
                  i, feedback->slot[i], u->capacity);
  return VMFER_OK;
}

/* No extension: a sampler that asks for refresh batches would return its
 * vmfer.sampler.refresh/1 table here. */
static const void *uniform_get_extension(const vmfer_sampler_t *self,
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

/* The blob: tag, version, capacity, the filled slots in insertion order,
 * the generator. In the machine's byte order. */
static int32_t uniform_save(const vmfer_sampler_t *self,
                            const vmfer_ostream_t *out) {
  uniform_t *u = uniform_of(self);
  char tag[TAG_SIZE] = PLUGIN_ID;
  const uint32_t version = STATE_VERSION;
  if (!put(out, tag, sizeof tag) || !put(out, &version, sizeof version) ||
      !put(out, &u->capacity, sizeof u->capacity) ||
      !put(out, &u->count, sizeof u->count) ||
      !put(out, u->filled, u->count * sizeof u->filled[0]) ||
      !put(out, u->rng, sizeof u->rng))
    return fail(u, VMFER_ERROR_IO, "save: the stream refused the state");
  return VMFER_OK;
}

/* Reads into new arrays and replaces the instance's only when the whole
 * blob was valid: a refused load leaves the instance as it was. */
static int32_t uniform_load(const vmfer_sampler_t *self,
                            const vmfer_istream_t *in) {
  uniform_t *u = uniform_of(self);
  char tag[TAG_SIZE], expected[TAG_SIZE] = PLUGIN_ID;
  uint32_t version = 0;
  uint64_t capacity = 0, count = 0, rng[4] = {0};
  if (!get(in, tag, sizeof tag) || memcmp(tag, expected, sizeof tag) != 0)
    return fail(u, VMFER_ERROR_IO, "load: not a state of " PLUGIN_ID);
  if (!get(in, &version, sizeof version) || version != STATE_VERSION)
    return fail(u, VMFER_ERROR_IO,
                "load: state layout %" PRIu32 ", expected %" PRIu32, version,
                STATE_VERSION);
  if (!get(in, &capacity, sizeof capacity) || !get(in, &count, sizeof count))
    return fail(u, VMFER_ERROR_IO, "load: the state is truncated");
  if (capacity != u->capacity)
    return fail(u, VMFER_ERROR_IO,
                "load: the state is of a buffer of %" PRIu64
                " slots; this one has %" PRIu64,
                capacity, u->capacity);
  if (count > capacity)
    return fail(u, VMFER_ERROR_IO, "load: the state is corrupt");

  uint8_t *stored = calloc(capacity, 1);
  uint64_t *filled = malloc(capacity * sizeof *filled);
  int32_t st = VMFER_OK;
  if (!stored || !filled)
    st = fail(u, VMFER_ERROR_OUT_OF_MEMORY, "load: out of memory");
  else if (!get(in, filled, count * sizeof *filled) ||
           !get(in, rng, sizeof rng))
    st = fail(u, VMFER_ERROR_IO, "load: the state is truncated");
  for (uint64_t i = 0; st == VMFER_OK && i < count; ++i) {
    if (filled[i] >= capacity || stored[filled[i]])
      st = fail(u, VMFER_ERROR_IO, "load: the state lists a bad slot");
    else
      stored[filled[i]] = 1;
  }
  if (st != VMFER_OK) {
    free(stored);
    free(filled);
    return st;
  }
  free(u->stored);
  free(u->filled);
  u->stored = stored;
  u->filled = filled;
  u->count = count;
  memcpy(u->rng, rng, sizeof rng);
  return VMFER_OK;
}

static void uniform_destroy(const vmfer_sampler_t *self) {
  uniform_t *u = uniform_of(self);
  free(u->stored);
  free(u->filled);
  free(u);
}

/* --- descriptor, factory and entry ---------------------------------------- */

/* No parameters: params stays NULL and param_count 0. Designated
 * initialisers leave every member not named zero or NULL, which is what
 * offers, needs and reserved must be here. */
static const vmfer_plugin_desc_t kDescriptor = {
    .id = PLUGIN_ID,
    .name = "Uniform replay (C template)",
    .version = "1.0.0",
    .description =
        "Draws stored transitions uniformly at random, with replacement; "
        "importance weights are 1. A template of a sampler plugin in plain "
        "C (examples/c-templates/sampler.c)."};

static uint32_t factory_count(const vmfer_sampler_factory_t *factory) {
  (void)factory;
  return 1;
}

static const vmfer_plugin_desc_t *factory_descriptor(
    const vmfer_sampler_factory_t *factory, uint32_t index) {
  (void)factory;
  return index == 0 ? &kDescriptor : NULL;
}

static int32_t factory_create(const vmfer_sampler_factory_t *factory,
                              const char *plugin_id,
                              const vmfer_sampler_setup_t *setup,
                              const vmfer_params_t *params,
                              const vmfer_host_t *host,
                              const vmfer_sampler_t **instance_out, char *error,
                              uint32_t error_size) {
  (void)factory;
  (void)params; /* the schema is empty */
  (void)host;   /* a plugin may keep it for host->log and host->metric */
  *instance_out = NULL;
  if (strcmp(plugin_id, PLUGIN_ID) != 0) {
    snprintf(error, error_size, "this library has no sampler '%s'", plugin_id);
    return VMFER_ERROR_INVALID_ARGUMENT;
  }
  /* A sampler that needs a feedback kind refuses here, with a message, a
   * stream whose setup->sources lack it (vmfer_feedback_source_find). */
  if (setup->capacity > SIZE_MAX / sizeof(uint64_t)) {
    snprintf(error, error_size, "a capacity of %" PRIu64 " slots is too large",
             setup->capacity);
    return VMFER_ERROR_OUT_OF_MEMORY;
  }
  uniform_t *u = calloc(1, sizeof *u);
  if (u) {
    u->stored = calloc(setup->capacity, 1);
    u->filled = malloc(setup->capacity * sizeof *u->filled);
  }
  if (!u || !u->stored || !u->filled) {
    if (u) {
      free(u->stored);
      free(u->filled);
    }
    free(u);
    snprintf(error, error_size, "out of memory for %" PRIu64 " slots",
             setup->capacity);
    return VMFER_ERROR_OUT_OF_MEMORY;
  }
  u->capacity = setup->capacity;
  rng_seed(u->rng, setup->seed);

  /* Every function pointer is set: the host refuses a table with a NULL. */
  u->table.plugin_data = u;
  u->table.info = uniform_info;
  u->table.last_error = uniform_last_error;
  u->table.insert = uniform_insert;
  u->table.sample = uniform_sample;
  u->table.update = uniform_update;
  u->table.get_extension = uniform_get_extension;
  u->table.save = uniform_save;
  u->table.load = uniform_load;
  u->table.destroy = uniform_destroy;
  *instance_out = &u->table;
  return VMFER_OK;
}

static const vmfer_sampler_factory_t kFactory = {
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
  return strcmp(factory_id, VMFER_SAMPLER_FACTORY_ID) == 0 ? &kFactory : NULL;
}

/* The one exported symbol. */
VMFER_EXPORT const vmfer_entry_t vmfer_entry = {
    .abi_version = VMFER_ABI_VERSION_INIT,
    .init = entry_init,
    .deinit = entry_deinit,
    .get_factory = entry_get_factory};
