/*
 * vmfer/vmfer.h -- includes the whole vmfer plugin ABI.
 */
#ifndef VMFER_VMFER_H
#define VMFER_VMFER_H

#include "algorithm.h"
#include "batch.h"
#include "entry.h"
#include "env.h"
#include "ext/action-gradients.h"
#include "ext/env-goal.h"
#include "ext/env-render.h"
#include "host.h"
#include "params.h"
#include "plugin.h"
#include "sampler.h"
#include "status.h"
#include "stream.h"
#include "version.h"

#endif /* VMFER_VMFER_H */
