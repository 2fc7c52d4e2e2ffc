// The parameters, the setup and the library's entry of lower-mean
// (lower_mean.hpp); the networks are built here and trained by the SDK's
// soft actor-critic and by actor.cpp.
#include "lower_mean.hpp"

#include <string>

using namespace vmfer::sdk;

Descriptor LowerMean::descriptor() {
  const Config d;
  // L stands after the ensemble's parameters, before the networks'.
  return describe("lower-mean", "Lower-mean SAC",
                  "Soft Actor-Critic over K critics whose policy maximises "
                  "the mean of the L lowest critics of each sample (L = 1: "
                  "SAC, L = K: the ensemble mean). Offers per-critic action "
                  "gradients (vMFER).",
                  d.schema({{integer("lowest", d.lowest,
                                     "L, the lowest critics of each sample "
                                     "whose mean the policy maximises")
                                 .range(1, 64)}}));
}

void LowerMean::Config::read(const Params &p) {
  SoftActorCriticConfig::read(p);
  lowest = int(p.integer("lowest"));
}

LowerMean::LowerMean(const AlgorithmContext &ctx)
    : LowerMean(ctx.setup, read_config<Config>(ctx.params), ctx.host) {}

LowerMean::LowerMean(const vmfer_algorithm_setup_t &setup, const Config &config,
                     Host host)
    : SoftActorCritic("lower-mean", setup, config, host),
      lowest_(config.lowest) {
  require(lowest_ >= 1 && lowest_ <= num_critics(),
          "lower-mean: lowest must be in 1..num_critics (got " +
              std::to_string(lowest_) + ")");
  order_.assign(num_critics(), 0);
  chosen_.assign(std::size_t(lowest_) * max_batch_, 0);
}

VMFER_PLUGIN_LIBRARY(LowerMean)
