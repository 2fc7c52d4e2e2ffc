/*
 * vmfer/version.h -- the ABI version and its compatibility rule.
 *
 * A library declares the ABI version it was built against in its entry
 * (vmfer/entry.h). The host accepts a library when the majors are equal and
 * the library's minor is not newer than the host's: a minor release only adds
 * things (new extension ids, new constants), so an older library still works
 * with a newer host, while a newer library may rely on something this host
 * lacks. The patch number is informational.
 */
#ifndef VMFER_VERSION_H
#define VMFER_VERSION_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The ABI version these headers describe. */
#define VMFER_ABI_VERSION_MAJOR 1
#define VMFER_ABI_VERSION_MINOR 0
#define VMFER_ABI_VERSION_PATCH 0

/* A semantic version triple. Plain data, no ownership. */
typedef struct vmfer_version {
  /* Incompatible changes. Must equal the host's. */
  uint32_t major;
  /* Backwards-compatible additions. Must not exceed the host's. */
  uint32_t minor;
  /* Fixes that change no declaration. Informational. */
  uint32_t patch;
} vmfer_version_t;

/* Initialiser for the version these headers describe. */
#define VMFER_ABI_VERSION_INIT \
  { VMFER_ABI_VERSION_MAJOR, VMFER_ABI_VERSION_MINOR, VMFER_ABI_VERSION_PATCH }

/* Comparisons of the version these headers describe with major.minor.patch,
 * for the preprocessor as for code (e.g. #if VMFER_ABI_VERSION_GE(1, 1, 0)
 * around the use of something a later minor adds). */
#define VMFER_ABI_VERSION_EQ(maj, min, pat)                                \
  (VMFER_ABI_VERSION_MAJOR == (maj) && VMFER_ABI_VERSION_MINOR == (min) && \
   VMFER_ABI_VERSION_PATCH == (pat))
#define VMFER_ABI_VERSION_LT(maj, min, pat) \
  (VMFER_ABI_VERSION_MAJOR < (maj) ||       \
   (VMFER_ABI_VERSION_MAJOR == (maj) &&     \
    (VMFER_ABI_VERSION_MINOR < (min) ||     \
     (VMFER_ABI_VERSION_MINOR == (min) && VMFER_ABI_VERSION_PATCH < (pat)))))
#define VMFER_ABI_VERSION_GE(maj, min, pat) \
  (!VMFER_ABI_VERSION_LT(maj, min, pat))

/* Whether a host of ABI version host runs a library built against version
 * library: the rule above (the same major, the library's minor not newer
 * than the host's; the patch is not compared). 1 if so, else 0. */
static inline int vmfer_version_is_compatible(vmfer_version_t host,
                                              vmfer_version_t library) {
  return host.major == library.major && library.minor <= host.minor;
}

#ifdef __cplusplus
}
#endif

#endif /* VMFER_VERSION_H */
