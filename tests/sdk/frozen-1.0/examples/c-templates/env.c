/*
 * env.c -- a template for an environment plugin in plain C11.
 *
 * "c-point": a point mass on a line that has to be pushed to a target.
 *
 *   state   x (position), v (velocity); x starts uniform in [-1, 1], v = 0
 *   action  one force u in [-1, 1] (clipped there)
 *   wind    w uniform in [-wind, wind], drawn every step
 *   v'      = clamp(v + dt * (2 u + w), -2, 2)
 *   x'      = clamp(x + dt * v', -2, 2)     (v' = 0 when x' hits a wall)
 *   obs     [x' - target, v']
 *   reward  -|x' - target|
 *   end     truncated after max_episode_steps steps; never terminated
 *
 * Copy the file, change the id, the dynamics and the state, and keep the
 * parts every environment needs: one instance struct that holds everything
 * (the host keeps several instances alive at once, so nothing may live in
 * globals but read-only data), a last_error() message per instance,
 * save()/load() of the whole state, and the descriptor, factory and entry at
 * the end. It uses only <vmfer/vmfer.h> and the C standard library.
 */
#include <inttypes.h>
#include <math.h> /* isfinite (a macro: no libm needed) */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <vmfer/vmfer.h>

#define PLUGIN_ID "c-point"
/* The first bytes of every state blob: the id, padded with NULs, then the
 * layout version. load() refuses a blob that starts otherwise. */
#define STATE_VERSION ((uint32_t)1)
#define TAG_SIZE 16

#define DT 0.05
#define MAX_SPEED 2.0
#define WALL 2.0

/* --- the instance --------------------------------------------------------- */

/* Everything one instance owns. The function table comes first and its
 * plugin_data points back to this struct. */
typedef struct point {
  vmfer_env_t table;
  vmfer_env_spec_t spec; /* per instance: max_episode_steps is a parameter */
  char error[256];       /* what last_error() returns */

  /* Parameters, copied at create (the reader is gone after create). */
  double target;
  double wind;

  /* The simulation: what save() writes and load() restores. */
  double x, v;
  uint32_t t;      /* steps taken in this episode */
  int32_t running; /* 1 between reset() and the step that ends the episode */
  uint64_t rng;    /* splitmix64 state, re-seeded by reset() */
} point_t;

/* Read-only data may be shared by all instances. */
static const float kActionLow[1] = {-1.0f};
static const float kActionHigh[1] = {1.0f};

static point_t *point_of(const vmfer_env_t *self) {
  return (point_t *)self->plugin_data;
}

/* Records a message for last_error() and returns status, so that a failing
 * call is `return fail(p, VMFER_ERROR_..., "what: %d", value);`. */
static int32_t fail(point_t *p, int32_t status, const char *format, ...) {
  va_list args;
  va_start(args, format);
  vsnprintf(p->error, sizeof p->error, format, args);
  va_end(args);
  return status;
}

/* splitmix64 (Steele, Lea and Flood 2014): one 64-bit word of state, enough
 * for an environment. Its output depends on nothing but the seed. */
static uint64_t rng_next(uint64_t *state) {
  uint64_t z = (*state += 0x9e3779b97f4a7c15u);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
  return z ^ (z >> 31);
}

/* Uniform in [lo, hi), from the top 53 bits. */
static double rng_uniform(uint64_t *state, double lo, double hi) {
  const double u = (double)(rng_next(state) >> 11) * (1.0 / 9007199254740992.0);
  return lo + (hi - lo) * u;
}

static double clamp(double value, double lo, double hi) {
  return value < lo ? lo : value > hi ? hi : value;
}

static void observe(const point_t *p, float *obs_out) {
  obs_out[0] = (float)(p->x - p->target);
  obs_out[1] = (float)p->v;
}

/* --- the environment's functions ------------------------------------------ */

static const vmfer_env_spec_t *point_spec(const vmfer_env_t *self) {
  return &point_of(self)->spec;
}

static const char *point_last_error(const vmfer_env_t *self) {
  return point_of(self)->error;
}

static int32_t point_reset(const vmfer_env_t *self, uint64_t seed,
                           float *obs_out) {
  point_t *p = point_of(self);
  p->rng = seed; /* the same seed gives the same episode */
  p->x = rng_uniform(&p->rng, -1.0, 1.0);
  p->v = 0.0;
  p->t = 0;
  p->running = 1;
  observe(p, obs_out);
  return VMFER_OK;
}

static int32_t point_step(const vmfer_env_t *self, const float *action,
                          float *obs_out, vmfer_step_result_t *result) {
  point_t *p = point_of(self);
  /* Refuse before changing anything, so a refused step leaves the episode
   * as it was. */
  if (!p->running && p->t == 0)
    return fail(p, VMFER_ERROR_INVALID_STATE, "step: call reset() first");
  if (!p->running)
    return fail(p, VMFER_ERROR_INVALID_STATE,
                "step: the episode ended after %" PRIu32 " steps; call reset()",
                p->t);
  if (!isfinite(action[0]))
    return fail(p, VMFER_ERROR_NOT_FINITE, "step: action[0] is %f",
                (double)action[0]);

  const double u = clamp(action[0], kActionLow[0], kActionHigh[0]);
  const double w = rng_uniform(&p->rng, -p->wind, p->wind);
  p->v = clamp(p->v + DT * (2.0 * u + w), -MAX_SPEED, MAX_SPEED);
  p->x += DT * p->v;
  if (p->x < -WALL || p->x > WALL) {
    p->x = clamp(p->x, -WALL, WALL);
    p->v = 0.0;
  }
  ++p->t;

  observe(p, obs_out);
  const double d = p->x - p->target;
  result->reward = d < 0 ? d : -d;
  result->terminated = 0;
  result->truncated = p->t >= p->spec.max_episode_steps;
  if (result->truncated) p->running = 0;
  return VMFER_OK;
}

/* No extension: a goal task would return its vmfer.env.goal/1 table here. */
static const void *point_get_extension(const vmfer_env_t *self,
                                       const char *id) {
  (void)self;
  (void)id;
  return NULL;
}

/* --- save and load -------------------------------------------------------- */

/* The stream reports success as "all size bytes"; anything else is a
 * failure that save() and load() turn into VMFER_ERROR_IO. */
static int put(const vmfer_ostream_t *out, const void *data, uint64_t size) {
  return out->write(out, data, size) == (int64_t)size;
}
static int get(const vmfer_istream_t *in, void *data, uint64_t size) {
  return in->read(in, data, size) == (int64_t)size;
}

/* The blob: tag, version, the parameters it was saved with, the
 * simulation. Field by field, in the machine's byte order (checkpoints are
 * resumed on the machine that wrote them, or one like it). */
static int32_t point_save(const vmfer_env_t *self, const vmfer_ostream_t *out) {
  point_t *p = point_of(self);
  char tag[TAG_SIZE] = PLUGIN_ID;
  const uint32_t version = STATE_VERSION;
  if (!put(out, tag, sizeof tag) || !put(out, &version, sizeof version) ||
      !put(out, &p->target, sizeof p->target) ||
      !put(out, &p->wind, sizeof p->wind) ||
      !put(out, &p->spec.max_episode_steps, sizeof(uint32_t)) ||
      !put(out, &p->x, sizeof p->x) || !put(out, &p->v, sizeof p->v) ||
      !put(out, &p->t, sizeof p->t) ||
      !put(out, &p->running, sizeof p->running) ||
      !put(out, &p->rng, sizeof p->rng))
    return fail(p, VMFER_ERROR_IO, "save: the stream refused the state");
  return VMFER_OK;
}

/* Reads everything into a copy first and changes the instance only when the
 * whole blob was valid: a refused load leaves the instance as it was. */
static int32_t point_load(const vmfer_env_t *self, const vmfer_istream_t *in) {
  point_t *p = point_of(self);
  point_t s = *p;
  char tag[TAG_SIZE], expected[TAG_SIZE] = PLUGIN_ID;
  uint32_t version = 0, max_steps = 0;
  if (!get(in, tag, sizeof tag) || memcmp(tag, expected, sizeof tag) != 0)
    return fail(p, VMFER_ERROR_IO, "load: not a state of " PLUGIN_ID);
  if (!get(in, &version, sizeof version) || version != STATE_VERSION)
    return fail(p, VMFER_ERROR_IO,
                "load: state layout %" PRIu32 ", expected %" PRIu32, version,
                STATE_VERSION);
  if (!get(in, &s.target, sizeof s.target) ||
      !get(in, &s.wind, sizeof s.wind) ||
      !get(in, &max_steps, sizeof max_steps) || !get(in, &s.x, sizeof s.x) ||
      !get(in, &s.v, sizeof s.v) || !get(in, &s.t, sizeof s.t) ||
      !get(in, &s.running, sizeof s.running) || !get(in, &s.rng, sizeof s.rng))
    return fail(p, VMFER_ERROR_IO, "load: the state is truncated");
  /* A state of the same plugin with other parameters is not this one's. */
  if (s.target != p->target || s.wind != p->wind ||
      max_steps != p->spec.max_episode_steps)
    return fail(p, VMFER_ERROR_IO,
                "load: the state was saved with target = %g, wind = %g, "
                "max_episode_steps = %" PRIu32
                "; this instance has %g, %g, %" PRIu32,
                s.target, s.wind, max_steps, p->target, p->wind,
                p->spec.max_episode_steps);
  if (!isfinite(s.x) || !isfinite(s.v) || s.t > max_steps ||
      (s.running != 0 && s.running != 1))
    return fail(p, VMFER_ERROR_IO, "load: the state is corrupt");
  *p = s;
  return VMFER_OK;
}

static void point_destroy(const vmfer_env_t *self) { free(point_of(self)); }

/* --- descriptor, factory and entry ---------------------------------------- */

/* The parameter schema. The host validates the user's values against it
 * (types, ranges) and hands create() every value, defaults filled in. */
static const vmfer_param_desc_t kParams[] = {
    {.name = "target",
     .doc = "position the mass has to reach",
     .type = VMFER_PARAM_FLOAT,
     .flags = VMFER_PARAM_HAS_MIN | VMFER_PARAM_HAS_MAX,
     .default_float = 0.5,
     .min = -1.5,
     .max = 1.5},
    {.name = "wind",
     .doc = "largest random force added each step (action units)",
     .type = VMFER_PARAM_FLOAT,
     .flags = VMFER_PARAM_HAS_MIN | VMFER_PARAM_HAS_MAX,
     .default_float = 0.1,
     .min = 0.0,
     .max = 1.0},
    {.name = "max_episode_steps",
     .doc = "steps until the episode is truncated",
     .type = VMFER_PARAM_INT,
     .flags = VMFER_PARAM_HAS_MIN | VMFER_PARAM_HAS_MAX,
     .default_int = 200,
     .min = 1,
     .max = 1000000}};

/* Designated initialisers: every member not named is zero or NULL, which is
 * what offers, needs and reserved must be here. */
static const vmfer_plugin_desc_t kDescriptor = {
    .id = PLUGIN_ID,
    .name = "Point mass (C template)",
    .version = "1.0.0",
    .description =
        "Push a point mass on a line to a target with a force in [-1, 1]: "
        "2 observations (offset from the target, velocity), reward "
        "-|x - target|, truncated after max_episode_steps. A template of "
        "an environment plugin in plain C (examples/c-templates/env.c).",
    .params = kParams,
    .param_count = sizeof kParams / sizeof kParams[0]};

static uint32_t factory_count(const vmfer_env_factory_t *factory) {
  (void)factory;
  return 1;
}

static const vmfer_plugin_desc_t *factory_descriptor(
    const vmfer_env_factory_t *factory, uint32_t index) {
  (void)factory;
  return index == 0 ? &kDescriptor : NULL;
}

static int32_t factory_create(const vmfer_env_factory_t *factory,
                              const char *plugin_id,
                              const vmfer_params_t *params,
                              const vmfer_host_t *host,
                              const vmfer_env_t **instance_out, char *error,
                              uint32_t error_size) {
  (void)factory;
  (void)host; /* a plugin may keep it for host->log and host->metric */
  *instance_out = NULL;
  if (strcmp(plugin_id, PLUGIN_ID) != 0) {
    snprintf(error, error_size, "this library has no environment '%s'",
             plugin_id);
    return VMFER_ERROR_INVALID_ARGUMENT;
  }
  point_t *p = calloc(1, sizeof *p);
  if (!p) {
    snprintf(error, error_size, "out of memory");
    return VMFER_ERROR_OUT_OF_MEMORY;
  }
  /* The values satisfy the schema; a getter fails only when the name or the
   * type does not match it, which is a bug of this file. */
  int64_t max_steps = 0;
  int32_t st = params->get_float(params, "target", &p->target);
  if (st == VMFER_OK) st = params->get_float(params, "wind", &p->wind);
  if (st == VMFER_OK)
    st = params->get_int(params, "max_episode_steps", &max_steps);
  if (st != VMFER_OK) {
    free(p);
    snprintf(error, error_size, "cannot read a parameter of the schema");
    return VMFER_ERROR_INTERNAL;
  }

  p->spec.obs_dim = 2;
  p->spec.action_dim = 1;
  p->spec.goal_dim = 0;
  p->spec.max_episode_steps = (uint32_t)max_steps;
  p->spec.action_low = kActionLow;
  p->spec.action_high = kActionHigh;

  /* Every function pointer is set: the host refuses a table with a NULL. */
  p->table.plugin_data = p;
  p->table.spec = point_spec;
  p->table.last_error = point_last_error;
  p->table.reset = point_reset;
  p->table.step = point_step;
  p->table.get_extension = point_get_extension;
  p->table.save = point_save;
  p->table.load = point_load;
  p->table.destroy = point_destroy;
  *instance_out = &p->table;
  return VMFER_OK;
}

static const vmfer_env_factory_t kFactory = {.count = factory_count,
                                             .descriptor = factory_descriptor,
                                             .create = factory_create};

/* Nothing to acquire for the whole library: no files, no devices. */
static int32_t entry_init(const char *library_path, char *error,
                          uint32_t error_size) {
  (void)library_path;
  (void)error;
  (void)error_size;
  return VMFER_OK;
}

static void entry_deinit(void) {}

static const void *entry_get_factory(const char *factory_id) {
  return strcmp(factory_id, VMFER_ENV_FACTORY_ID) == 0 ? &kFactory : NULL;
}

/* The one exported symbol. */
VMFER_EXPORT const vmfer_entry_t vmfer_entry = {
    .abi_version = VMFER_ABI_VERSION_INIT,
    .init = entry_init,
    .deinit = entry_deinit,
    .get_factory = entry_get_factory};
