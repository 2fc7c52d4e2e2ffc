/* Every ABI header compiles on its own, in C++17, with -pedantic -Werror. */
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

extern "C" int vmfer_headers_cxx17();
int vmfer_headers_cxx17() { return VMFER_ABI_VERSION_MAJOR; }
