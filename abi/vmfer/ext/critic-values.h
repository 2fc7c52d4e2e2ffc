/*
 * vmfer/ext/critic-values.h -- the name under which ABI 1.0 published the
 * critic-values extension ("vmfer.algorithm.critic-values/1"); it is now
 * vmfer/ext/algorithm-critic-values.h, named like the other extensions by
 * the kind of plugin that offers it. This header only includes that one, so
 * that code written against 1.0 keeps compiling; new code includes the new
 * name.
 */
#ifndef VMFER_EXT_CRITIC_VALUES_H
#define VMFER_EXT_CRITIC_VALUES_H

#include "algorithm-critic-values.h"

#endif /* VMFER_EXT_CRITIC_VALUES_H */
