// vmfer/sdk/nn/nn.hpp -- the SDK's neural-network core for algorithm plugins:
// batched float32 MLPs on OpenBLAS, Adam, Polyak updates, critic ensembles
// with their target reductions (min, mean, mean - beta std), the
// tanh-squashed Gaussian policy head, the deterministic tanh-to-box head and
// the compute threads that run an ensemble's critics side by side.
// Link the vmfer::nn CMake target (sdk/vmfer/sdk/nn/nn.cmake).
//
// Not included here: the algorithm bases built on this core,
// actor_critic.hpp (ActorCritic: the plumbing of an ensemble actor-critic)
// and soft_actor_critic.hpp (SoftActorCritic: SAC's steps, shared by sac and
// redq).
#pragma once

#include "adam.hpp"
#include "blas.hpp"
#include "critics.hpp"
#include "denormals.hpp"
#include "ensemble_target.hpp"
#include "mlp.hpp"
#include "squashed_gaussian.hpp"
#include "tanh_box.hpp"
#include "workers.hpp"
