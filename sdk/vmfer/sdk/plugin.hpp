// vmfer/sdk/plugin.hpp -- write a plugin as a C++ class, export it with one
// macro.
//
//   class Uniform : public vmfer::sdk::Sampler {
//    public:
//     static vmfer::sdk::Descriptor descriptor();
//     explicit Uniform(const vmfer::sdk::SamplerContext &ctx);
//     void insert(...) override; void sample(...) override;
//   };
//   VMFER_PLUGIN_LIBRARY(Uniform)
//
// The SDK generates the C entry, factories and function tables, keeps each
// instance's last_error() string, and turns every exception thrown by plugin
// code into the status code it carries (vmfer/sdk/error.hpp). A library may
// list any number of classes of any kinds: VMFER_PLUGIN_LIBRARY(Hopper, Ant).
//
// Each class needs: a static descriptor(), a constructor from its kind's
// context, and the pure virtual members of its base. Everything else has a
// default: save()/load() throw Unsupported, extension() returns nullptr.
//
// This header includes the whole plugin side of the SDK (and the C ABI,
// <vmfer/vmfer.h>). Its parts, each readable on its own:
//
//   host.hpp          Host: logging, metrics, the host's extensions
//   env.hpp           Env, EnvSpec, EnvContext        (environments)
//   algorithm.hpp     Algorithm, AlgorithmContext     (algorithms)
//   sampler.hpp       Sampler, SamplerContext         (replay samplers)
//   glue/             the C side, made from those classes:
//     barrier.hpp         exceptions -> status codes and last_error()
//     descriptor.hpp      Descriptor -> vmfer_plugin_desc_t
//     env_glue.hpp        Env -> vmfer_env_t, object_of(env)
//     algorithm_glue.hpp  Algorithm -> vmfer_algorithm_t (feedback and
//                         critic-values extensions), object_of(algorithm)
//     sampler_glue.hpp    Sampler -> vmfer_sampler_t, object_of(sampler)
//     library.hpp         registries, factories, the entry and
//                         VMFER_PLUGIN_LIBRARY
//
// How a plugin offers an extension of its own, without editing the SDK, is
// at the top of env.hpp, algorithm.hpp and sampler.hpp: override
// extension(id), which the SDK asks first (before its own tables; for
// environments, for every id but the goal and render ones).
#pragma once

#include <vmfer/vmfer.h>

#include "algorithm.hpp"
#include "env.hpp"
#include "error.hpp"
#include "glue/library.hpp"
#include "host.hpp"
#include "params.hpp"
#include "sampler.hpp"
#include "state.hpp"
