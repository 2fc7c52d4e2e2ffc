// Tests of the SDK's neural-network core (vmfer/sdk/nn): finite-difference
// checks of the MLP's parameter and input gradients and a double-precision
// reference of its passes at thin and wide shapes, of the squashed
// Gaussian head and of the tanh-to-box head, Adam against a hand-computed
// step, Polyak averaging, parameter save/load, the ensemble target
// reductions against hand values, the cutting of a pass into ranges for the
// compute threads, and the MLP passes, Adam and Polyak steps split over
// threads against the one-thread ones, bit for bit.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <vmfer/sdk/nn/nn.hpp>

#include "../support/buffer.hpp"

using namespace vmfer::sdk;
using namespace vmfer::sdk::nn;

namespace {

using vmfer::test::Buffer;

// L = sum_ij c_ij Y_ij: dL/dY = c.
double weighted_output(const Mlp &net, const std::vector<float> &c, int n) {
  double s = 0;
  for (int i = 0; i < net.out_dim() * n; ++i)
    s += double(c[i]) * net.output()[i];
  return s;
}

void fill_random(float *x, std::size_t count, Rng &rng, double scale = 1.0) {
  for (std::size_t i = 0; i < count; ++i) x[i] = float(scale * rng.normal());
}

// The same bits (not only equal values: -0 and 0 differ).
bool same_bits(const float *a, const float *b, std::size_t count) {
  return std::memcmp(a, b, sizeof(float) * count) == 0;
}

// Central difference with step h; float32 forward passes.
template <class F>
double central_difference(float &x, float h, F &&loss) {
  const float keep = x;
  x = keep + h;
  const double up = loss();
  x = keep - h;
  const double down = loss();
  x = keep;
  return (up - down) / (2.0 * h);
}

}  // namespace

TEST_CASE("Mlp forward computes relu(W x + b) layer by layer", "[nn]") {
  Rng rng(3);
  Mlp net({3, 4, 2}, 5, rng);
  const int n = 5;
  fill_random(net.input(), 3 * n, rng);
  net.forward(n);
  for (int i = 0; i < n; ++i) {
    const float *x = net.input() + 3 * i;
    float h[4];
    for (int r = 0; r < 4; ++r) {
      double z = net.bias(0)[r];
      for (int c = 0; c < 3; ++c) z += double(net.weight(0)[c * 4 + r]) * x[c];
      h[r] = float(std::max(z, 0.0));
    }
    for (int r = 0; r < 2; ++r) {
      double y = net.bias(1)[r];
      for (int c = 0; c < 4; ++c) y += double(net.weight(1)[c * 2 + r]) * h[c];
      CHECK(net.output()[i * 2 + r] == Approx(y).margin(1e-5));
    }
  }
}

TEST_CASE("Mlp forward equals the Eigen expression of the layers", "[nn]") {
  Rng rng(4);
  const int n = 9;
  Mlp net({6, 32, 16, 3}, n, rng);
  net.input_matrix(n) = Matrix::Random(6, n);
  net.forward(n);
  const Matrix x = net.input_matrix(n);
  const Matrix h1 = ((net.weight_matrix(0) * x).colwise() +
                     Eigen::VectorXf(net.bias_vector(0)))
                        .cwiseMax(0.0f);
  const Matrix h2 = ((net.weight_matrix(1) * h1).colwise() +
                     Eigen::VectorXf(net.bias_vector(1)))
                        .cwiseMax(0.0f);
  const Matrix y = (net.weight_matrix(2) * h2).colwise() +
                   Eigen::VectorXf(net.bias_vector(2));
  CHECK((net.output_matrix(n) - y).cwiseAbs().maxCoeff() < 1e-5f);
}

TEST_CASE("Mlp parameter and input gradients match finite differences",
          "[nn]") {
  Rng rng(11);
  const int in = 5, out = 3, n = 7;
  Mlp net({in, 16, 12, out}, n, rng);
  std::vector<float> x(std::size_t(in) * n), c(std::size_t(out) * n);
  fill_random(x.data(), x.size(), rng);
  fill_random(c.data(), c.size(), rng);
  auto loss = [&] {
    std::memcpy(net.input(), x.data(), sizeof(float) * x.size());
    net.forward(n);
    return weighted_output(net, c, n);
  };
  loss();
  std::vector<float> dx(std::size_t(in) * n);
  net.backward(n, c.data(), true, dx.data(), 0);
  const std::vector<float> grads(net.grads(), net.grads() + net.num_params());

  SECTION("every parameter") {
    int checked = 0;
    for (std::size_t p = 0; p < net.num_params(); ++p) {
      const double fd = central_difference(net.params()[p], 2e-3f, loss);
      INFO("parameter " << p);
      CHECK(grads[p] == Approx(fd).epsilon(2e-2).margin(2e-3));
      ++checked;
    }
    CHECK(checked == int(net.num_params()));
  }
  SECTION("every input") {
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double fd = central_difference(x[i], 2e-3f, loss);
      INFO("input " << i);
      CHECK(dx[i] == Approx(fd).epsilon(2e-2).margin(2e-3));
    }
  }
  SECTION("a trailing block of inputs only, without parameter gradients") {
    const int from = 3;
    std::vector<float> part(std::size_t(in - from) * n, 0.0f);
    loss();
    net.backward(n, c.data(), false, part.data(), from);
    for (int j = 0; j < n; ++j)
      for (int r = from; r < in; ++r)
        CHECK(part[j * (in - from) + (r - from)] ==
              Approx(dx[j * in + r]).margin(1e-6));
    // No parameter gradients were written.
    CHECK(std::memcmp(net.grads(), grads.data(),
                      sizeof(float) * grads.size()) == 0);
  }
}

// Y, dLoss/dparams and dLoss/dX of an MLP in double precision, layer by
// layer from the definitions (mlp.hpp's header), for dLoss/dY = dy.
struct Reference {
  std::vector<double> y, grads, dx;
};
Reference reference_passes(const Mlp &net, const float *x, const float *dy,
                           int n) {
  const std::vector<int> &s = net.sizes();
  const int L = net.num_layers();
  std::vector<std::vector<double>> a(L + 1);
  a[0].assign(x, x + std::size_t(s[0]) * n);
  for (int l = 0; l < L; ++l) {
    const float *w = net.weight(l), *b = net.bias(l);
    a[l + 1].assign(std::size_t(s[l + 1]) * n, 0.0);
    for (int j = 0; j < n; ++j)
      for (int r = 0; r < s[l + 1]; ++r) {
        double z = b[r];
        for (int c = 0; c < s[l]; ++c)
          z += double(w[r + std::size_t(c) * s[l + 1]]) * a[l][c + j * s[l]];
        a[l + 1][r + j * s[l + 1]] = l + 1 < L ? std::max(z, 0.0) : z;
      }
  }
  Reference ref;
  ref.y = a[L];
  ref.grads.assign(net.num_params(), 0.0);
  std::vector<double> g(dy, dy + std::size_t(s[L]) * n);
  for (int l = L - 1; l >= 0; --l) {
    const float *w = net.weight(l);
    const std::size_t wo = std::size_t(w - net.params());
    const std::size_t bo = std::size_t(net.bias(l) - net.params());
    const int rows = s[l + 1], cols = s[l];
    for (int j = 0; j < n; ++j)
      for (int r = 0; r < rows; ++r) {
        const double gr = g[r + j * rows];
        ref.grads[bo + r] += gr;
        for (int c = 0; c < cols; ++c)
          ref.grads[wo + r + std::size_t(c) * rows] += gr * a[l][c + j * cols];
      }
    std::vector<double> below(std::size_t(cols) * n, 0.0);
    for (int j = 0; j < n; ++j)
      for (int c = 0; c < cols; ++c) {
        double v = 0;
        for (int r = 0; r < rows; ++r)
          v += double(w[r + std::size_t(c) * rows]) * g[r + j * rows];
        // The ReLU of the layer below (the input has none).
        below[c + j * cols] = (l == 0 || a[l][c + j * cols] > 0) ? v : 0.0;
      }
    g.swap(below);
  }
  ref.dx = g;
  return ref;
}

// Whether got equals want to float rounding: every entry within tol of the
// largest magnitude in want.
bool close_to(const float *got, const std::vector<double> &want, double tol) {
  double scale = 0;
  for (double v : want) scale = std::max(scale, std::fabs(v));
  for (std::size_t i = 0; i < want.size(); ++i)
    if (!(std::fabs(got[i] - want[i]) <= tol * scale + 1e-7)) return false;
  return true;
}

TEST_CASE(
    "Mlp passes equal a double-precision reference at thin and wide "
    "shapes",
    "[nn]") {
  // Outputs of 1, 2, 3, 6, 7, 12 and 13 cross the thin kernels' limits
  // (kThinForward, kThinWeightGrad, kThinChain) of the output layer, of a
  // hidden layer and of the input gradient; 9 and 21 inputs leave tails
  // past a multiple of 8.
  const std::vector<std::vector<int>> shapes = {
      {14, 64, 64, 1}, {11, 40, 2},    {9, 33, 3},       {21, 64, 6},
      {4, 17, 7},      {7, 24, 12},    {6, 20, 13},      {3, 2, 16, 1},
      {8, 5, 9, 2},    {13, 1, 12, 3}, {23, 256, 256, 1}};
  Rng rng(29);
  for (const auto &sizes : shapes)
    for (int n : {1, 7, 37, 256}) {
      INFO("sizes " << sizes.front() << ".." << sizes.back() << " ("
                    << sizes.size() << " layers), n = " << n);
      Mlp net(sizes, 256, rng);
      const int in = net.in_dim(), out = net.out_dim();
      std::vector<float> x(std::size_t(in) * n), dy(std::size_t(out) * n);
      fill_random(x.data(), x.size(), rng);
      fill_random(dy.data(), dy.size(), rng);
      std::memcpy(net.input(), x.data(), sizeof(float) * x.size());
      net.forward(n);
      std::vector<float> dx(x.size());
      net.backward(n, dy.data(), true, dx.data(), 0);
      const Reference ref = reference_passes(net, x.data(), dy.data(), n);
      CHECK(close_to(net.output(), ref.y, 1e-5));
      CHECK(close_to(net.grads(), ref.grads, 1e-5));
      CHECK(close_to(dx.data(), ref.dx, 1e-5));
      // The trailing input rows alone, as a critic's action gradient.
      const int from = in / 2;
      std::vector<float> part(std::size_t(in - from) * n);
      net.backward(n, dy.data(), false, part.data(), from);
      std::vector<double> rows;
      for (int j = 0; j < n; ++j)
        for (int r = from; r < in; ++r)
          rows.push_back(ref.dx[std::size_t(j) * in + r]);
      CHECK(close_to(part.data(), rows, 1e-5));
    }
}

TEST_CASE("Mlp refuses batches outside 1..max_batch", "[nn]") {
  Rng rng(1);
  Mlp net({2, 3, 1}, 4, rng);
  CHECK_THROWS_AS(net.forward(0), InvalidArgument);
  CHECK_THROWS_WITH(net.forward(5), Catch::Contains("expected 1..4"));
  CHECK_THROWS_AS(Mlp({2, 0, 1}, 4, rng), InvalidArgument);
}

TEST_CASE("Adam takes PyTorch's step", "[nn]") {
  AdamConfig cfg;
  cfg.lr = 0.1f;
  Adam adam(2, cfg);
  float p[2] = {1.0f, -2.0f};
  const float g1[2] = {0.5f, -4.0f};
  adam.step(p, g1);
  // t = 1: m = 0.1 g, v = 0.001 g^2, mhat = g, vhat = g^2, step = lr sign(g)
  // (up to eps): p - 0.1 * g / (|g| + 1e-8)
  CHECK(p[0] == Approx(1.0 - 0.1 * 0.5 / (0.5 + 1e-8)).epsilon(1e-6));
  CHECK(p[1] == Approx(-2.0 + 0.1 * 4.0 / (4.0 + 1e-8)).epsilon(1e-6));
  const float g2[2] = {-1.0f, 2.0f};
  adam.step(p, g2);
  // t = 2, by hand for p[0]: m = 0.9*0.05 + 0.1*(-1) = -0.055,
  // v = 0.999*0.00025 + 0.001*1 = 0.00124975,
  // p -= 0.1/(1-0.81) * m / (sqrt(v)/sqrt(1-0.998001) + 1e-8)
  const double m0 = -0.055, v0 = 0.00124975;
  const double expect0 =
      0.9 - 0.1 / 0.19 * m0 / (std::sqrt(v0) / std::sqrt(1 - 0.998001) + 1e-8);
  CHECK(p[0] == Approx(expect0).epsilon(1e-5));
  const double m1 = 0.9 * -0.4 + 0.1 * 2.0, v1 = 0.999 * 0.016 + 0.001 * 4.0;
  const double expect1 =
      -1.9 - 0.1 / 0.19 * m1 / (std::sqrt(v1) / std::sqrt(1 - 0.998001) + 1e-8);
  CHECK(p[1] == Approx(expect1).epsilon(1e-5));
  CHECK(adam.steps() == 2);
}

TEST_CASE("Polyak update moves the target by tau", "[nn]") {
  Rng rng(5);
  Mlp a({2, 3, 1}, 1, rng), b({2, 3, 1}, 1, rng);
  std::vector<float> before(b.params(), b.params() + b.num_params());
  b.soft_update_from(a, 0.25f);
  for (std::size_t i = 0; i < b.num_params(); ++i)
    CHECK(b.params()[i] == Approx(0.75 * before[i] + 0.25 * a.params()[i]));
  Rng other(6);
  Mlp c({2, 4, 1}, 1, other);
  CHECK_THROWS_AS(c.soft_update_from(a, 0.5f), InvalidArgument);
}

TEST_CASE("Mlp and Adam state round-trips exactly", "[nn]") {
  Rng rng(9);
  Mlp net({3, 8, 2}, 4, rng);
  Adam adam(net.num_params(), {});
  std::vector<float> g(net.num_params(), 0.3f);
  adam.step(net.params(), g.data());
  Buffer buf;
  StateWriter w(&buf.out);
  net.save(w);
  adam.save(w);

  Rng rng2(10);
  Mlp copy({3, 8, 2}, 4, rng2);
  Adam adam2(copy.num_params(), {});
  StateReader r(&buf.in);
  copy.load(r);
  adam2.load(r);
  CHECK(std::memcmp(copy.params(), net.params(),
                    sizeof(float) * net.num_params()) == 0);
  CHECK(adam2.steps() == 1);
  CHECK(adam2.first_moment() == adam.first_moment());
  CHECK(adam2.second_moment() == adam.second_moment());

  buf.pos = 0;
  Mlp wrong({3, 9, 2}, 4, rng2);
  StateReader r2(&buf.in);
  CHECK_THROWS_AS(wrong.load(r2), IoError);
}

TEST_CASE("squashed Gaussian gradients match finite differences", "[nn]") {
  const int A = 3, n = 4;
  const std::vector<float> scale{1.0f, 2.0f, 0.5f}, center{0.0f, 1.0f, -0.5f};
  SquashedGaussian head(A, n, scale, center);
  Rng rng(21);
  std::vector<float> h(2 * A * n), c(A * n), d(n);
  fill_random(h.data(), h.size(), rng, 0.7);
  fill_random(c.data(), c.size(), rng);
  fill_random(d.data(), d.size(), rng);
  std::vector<float> action(A * n), logp(n);
  // L = sum c .* a + sum d .* log pi, the same noise in every evaluation.
  auto loss = [&] {
    Rng noise(77);
    head.sample(h.data(), n, noise, action.data(), logp.data());
    double s = 0;
    for (int i = 0; i < A * n; ++i) s += double(c[i]) * action[i];
    for (int i = 0; i < n; ++i) s += double(d[i]) * logp[i];
    return s;
  };
  loss();
  std::vector<float> dh(2 * A * n);
  head.backward(h.data(), n, c.data(), d.data(), dh.data());
  for (std::size_t i = 0; i < h.size(); ++i) {
    const double fd = central_difference(h[i], 1e-3f, loss);
    INFO("head entry " << i);
    CHECK(dh[i] == Approx(fd).epsilon(1e-2).margin(2e-3));
  }
  SECTION("log pi is the density of the squashed sample") {
    // A = 1, m = 0.3, log sigma = -0.5: compare with the change of variables
    // log N(u; m, sigma) - log(1 - tanh(u)^2) computed directly.
    SquashedGaussian one(1, 1, {1.0f}, {0.0f});
    const float head1[2] = {0.3f, -0.5f};
    Rng noise(5), same(5);
    float a = 0, lp = 0;
    one.sample(head1, 1, noise, &a, &lp);
    const double e = same.normal(), sigma = std::exp(-0.5);
    const double u = 0.3 + sigma * e;
    const double expect = -0.5 * e * e - std::log(sigma) -
                          0.5 * std::log(2 * M_PI) -
                          std::log(1 - std::tanh(u) * std::tanh(u));
    CHECK(a == Approx(std::tanh(u)).epsilon(1e-6));
    CHECK(lp == Approx(expect).epsilon(1e-5));
  }
}

TEST_CASE("parse_hidden reads layer sizes and rejects garbage", "[nn]") {
  CHECK(parse_hidden("256,256") == std::vector<int>{256, 256});
  CHECK(parse_hidden("64") == std::vector<int>{64});
  CHECK_THROWS_AS(parse_hidden(""), InvalidArgument);
  CHECK_THROWS_AS(parse_hidden("256,,256"), InvalidArgument);
  CHECK_THROWS_AS(parse_hidden("256,x"), InvalidArgument);
  CHECK_THROWS_AS(parse_hidden("0"), InvalidArgument);
}

TEST_CASE("random_subset draws distinct indices", "[nn]") {
  Rng rng(2);
  std::vector<uint32_t> scratch(10), out(10);
  for (int trial = 0; trial < 100; ++trial) {
    random_subset(rng, 10, 2, scratch, out.data());
    CHECK(out[0] != out[1]);
    CHECK(out[0] < 10);
    CHECK(out[1] < 10);
  }
  random_subset(rng, 4, 4, scratch, out.data());
  CHECK(out[0] == 0);
  CHECK(out[3] == 3);
}

TEST_CASE("tanh box head: actions in the box, finite-difference gradients",
          "[nn]") {
  const int A = 3, n = 5;
  const float low[A] = {-2.0f, 0.0f, -1.0f}, high[A] = {2.0f, 1.0f, 3.0f};
  TanhBox head = TanhBox::for_box(low, high, A, n);
  CHECK(head.scale() == std::vector<float>{2.0f, 0.5f, 2.0f});
  CHECK(head.center() == std::vector<float>{0.0f, 0.5f, 1.0f});
  Rng rng(31);
  std::vector<float> z(A * n), c(A * n), a(A * n), b(A * n);
  fill_random(z.data(), z.size(), rng, 1.5);
  fill_random(c.data(), c.size(), rng);
  head.forward(z.data(), n, a.data());
  head.apply(z.data(), n, b.data());
  CHECK(a == b);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < A; ++j) {
      const std::size_t at = std::size_t(i) * A + j;
      CHECK(a[at] == Approx(head.center()[j] +
                            head.scale()[j] * std::tanh(double(z[at])))
                         .margin(1e-6));
      CHECK(a[at] > low[j]);
      CHECK(a[at] < high[j]);
      CHECK(head.last_tanh()[at] == std::tanh(z[at]));
    }
  // L = sum c .* a: dL/dz against central differences, entry by entry.
  std::vector<float> dz(A * n);
  head.backward(c.data(), n, dz.data());
  std::vector<float> scratch(A * n);
  auto loss = [&] {
    head.apply(z.data(), n, scratch.data());
    double s = 0;
    for (int i = 0; i < A * n; ++i) s += double(c[i]) * scratch[i];
    return s;
  };
  for (std::size_t i = 0; i < z.size(); ++i) {
    const double fd = central_difference(z[i], 1e-3f, loss);
    INFO("entry " << i);
    CHECK(dz[i] == Approx(fd).epsilon(1e-2).margin(1e-3));
  }
  // The closed form, bit for bit, and in place.
  const float t = std::tanh(z[4]);
  CHECK(dz[4] == c[4] * head.scale()[1] * (1.0f - t * t));
  head.backward(c.data(), n, c.data());
  CHECK(c == dz);
  SECTION("bad boxes and batches are refused") {
    const float bad_high[A] = {2.0f, 0.0f, 3.0f};
    CHECK_THROWS_WITH(TanhBox::for_box(low, bad_high, A, n),
                      Catch::Contains("dimension 1"));
    const float inf_high[A] = {INFINITY, 1.0f, 3.0f};
    CHECK_THROWS_AS(TanhBox::for_box(low, inf_high, A, n), InvalidArgument);
    CHECK_THROWS_AS(TanhBox(2, n, {1.0f, 0.0f}, {0.0f, 0.0f}), InvalidArgument);
    CHECK_THROWS_WITH(head.forward(z.data(), n + 1, a.data()),
                      Catch::Contains("expected 1..5"));
  }
}

TEST_CASE("ensemble targets: min, mean and mean - beta std by hand", "[nn]") {
  // K = 3 critics (rows), n = 3 samples (columns).
  const int K = 3, n = 3;
  const float q[K * n] = {1.0f, -1.0f, 0.5f,    // critic 0
                          2.0f, -1.0f, 4.0f,    // critic 1
                          6.0f, -1.0f, -2.0f};  // critic 2
  float out[n], sd[n];
  ensemble_target(EnsembleTarget::kMin, 0.0f, q, K, n, out);
  CHECK(out[0] == 1.0f);
  CHECK(out[1] == -1.0f);
  CHECK(out[2] == -2.0f);
  ensemble_target(EnsembleTarget::kMean, 0.0f, q, K, n, out, sd);
  CHECK(out[0] == 3.0f);
  CHECK(out[1] == -1.0f);
  CHECK(out[2] == Approx(2.5 / 3.0));
  // Population std (divisor K): sample 0 deviates by -2, -1, 3 from its mean
  // 3, so s = sqrt(14/3); sample 1 is constant; sample 2: mean 5/6,
  // deviations -1/3, 19/6, -17/6, s = sqrt((4 + 361 + 289) / 108).
  CHECK(sd[0] == Approx(std::sqrt(14.0 / 3.0)).epsilon(1e-6));
  CHECK(sd[1] == 0.0f);
  CHECK(sd[2] == Approx(std::sqrt(654.0 / 108.0)).epsilon(1e-6));
  ensemble_target(EnsembleTarget::kMeanMinusStd, 0.5f, q, K, n, out);
  CHECK(out[0] == Approx(3.0 - 0.5 * std::sqrt(14.0 / 3.0)).epsilon(1e-6));
  CHECK(out[1] == -1.0f);
  CHECK(out[2] ==
        Approx(2.5 / 3.0 - 0.5 * std::sqrt(654.0 / 108.0)).epsilon(1e-6));
  // beta = 0 is the mean.
  float mean[n];
  ensemble_target(EnsembleTarget::kMean, 0.0f, q, K, n, mean);
  ensemble_target(EnsembleTarget::kMeanMinusStd, 0.0f, q, K, n, out);
  for (int i = 0; i < n; ++i) CHECK(out[i] == mean[i]);
  SECTION("for K = 2, mean - 1 std is the min") {
    const float two[2 * 4] = {0.25f, -3.0f, 7.5f,  1.0f,  //
                              1.75f, 2.0f,  -0.5f, 1.0f};
    float lcb[4], low[4];
    ensemble_target(EnsembleTarget::kMeanMinusStd, 1.0f, two, 2, 4, lcb);
    ensemble_target(EnsembleTarget::kMin, 1.0f, two, 2, 4, low);
    for (int i = 0; i < 4; ++i) CHECK(lcb[i] == Approx(low[i]).margin(1e-6));
  }
  SECTION("names") {
    for (auto kind : {EnsembleTarget::kMin, EnsembleTarget::kMean,
                      EnsembleTarget::kMeanMinusStd})
      CHECK(parse_ensemble_target(ensemble_target_name(kind)) == kind);
    CHECK(std::string(ensemble_target_name(EnsembleTarget::kMeanMinusStd)) ==
          "mean-std");
    CHECK_THROWS_WITH(parse_ensemble_target("median"),
                      Catch::Contains("none of min, mean, mean-std"));
    CHECK_THROWS_AS(ensemble_target(EnsembleTarget::kMin, 0.0f, q, 0, n, out),
                    InvalidArgument);
  }
}

TEST_CASE("target_values are the targets' outputs, their min target_min",
          "[nn]") {
  Rng rng(41);
  const int obs = 3, act = 2, K = 4, n = 6;
  CriticEnsemble critics(obs, act, {16, 16}, K, n, {}, rng);
  std::vector<float> s(obs * n), a(act * n), values(K * n), low(n), ref(n);
  fill_random(s.data(), s.size(), rng);
  fill_random(a.data(), a.size(), rng);
  critics.target_values(s.data(), a.data(), n, values.data());
  const uint32_t all[K] = {0, 1, 2, 3};
  critics.target_min(s.data(), a.data(), n, all, K, ref.data());
  ensemble_target(EnsembleTarget::kMin, 0.0f, values.data(), K, n, low.data());
  CHECK(low == ref);
  for (int k = 0; k < K; ++k) {
    const uint32_t one[1] = {uint32_t(k)};
    critics.target_min(s.data(), a.data(), n, one, 1, ref.data());
    CHECK(std::memcmp(values.data() + k * n, ref.data(), sizeof(float) * n) ==
          0);
  }
}

TEST_CASE("split cuts a range into aligned pieces, one per thread", "[nn]") {
  Workers two(2);
  CHECK(split_parts(nullptr, 1000, 32) == 1);
  CHECK(split_parts(&two, 63, 32) == 1);  // below 2 x 32: not split
  CHECK(split_parts(&two, 64, 32) == 2);
  CHECK(split_parts(&two, 1000, 32) == 2);  // never more than the threads
  for (std::size_t count : {33, 64, 100, 256, 1000})
    for (int parts : {1, 2})
      for (std::size_t align : {12, 16}) {
        INFO(count << " items in " << parts << ", aligned to " << align);
        std::size_t next = 0;
        for (int p = 0; p < parts; ++p) {
          const Range r = split_range(count, parts, p, align);
          CHECK(r.begin == next);
          CHECK(r.end > r.begin);
          if (p > 0) CHECK(r.begin % align == 0);
          next = r.end;
        }
        CHECK(next == count);
      }
  CHECK(split_range(256, 2, 0, 12).end == 132);  // the nearest multiple
  // Each range once, on both threads.
  std::mutex mutex;
  std::set<std::thread::id> ids;
  std::vector<int> seen(256, 0);
  split(&two, seen.size(), 32, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) ++seen[i];
    std::lock_guard<std::mutex> lock(mutex);
    ids.insert(std::this_thread::get_id());
  });
  CHECK(ids.size() == 2);
  CHECK(std::all_of(seen.begin(), seen.end(), [](int c) { return c == 1; }));
}

TEST_CASE("Workers::run refuses to be called from one of its tasks", "[nn]") {
  Workers two(2);
  CHECK_THROWS_AS(two.run(2, [&](int) { two.run(2, [](int) {}); }),
                  std::logic_error);
  int calls = 0;  // and still works afterwards
  two.run(2, [&](int i) {
    if (i == 0) ++calls;
  });
  CHECK(calls == 1);
}

TEST_CASE("Mlp passes split over two threads equal one thread bit for bit",
          "[nn]") {
  struct Shape {
    std::vector<int> sizes;
    int input_from;  // the first input row of dX (a critic's action rows)
  };
  // TD3's actor and critic at Hopper sizes, SAC's actor (2A outputs), a
  // HalfCheetah critic, and odd sizes whose rows split unevenly.
  const Shape shapes[] = {{{11, 256, 256, 3}, 0},
                          {{14, 256, 256, 1}, 11},
                          {{11, 256, 256, 6}, 0},
                          {{23, 256, 256, 1}, 17},
                          {{6, 64, 64, 6}, 2},
                          {{5, 33, 17, 7}, 1},
                          {{9, 40}, 3}};
  const int max_batch = 257;
  // As the algorithms compute: one BLAS thread per compute thread, and
  // denormals flushed on the caller as on the worker threads.
  set_blas_threads(1);
  const FlushDenormals no_denormals;
  Workers two(2);
  for (const Shape &shape : shapes)
    for (int n : {257, 256, 255, 101, 100, 77, 64, 63, 37, 1}) {
      INFO("sizes " << shape.sizes.front() << ".." << shape.sizes.back() << " ("
                    << shape.sizes.size() << " layers), n = " << n);
      Rng init(17), rng(18);
      Mlp one(shape.sizes, max_batch, init);
      Mlp spread(one);
      const int in = one.in_dim(), out = one.out_dim();
      fill_random(one.input(), std::size_t(in) * n, rng);
      std::memcpy(spread.input(), one.input(), sizeof(float) * in * n);
      std::vector<float> dy(std::size_t(out) * n);
      fill_random(dy.data(), dy.size(), rng);

      const uint64_t runs = two.runs();
      one.forward(n);
      spread.forward(n, &two);
      REQUIRE(same_bits(one.output(), spread.output(), std::size_t(out) * n));
      // TD3's actor: its 256 x 256 layer is split from 64 columns on, in
      // the forward pass, the chain and the weight gradient.
      const bool hopper_actor =
          shape.sizes == std::vector<int>{11, 256, 256, 3};
      if (hopper_actor) CHECK(two.runs() - runs == (n >= 64 ? 1 : 0));

      // Parameter and input gradients together.
      const std::size_t dx_size = std::size_t(in - shape.input_from) * n;
      std::vector<float> dx1(dx_size, -1.0f), dx2(dx_size, -2.0f);
      one.backward(n, dy.data(), true, dx1.data(), shape.input_from);
      spread.backward(n, dy.data(), true, dx2.data(), shape.input_from, &two);
      CHECK(same_bits(one.grads(), spread.grads(), one.num_params()));
      CHECK(same_bits(dx1.data(), dx2.data(), dx_size));

      // Parameter gradients only (an actor), after another forward.
      fill_random(one.input(), std::size_t(in) * n, rng);
      std::memcpy(spread.input(), one.input(), sizeof(float) * in * n);
      one.forward(n);
      spread.forward(n, &two);
      REQUIRE(same_bits(one.output(), spread.output(), std::size_t(out) * n));
      const uint64_t before_backward = two.runs();
      one.backward(n, dy.data(), true);
      spread.backward(n, dy.data(), true, nullptr, 0, &two);
      CHECK(same_bits(one.grads(), spread.grads(), one.num_params()));
      if (hopper_actor)
        CHECK(two.runs() - before_backward == (n >= 64 ? 2 : 0));

      // The input gradient only (a critic in an actor step).
      one.backward(n, dy.data(), false, dx1.data(), shape.input_from);
      spread.backward(n, dy.data(), false, dx2.data(), shape.input_from, &two);
      CHECK(same_bits(dx1.data(), dx2.data(), dx_size));

      // Adam and Polyak on the gradients, split in ranges (TD3's actor has
      // about 70k parameters: two ranges).
      Adam adam1(one.num_params(), {}), adam2(one.num_params(), {});
      Mlp target1(one), target2(one);
      const uint64_t before_steps = two.runs();
      for (int t = 0; t < 2; ++t) {
        adam1.step(one.params(), one.grads());
        adam2.step(spread.params(), spread.grads(), &two);
        target1.soft_update_from(one, 0.005f);
        target2.soft_update_from(spread, 0.005f, &two);
      }
      if (hopper_actor) CHECK(two.runs() - before_steps == 4);
      CHECK(same_bits(one.params(), spread.params(), one.num_params()));
      CHECK(same_bits(target1.params(), target2.params(), one.num_params()));
      CHECK(adam1.second_moment() == adam2.second_moment());
    }
}
