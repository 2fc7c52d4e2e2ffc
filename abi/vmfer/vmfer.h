/*
 * vmfer/vmfer.h -- includes the whole vmfer plugin ABI.
 */
#ifndef VMFER_VMFER_H
#define VMFER_VMFER_H

#include "algorithm.h"
#include "batch.h"
#include "conventions.h"
#include "entry.h"
#include "env.h"
#include "ext/algorithm-critic-values.h"
#include "ext/algorithm-feedback.h"
#include "ext/env-goal.h"
#include "ext/env-render.h"
#include "ext/sampler-refresh.h"
#include "feedback.h"
#include "feedback/action-gradients.h"
#include "feedback/actor-actions.h"
#include "feedback/actor-weights.h"
#include "feedback/td-error.h"
#include "host.h"
#include "params.h"
#include "plugin.h"
#include "sampler.h"
#include "status.h"
#include "stream.h"
#include "version.h"

#endif /* VMFER_VMFER_H */
