/* Every ABI header compiles on its own, in C11, with -pedantic -Werror. */
#include <vmfer/algorithm.h>
#include <vmfer/batch.h>
#include <vmfer/conventions.h>
#include <vmfer/entry.h>
#include <vmfer/env.h>
#include <vmfer/ext/algorithm-critic-values.h>
#include <vmfer/ext/algorithm-feedback.h>
#include <vmfer/ext/critic-values.h>
#include <vmfer/ext/env-goal.h>
#include <vmfer/ext/env-render.h>
#include <vmfer/ext/sampler-refresh.h>
#include <vmfer/feedback.h>
#include <vmfer/feedback/action-gradients.h>
#include <vmfer/feedback/actor-actions.h>
#include <vmfer/feedback/actor-weights.h>
#include <vmfer/feedback/td-error.h>
#include <vmfer/host.h>
#include <vmfer/params.h>
#include <vmfer/plugin.h>
#include <vmfer/sampler.h>
#include <vmfer/status.h>
#include <vmfer/stream.h>
#include <vmfer/version.h>
#include <vmfer/vmfer.h>

int vmfer_headers_c11(void) { return VMFER_ABI_VERSION_MAJOR; }

/* The conveniences of version.h and status.h, compiled as C11: the
 * preprocessor form of the version comparisons, then their values and the
 * inline functions, for abi_test.cpp to compare with the C++ build. */
#if !VMFER_ABI_VERSION_GE(1, 0, 0) || VMFER_ABI_VERSION_GE(2, 0, 0) || \
    !VMFER_ABI_VERSION_LT(1, 99, 0) || VMFER_ABI_VERSION_LT(1, 0, 0)
#error "the ABI version comparisons disagree with the version 1.0.x"
#endif
int vmfer_version_is_compatible_c11(uint32_t host_major, uint32_t host_minor,
                                    uint32_t lib_major, uint32_t lib_minor) {
  const vmfer_version_t host = {host_major, host_minor, 7};
  const vmfer_version_t library = {lib_major, lib_minor, 3};
  return vmfer_version_is_compatible(host, library);
}
const char *vmfer_status_name_c11(int32_t status) {
  return vmfer_status_name(status);
}
