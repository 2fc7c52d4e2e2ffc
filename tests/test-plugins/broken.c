/* Deliberately broken plugin libraries, one per BROKEN_* definition, for the
 * host's refusal tests. Each is a minimal hand-written C plugin (no SDK), so
 * the tests also show that plain C plugins work. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <vmfer/vmfer.h>

#ifndef ENV_ID
#define ENV_ID "broken-env"
#endif

/* --- a minimal, valid environment: obs = [t], 1 action, 5 steps ---------- */
/* Each instance owns its state: the host creates several live instances of
 * one plugin (the training and the evaluation environment). */
typedef struct {
  int t;
} state_t;
#ifdef BROKEN_SHARED_STATE
static state_t g_shared; /* the bug: every instance uses the same state */
static state_t *state_of(const vmfer_env_t *self) {
  (void)self;
  return &g_shared;
}
#else
static state_t *state_of(const vmfer_env_t *self) {
  return (state_t *)self->plugin_data;
}
#endif
static const float g_low[1] = {-1.0f}, g_high[1] = {1.0f};
static const vmfer_env_spec_t g_spec = {1, 1, 0, 5, g_low, g_high};

static const vmfer_env_spec_t *env_spec(const vmfer_env_t *self) {
  (void)self;
  return &g_spec;
}
static const char *env_last_error(const vmfer_env_t *self) {
  (void)self;
  return "";
}
static int32_t env_reset(const vmfer_env_t *self, uint64_t seed, float *obs) {
  (void)seed;
  state_of(self)->t = 0;
  obs[0] = 0.0f;
  return VMFER_OK;
}
static int32_t env_step(const vmfer_env_t *self, const float *action,
                        float *obs, vmfer_step_result_t *r) {
  state_t *st = state_of(self);
  (void)action;
  st->t++;
  obs[0] = (float)st->t;
#ifdef BROKEN_HANG_STEP
  if (st->t == 2)
    for (;;) pause(); /* a step that never returns */
#endif
#ifdef BROKEN_CRASH
  if (st->t == 2) {
    volatile int *null = NULL;
    *null = 1; /* a plugin bug the checker must survive */
  }
#endif
#ifdef BROKEN_NAN_OBS
  if (st->t == 3) obs[0] = 0.0f / 0.0f;
#endif
  r->reward = 0.0;
  r->terminated = 0;
  r->truncated = st->t >= 5;
  return VMFER_OK;
}
static const void *env_ext(const vmfer_env_t *self, const char *id) {
  (void)self;
  (void)id;
  return NULL;
}
static int32_t env_save(const vmfer_env_t *self, const vmfer_ostream_t *o) {
  (void)self;
  (void)o;
  return VMFER_ERROR_UNSUPPORTED;
}
static int32_t env_load(const vmfer_env_t *self, const vmfer_istream_t *i) {
  (void)self;
  (void)i;
  return VMFER_ERROR_UNSUPPORTED;
}
/* An instance: its function table (first, so that the host's pointer is the
 * allocation) and its state. */
typedef struct {
  vmfer_env_t env;
  state_t state;
} instance_t;

static void env_destroy(const vmfer_env_t *self) { free((void *)self); }

static const vmfer_env_t g_env = {
    NULL,    env_spec, env_last_error, env_reset,
#ifdef BROKEN_NULL_STEP
    NULL,
#else
    env_step,
#endif
    env_ext, env_save, env_load,       env_destroy};

#ifdef BROKEN_BAD_OFFERS
/* An offered id without a version. */
static const char *const g_bad_offers[] = {"vmfer.env.render"};
#endif

static const vmfer_plugin_desc_t g_desc = {
#ifdef BROKEN_BAD_ID
    "Bad Id!",
#else
    ENV_ID,
#endif
    "Broken test environment",
#ifdef BROKEN_BAD_VERSION
    "1.2", /* not MAJOR.MINOR.PATCH */
#else
    "0.0.1",
#endif
    "A test double for the host's refusal tests.",
    NULL,
    0,
    0,
#ifdef BROKEN_BAD_OFFERS
    g_bad_offers,
    NULL,
    1,
#else
    NULL,
    NULL,
    0,
#endif
    0};

static uint32_t f_count(const vmfer_env_factory_t *f) {
  (void)f;
  return 1;
}
static const vmfer_plugin_desc_t *f_desc(const vmfer_env_factory_t *f,
                                         uint32_t i) {
  (void)f;
  return i == 0 ? &g_desc : NULL;
}
static int32_t f_create(const vmfer_env_factory_t *f, const char *id,
                        const vmfer_params_t *params, const vmfer_host_t *host,
                        const vmfer_env_t **out, char *error,
                        uint32_t error_size) {
  (void)f;
  (void)id;
  (void)params;
  (void)host;
#ifdef BROKEN_CREATE
  *out = NULL;
  snprintf(error, error_size, "cannot open the simulator device /dev/sim0");
  return VMFER_ERROR_IO;
#else
  instance_t *inst = (instance_t *)calloc(1, sizeof(instance_t));
  if (!inst) {
    snprintf(error, error_size, "out of memory");
    return VMFER_ERROR_OUT_OF_MEMORY;
  }
  inst->env = g_env;
  inst->env.plugin_data = &inst->state;
  *out = &inst->env;
  return VMFER_OK;
#endif
}
static const vmfer_env_factory_t g_factory = {f_count, f_desc, f_create};

#ifdef BROKEN_CRASH_AFTER_OTHERS
/* Whether this process is the host's probe process (vmfer __probe-library). */
static int in_probe_process(void) {
  char cmdline[4096];
  FILE *f = fopen("/proc/self/cmdline", "rb");
  if (!f) return 0;
  const size_t n = fread(cmdline, 1, sizeof cmdline, f);
  fclose(f);
  for (size_t i = 0; i + 15 <= n; ++i)
    if (memcmp(cmdline + i, "__probe-library", 15) == 0) return 1;
  return 0;
}
#endif

static int32_t e_init(const char *path, char *error, uint32_t error_size) {
  (void)path;
#if defined(BROKEN_CRASH_AFTER_OTHERS)
  /* Crashes only in a probe process that initialised another of these
   * libraries first: loaded alone, or in the host, it is a valid plugin. The
   * loader must judge it again alone before refusing it. */
  if (getenv("VMFER_TEST_BROKEN_INITS") && in_probe_process()) {
    volatile int *null = NULL;
    *null = 1;
  }
#endif
  setenv("VMFER_TEST_BROKEN_INITS", "1", 1);
#if defined(BROKEN_CRASH_INIT)
  {
    volatile int *null = NULL;
    *null = 1; /* a library that crashes while it initialises */
  }
#elif defined(BROKEN_HANG_INIT)
  for (;;) pause(); /* a library that never returns from init */
#endif
#ifdef BROKEN_INIT
  snprintf(error, error_size, "licence file not found");
  return VMFER_ERROR_IO;
#else
  (void)error;
  (void)error_size;
  return VMFER_OK;
#endif
}
static void e_deinit(void) {}
static const void *e_get_factory(const char *id) {
#ifdef BROKEN_CRASH_FACTORY
  volatile int *null = NULL;
  *null = 1; /* a library that crashes when asked for a factory */
#endif
  return strcmp(id, VMFER_ENV_FACTORY_ID) == 0 ? &g_factory : NULL;
}

#ifndef BROKEN_NO_ENTRY
VMFER_EXPORT const vmfer_entry_t vmfer_entry = {
#if defined(BROKEN_MAJOR)
    {VMFER_ABI_VERSION_MAJOR + 1, 0, 0},
#elif defined(BROKEN_MINOR)
    {VMFER_ABI_VERSION_MAJOR, VMFER_ABI_VERSION_MINOR + 1, 0},
#else
    VMFER_ABI_VERSION_INIT,
#endif
    e_init,
    e_deinit,
#ifdef BROKEN_NULL_FACTORY_FN
    NULL
#else
    e_get_factory
#endif
};
#else
VMFER_EXPORT const int not_the_entry = 1;
#endif
