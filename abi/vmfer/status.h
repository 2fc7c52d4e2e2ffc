/*
 * vmfer/status.h -- status codes returned by every fallible ABI call.
 *
 * Every function that can fail returns an int32_t status: VMFER_OK (zero) on
 * success, one of the positive codes below on failure. After a failure on an
 * instance, that instance's last_error() returns a human-readable message
 * that says what was wrong (the message is what users see, so it names the
 * offending value, index or file). Codes are stable; new ones may be added in
 * a minor version, so a host treats an unknown code like VMFER_ERROR_INTERNAL.
 */
#ifndef VMFER_STATUS_H
#define VMFER_STATUS_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Success. */
#define VMFER_OK ((int32_t)0)
/* An argument was out of its documented domain: a NULL pointer where one is
 * required, a size or shape that does not match the specs, a bad value. */
#define VMFER_ERROR_INVALID_ARGUMENT ((int32_t)1)
/* The call is not allowed in the instance's current state (e.g. step() before
 * the first reset()). */
#define VMFER_ERROR_INVALID_STATE ((int32_t)2)
/* An input or a computed value was NaN or infinite. */
#define VMFER_ERROR_NOT_FINITE ((int32_t)3)
/* The instance does not support the requested operation or configuration. */
#define VMFER_ERROR_UNSUPPORTED ((int32_t)4)
/* A stream, file or resource could not be read or written, or its contents
 * were not what was expected (e.g. a state blob of another plugin). */
#define VMFER_ERROR_IO ((int32_t)5)
/* Memory could not be allocated. */
#define VMFER_ERROR_OUT_OF_MEMORY ((int32_t)6)
/* Anything else: a bug or an unexpected condition inside the plugin. */
#define VMFER_ERROR_INTERNAL ((int32_t)7)

/* Capacity, including the terminating NUL, of every error buffer the host
 * hands to a plugin (init, create). Longer messages are truncated. */
#define VMFER_ERROR_BUFFER_SIZE ((uint32_t)1024)

/* The name of a status code, as spelled above ("VMFER_OK",
 * "VMFER_ERROR_IO", ...), for messages and logs; "unknown status" for a
 * code these headers do not know (a newer minor's, or a bug). A static
 * string, never NULL. */
static inline const char *vmfer_status_name(int32_t status) {
  switch (status) {
    case VMFER_OK:
      return "VMFER_OK";
    case VMFER_ERROR_INVALID_ARGUMENT:
      return "VMFER_ERROR_INVALID_ARGUMENT";
    case VMFER_ERROR_INVALID_STATE:
      return "VMFER_ERROR_INVALID_STATE";
    case VMFER_ERROR_NOT_FINITE:
      return "VMFER_ERROR_NOT_FINITE";
    case VMFER_ERROR_UNSUPPORTED:
      return "VMFER_ERROR_UNSUPPORTED";
    case VMFER_ERROR_IO:
      return "VMFER_ERROR_IO";
    case VMFER_ERROR_OUT_OF_MEMORY:
      return "VMFER_ERROR_OUT_OF_MEMORY";
    case VMFER_ERROR_INTERNAL:
      return "VMFER_ERROR_INTERNAL";
    default:
      return "unknown status";
  }
}

#ifdef __cplusplus
}
#endif

#endif /* VMFER_STATUS_H */
