// Checkpoints: one file, checkpoint.vmfer, in the run folder, holding
// everything a run is (see docs/experiments.md for the format).
#pragma once

#include <string>

#include <vmfer/vmfer.h>

#include "config.hpp"
#include "instances.hpp"

namespace vmfer::host {

/// The file name of a run folder's checkpoint.
inline constexpr const char *kCheckpointFile = "checkpoint.vmfer";

/// The algorithm setup the trainer creates its algorithm with, for a
/// configuration and the training environment's spec.
vmfer_algorithm_setup_t algorithm_setup(const Config &config,
                                        const vmfer_env_spec_t &spec);

/// Loads the algorithm state saved in RUN_DIR/checkpoint.vmfer into alg,
/// which must have been created from the run's configuration. Throws
/// ConfigError (no or unreadable checkpoint) or RunError.
void restore_algorithm(const std::string &run_dir, AlgorithmHandle &alg);

}  // namespace vmfer::host
