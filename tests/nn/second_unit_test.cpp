// A second source file of nn_test that includes the networks as nn_test.cpp
// does: a plugin made of several source files is built so, and it links only
// while the SDK's headers define nothing that is not inline (the AVX2
// kernels of kernels.hpp once were, and this binary failed to link with
// "multiple definition").
#include <catch2/catch.hpp>

#include <vector>

#include <vmfer/sdk/nn/actor_critic.hpp>
#include <vmfer/sdk/nn/nn.hpp>
#include <vmfer/sdk/nn/soft_actor_critic.hpp>

TEST_CASE("the networks link and run from a second source file", "[nn]") {
  using namespace vmfer::sdk::nn;
  // z <- max(z + b, 0) over a 2 x 3 block, through the kernels' dispatch.
  std::vector<float> z = {-1.0f, 0.5f, 2.0f, -3.0f, 0.0f, 1.0f};
  const std::vector<float> b = {0.5f, 1.0f};
  kernels::bias_relu(z.data(), b.data(), 2, 3);
  CHECK(z == std::vector<float>{0.0f, 1.5f, 2.5f, 0.0f, 0.5f, 2.0f});
  // t <- (1 - tau) t + tau s
  std::vector<float> t = {1.0f, 2.0f}, src = {3.0f, 4.0f};
  kernels::polyak(t.data(), src.data(), t.size(), 0.5f);
  CHECK(t == std::vector<float>{2.0f, 3.0f});
}
