// vmfer/sdk/nn/mlp.hpp -- a multi-layer perceptron with ReLU hidden layers,
// batched forward and backward in float32.
//
// Shapes (column-major, one column per sample, n <= max_batch):
//
//   A_0 = X                       in x n        (the input buffer, input())
//   Z_l = W_l A_{l-1} + b_l       d_l x n       W_l: d_l x d_{l-1}, b_l: d_l
//   A_l = relu(Z_l)               hidden layers l = 1 .. L-1
//   Y   = A_L = Z_L               out x n       (linear output layer)
//
// so each layer is one matrix product (one sgemm_). Backward, given
// G_L = dLoss/dY (out x n):
//
//   dW_l = G_l A_{l-1}^T          d_l x d_{l-1}
//   db_l = G_l 1                  d_l          (row sums)
//   G_{l-1} = (W_l^T G_l) .* [A_{l-1} > 0]     (ReLU mask; A > 0 iff Z > 0)
//   dX = W_1^T G_1                only the input rows asked for
//
// Every buffer is sized once at construction from max_batch; forward and
// backward allocate nothing. The bias add and the ReLU are one pass over
// Z_l; the ReLU mask and the bias row sums are one pass over G_{l-1}. A
// backward pass computes only what is asked for: no parameter gradients in
// an actor step through a critic, no input gradient at the first layer
// unless wanted (and then only for a trailing block of input rows, e.g. the
// action rows of a critic's [obs; action] input).
//
// Parameters live in one contiguous array (layer by layer: W_l column-major,
// then b_l), gradients in a second array of the same layout, so Adam, Polyak
// averaging and save/load are single loops over plain data.
//
// Thin products. A product with a dimension of a few (the output layer of a
// critic, d_L = 1, or of an actor, d_L = A or 2A; a first layer of a few
// inputs; an action gradient of A rows) runs in OpenBLAS's blocked kernels
// at a tenth to a half of their rate. Up to the widths kThinForward,
// kThinWeightGrad and kThinChain it runs instead in the SDK's own loops
// (kernels.hpp): the forward product and the input gradient as dot
// products, the weight gradient summed over the samples in order, the step
// into the layer below fused with its ReLU mask and bias sums. Their sums
// are in a fixed order, so the bits depend on neither the machine nor the
// thread count; they differ in the last bits from sgemm_'s (except the step
// through one output, a single product per element).
//
// Split over threads. forward(n, workers) and backward(..., workers) cut a
// pass over the threads of workers (workers.hpp) without changing one
// floating-point operation or its order; nullptr, one thread or a batch of
// fewer than 2 kMinSplitColumns columns runs the plain one-thread pass. A
// product C = op(A) op(B) is only ever cut along the columns of C, never
// along its summation dimension k:
//
//   Z_l = W_l A_{l-1}, G_{l-1} = W_l^T G_l and dX = W_1^T G_1:
//     by the columns of the batch (samples); the bias, ReLU and mask passes
//     are per column too, so consecutive split layers run in one
//     Workers::run, each thread on its own columns through all of them;
//   dW_l = G_l A_{l-1}^T (once the chain has given every G_l):
//     by the columns of dW_l (the layer's inputs), k being the samples;
//   db_l = G_l 1:
//     whole, each on one thread, summed over the samples in order as the
//     one-thread pass sums it.
//
// Each element of C then comes from a BLAS call with the same k and the
// same operands in the same place of its micro-tile, so from the same
// sequence of operations. That rests on how OpenBLAS computes, not on its
// interface (measured with OpenBLAS 0.3.21, Debian 12): its blocked kernels
// sum an element over k the same way whatever n when the columns are cut at
// multiples of their column blocking (3 x SGEMM_UNROLL_N = 12 on the
// Haswell, Zen and SkylakeX kernels), while cuts at other columns, or along
// the rows of C on the Haswell and Zen kernels, change the bits; and its
// small-matrix kernels (m n k <= 10^6 on SkylakeX) sum otherwise than the
// blocked ones, so every part must stay above that size. Hence the cuts at
// multiples of kSplitAlign = 12 columns, and a product is only cut when
// every part has at least kMinSplitWork = 2^20 multiply-adds; the smaller
// products (here the input and output layers, which cost little) run
// whole, on the calling thread or, in the weight-gradient pass, on one
// thread each. The test "Mlp passes split over two threads equal one thread
// bit for bit" (tests/nn/nn_test.cpp) checks this on the machine it runs on.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "../error.hpp"
#include "../rng.hpp"
#include "../state.hpp"
#include "blas.hpp"
#include "kernels.hpp"
#include "workers.hpp"

namespace vmfer::sdk::nn {

class Mlp {
 public:
  /// Splitting over threads (see the header): products are cut along
  /// their columns at multiples of kSplitAlign (for the same bits), into
  /// parts of at least kMinSplitColumns columns (from 64 columns on with two
  /// threads; fewer cost about what they save in waking the other thread)
  /// and kMinSplitWork multiply-adds each (for the same bits: OpenBLAS's
  /// blocked kernels, not its small-matrix ones).
  static constexpr int kSplitAlign = 12;
  static constexpr int kMinSplitColumns = 32;
  static constexpr double kMinSplitWork = 1 << 20;

  /// Thin products (see the header): a layer of at most kThinForward
  /// outputs runs its forward product (and an input gradient of at most
  /// that many rows its product) as dot products, one of at most
  /// kThinWeightGrad outputs or inputs its weight gradient, and one of at
  /// most kThinChain outputs its backward step into the layer below, in
  /// kernels.hpp instead of sgemm_: up to these widths the kernels took
  /// less time than sgemm_ at 256 hidden units and a batch of 256
  /// (bench/learner/thin_bench, docs/performance.md).
  static constexpr int kThinForward = 7;
  static constexpr int kThinWeightGrad = 15;
  static constexpr int kThinChain = 2;

  Mlp() = default;

  /// sizes = {in, hidden..., out}, every entry >= 1, at least two entries.
  /// Initialised as PyTorch's nn.Linear: W, b ~ U(-1/sqrt(fan_in),
  /// 1/sqrt(fan_in)), drawn from rng in layer order (W then b).
  Mlp(std::vector<int> sizes, int max_batch, Rng &rng)
      : sizes_(std::move(sizes)), max_batch_(max_batch) {
    require(sizes_.size() >= 2, "Mlp: needs an input and an output size");
    for (int s : sizes_) require(s >= 1, "Mlp: every layer size must be >= 1");
    require(max_batch_ >= 1, "Mlp: max_batch must be >= 1");
    const int layers = num_layers();
    w_offset_.resize(layers);
    b_offset_.resize(layers);
    std::size_t total = 0;
    for (int l = 0; l < layers; ++l) {
      w_offset_[l] = total;
      total += std::size_t(sizes_[l + 1]) * sizes_[l];
      b_offset_[l] = total;
      total += sizes_[l + 1];
    }
    params_.assign(total, 0.0f);
    grads_.assign(total, 0.0f);
    for (int l = 0; l < layers; ++l) {
      const double bound = 1.0 / std::sqrt(double(sizes_[l]));
      float *w = params_.data() + w_offset_[l];
      const std::size_t nw = std::size_t(sizes_[l + 1]) * sizes_[l];
      for (std::size_t i = 0; i < nw; ++i)
        w[i] = float(rng.uniform(-bound, bound));
      float *b = params_.data() + b_offset_[l];
      for (int i = 0; i < sizes_[l + 1]; ++i)
        b[i] = float(rng.uniform(-bound, bound));
    }
    act_.resize(layers + 1);
    for (int l = 0; l <= layers; ++l)
      act_[l].assign(std::size_t(sizes_[l]) * max_batch_, 0.0f);
    // G_l of the hidden layers l = 1 .. L-1 (G_L is the caller's dy).
    grad_.resize(layers);
    for (int l = 1; l < layers; ++l)
      grad_[l].assign(std::size_t(sizes_[l]) * max_batch_, 0.0f);
    // W_l^T of the thin layers of more than one output (one output's W_l
    // is its own transpose), and their transposed weight gradients.
    wt_.resize(layers);
    dwt_.resize(layers);
    for (int l = 0; l < layers; ++l) {
      const std::size_t count = std::size_t(sizes_[l + 1]) * sizes_[l];
      if (needs_transpose(l)) wt_[l].assign(count, 0.0f);
      if (sizes_[l + 1] > 1 && sizes_[l + 1] <= kThinWeightGrad)
        dwt_[l].assign(count, 0.0f);
    }
  }

  int num_layers() const { return int(sizes_.size()) - 1; }
  int in_dim() const { return sizes_.front(); }
  int out_dim() const { return sizes_.back(); }
  int max_batch() const { return max_batch_; }
  const std::vector<int> &sizes() const { return sizes_; }

  std::size_t num_params() const { return params_.size(); }
  float *params() { return params_.data(); }
  const float *params() const { return params_.data(); }
  /// dLoss/dparams of the last backward(.., param_grads = true).
  float *grads() { return grads_.data(); }
  const float *grads() const { return grads_.data(); }
  /// W_l (d_l x d_{l-1}, column-major) and b_l of layer l = 0 .. L-1.
  float *weight(int l) { return params_.data() + w_offset_[l]; }
  const float *weight(int l) const { return params_.data() + w_offset_[l]; }
  float *bias(int l) { return params_.data() + b_offset_[l]; }
  const float *bias(int l) const { return params_.data() + b_offset_[l]; }

  /// Eigen views (no copy): W_l (d_l x d_{l-1}), b_l (d_l x 1), the first n
  /// columns of the input X and of the output Y.
  MatrixMap weight_matrix(int l) {
    return MatrixMap(weight(l), sizes_[l + 1], sizes_[l]);
  }
  ConstMatrixMap weight_matrix(int l) const {
    return ConstMatrixMap(weight(l), sizes_[l + 1], sizes_[l]);
  }
  MatrixMap bias_vector(int l) { return MatrixMap(bias(l), sizes_[l + 1], 1); }
  ConstMatrixMap bias_vector(int l) const {
    return ConstMatrixMap(bias(l), sizes_[l + 1], 1);
  }
  MatrixMap input_matrix(int n) { return MatrixMap(input(), in_dim(), n); }
  ConstMatrixMap output_matrix(int n) const {
    return ConstMatrixMap(output(), out_dim(), n);
  }

  /// The input X: in_dim x max_batch, column-major; the caller fills the
  /// first n columns before forward(n).
  float *input() { return act_.front().data(); }
  const float *input() const { return act_.front().data(); }
  /// The output Y of the last forward: out_dim x n, column-major.
  const float *output() const { return act_.back().data(); }

  /// Y = f(X) for the first n columns of input(). Keeps every A_l for a
  /// following backward. With workers (nullptr: on the calling thread only)
  /// the large layers are split over its threads by columns (see the
  /// header); never from inside a task of the same workers.
  void forward(int n, Workers *workers = nullptr) {
    check_n(n);
    refresh_transposes();
    const int parts = split_parts(workers, std::size_t(n), kMinSplitColumns);
    const int least = smallest_part(n, parts);
    column_pass(
        workers, parts, n, num_layers(),
        [&](int l) { return large(sizes_[l + 1], sizes_[l], least); },
        [&](int l, int c0, int c1) { forward_layer(l, c0, c1); });
  }

  /// Backpropagates dy = dLoss/dY (out_dim x n, column-major, leading
  /// dimension out_dim) through the last forward(n).
  ///  - param_grads: writes dLoss/dparams to grads() (overwrites, no
  ///    accumulation);
  ///  - input_grad (may be nullptr): writes dLoss/dX for the input rows
  ///    [input_from, in_dim) as an (in_dim - input_from) x n matrix with that
  ///    leading dimension;
  ///  - workers (nullptr: on the calling thread only): the large products
  ///    split over its threads, the chain by columns and then the weight
  ///    gradients by their columns (see the header); never from inside a
  ///    task of the same workers.
  void backward(int n, const float *dy, bool param_grads,
                float *input_grad = nullptr, int input_from = 0,
                Workers *workers = nullptr) {
    check_n(n);
    if (input_from < 0 || input_from >= in_dim())
      throw InvalidArgument("Mlp::backward: input_from out of range");
    refresh_transposes();
    const int parts = split_parts(workers, std::size_t(n), kMinSplitColumns);
    if (parts == 1) {
      backward_serial(n, dy, param_grads, input_grad, input_from);
      return;
    }
    if (!param_grads && input_grad == nullptr) return;  // nothing asked for
    // The chain by columns: step i = 0 .. L-2 gives G_l, l = L-1-i, from
    // G_{l+1}; a last step gives dX when it is asked for.
    const int layers = num_layers();
    const int least = smallest_part(n, parts);
    const int steps = layers - 1 + (input_grad != nullptr ? 1 : 0);
    column_pass(
        workers, parts, n, steps,
        [&](int i) {
          const int l = layers - 1 - i;
          return l > 0 ? large(sizes_[l], sizes_[l + 1], least)
                       : large(in_dim() - input_from, sizes_[1], least);
        },
        [&](int i, int c0, int c1) {
          const int l = layers - 1 - i;
          if (l > 0)
            chain_grad(l, c0, c1, layer_grad(l, dy), nullptr);
          else
            input_grad_columns(c0, c1, layer_grad(0, dy), input_grad,
                               input_from);
        });
    if (param_grads) param_grads_split(n, dy, workers, parts);
  }

  /// Copies the parameters of other (same sizes).
  void copy_params_from(const Mlp &other) {
    if (other.sizes_ != sizes_)
      throw InvalidArgument("Mlp::copy_params_from: shape mismatch");
    params_ = other.params_;
  }

  /// Polyak averaging, theta' <- (1 - tau) theta' + tau theta, of this
  /// (the target) towards source; with workers (nullptr: on the calling
  /// thread only) the parameters are split in ranges over its threads.
  void soft_update_from(const Mlp &source, float tau,
                        Workers *workers = nullptr) {
    if (source.sizes_ != sizes_)
      throw InvalidArgument("Mlp::soft_update_from: shape mismatch");
    float *t = params_.data();
    const float *s = source.params_.data();
    split(workers, params_.size(), kMinSplitParams,
          [&](std::size_t begin, std::size_t end) {
            kernels::polyak(t + begin, s + begin, end - begin, tau);
          });
  }

  void save(StateWriter &w) const {
    w.vector(sizes_);
    w.vector(params_);
  }
  /// Refuses a state of another shape.
  void load(StateReader &r) {
    std::vector<int> sizes;
    r.vector(sizes);
    if (sizes != sizes_)
      throw IoError("network state has other layer sizes than this network");
    r.vector(params_, std::int64_t(params_.size()));
  }

 private:
  // Parameters per thread below which a Polyak update is not split.
  static constexpr std::size_t kMinSplitParams = 16384;

  // Whether layer l is thin in its forward product or its backward step
  // and has more than one output, so that those read W_l^T from wt_.
  bool needs_transpose(int l) const {
    const int rows = sizes_[l + 1];
    return rows > 1 && rows <= std::max(kThinForward, kThinChain);
  }

  // wt_[l] = W_l^T (d_{l-1} x d_l) of the layers that read it, from the
  // current parameters; before any pass, so that threads only read it.
  void refresh_transposes() {
    for (int l = 0; l < num_layers(); ++l) {
      if (wt_[l].empty()) continue;
      const int rows = sizes_[l + 1], cols = sizes_[l];
      const float *w = weight(l);
      float *t = wt_[l].data();
      for (int c = 0; c < cols; ++c)
        for (int r = 0; r < rows; ++r)
          t[c + std::size_t(r) * cols] = w[r + std::size_t(c) * rows];
    }
  }

  // W_l^T with leading dimension d_{l-1}, for a layer needs_transpose() or
  // of one output.
  const float *transposed_weight(int l) const {
    return sizes_[l + 1] == 1 ? weight(l) : wt_[l].data();
  }

  // Runs step(i, c0, c1) for i = 0 .. count-1 in order, each over the
  // columns [0, n): a step that can_split(i) allows runs on the workers,
  // thread p on the columns of part p, in one Workers::run with the
  // splittable steps that directly follow it; the others run whole on the
  // calling thread. A step must only touch its columns.
  template <class CanSplit, class Step>
  static void column_pass(Workers *workers, int parts, int n, int count,
                          CanSplit &&can_split, Step &&step) {
    for (int i = 0; i < count;) {
      int end = i;
      while (parts > 1 && end < count && can_split(end)) ++end;
      if (end == i) {
        step(i, 0, n);
        ++i;
        continue;
      }
      workers->run(parts, [&](int p) {
        const Range c = split_range(std::size_t(n), parts, p, kSplitAlign);
        for (int j = i; j < end; ++j) step(j, int(c.begin), int(c.end));
      });
      i = end;
    }
  }

  // The narrowest of the parts that cut count columns in parts.
  static int smallest_part(int count, int parts) {
    std::size_t least = std::size_t(count);
    for (int p = 0; p < parts; ++p) {
      const Range r = split_range(std::size_t(count), parts, p, kSplitAlign);
      least = std::min(least, r.end - r.begin);
    }
    return int(least);
  }

  // Whether an m x k by k x cols product is large enough to be a part.
  static bool large(int m, int k, int cols) {
    return double(m) * k * cols >= kMinSplitWork;
  }

  // Z_l = W_l A_{l-1} + b_l and A_l = relu(Z_l) (Y = Z_L for the output
  // layer), for the columns [c0, c1) of the batch only.
  void forward_layer(int l, int c0, int c1) {
    const int rows = sizes_[l + 1], cols = sizes_[l];
    const int width = c1 - c0;
    const float *a = act_[l].data() + std::size_t(c0) * cols;
    float *z = act_[l + 1].data() + std::size_t(c0) * rows;
    const bool hidden = l + 1 < num_layers();
    if (rows <= kThinForward) {
      // Z_l = (W_l^T)^T A_{l-1} + b_l as dot products.
      kernels::dots(rows, width, cols, transposed_weight(l), cols, a, cols,
                    bias(l), z, rows);
      if (hidden) kernels::relu(z, std::size_t(rows) * width);
      return;
    }
    gemm(false, false, rows, width, cols, 1.0f, weight(l), rows, a, cols, 0.0f,
         z, rows);
    // Fused pass: A_l = max(Z_l + b_l, 0), or Y = Z_L + b_L.
    if (hidden)
      kernels::bias_relu(z, bias(l), rows, width);
    else
      kernels::bias_add(z, bias(l), rows, width);
  }

  // The one-thread backward pass: layer after layer from the output, each
  // hidden layer's ReLU mask fused with the bias sum of the layer below.
  void backward_serial(int n, const float *dy, bool param_grads,
                       float *input_grad, int input_from) {
    for (int l = num_layers() - 1; l >= 0; --l) {
      const float *g = layer_grad(l, dy);  // G of layer l's output
      if (param_grads) {
        weight_grad(l, 0, sizes_[l], n, g);
        // The output layer's bias sum (hidden layers fuse it below).
        if (l == num_layers() - 1) bias_grad(l, n, g);
      }
      if (l > 0) {
        if (!param_grads && input_grad == nullptr) break;
        float *db = param_grads ? grads_.data() + b_offset_[l - 1] : nullptr;
        chain_grad(l, 0, n, g, db);
      } else if (input_grad != nullptr) {
        input_grad_columns(0, n, g, input_grad, input_from);
      }
    }
  }

  // The parameter gradients of a split backward, from every G_l: dW_l cut
  // along its columns when that is large enough, thread p computing part p;
  // the pieces computed whole (the other dW_l and every db_l) dealt to the
  // threads in turn. One Workers::run, or none when no dW_l is cut.
  void param_grads_split(int n, const float *dy, Workers *workers, int parts) {
    const int layers = num_layers();
    auto cut = [&](int l) {
      const int cols = sizes_[l];
      return cols / parts >= kMinSplitColumns &&
             large(sizes_[l + 1], n, smallest_part(cols, parts));
    };
    bool any = false;
    for (int l = 0; l < layers; ++l) any = any || cut(l);
    if (!any) {
      for (int l = 0; l < layers; ++l) {
        weight_grad(l, 0, sizes_[l], n, layer_grad(l, dy));
        bias_grad(l, n, layer_grad(l, dy));
      }
      return;
    }
    workers->run(parts, [&](int p) {
      int whole = 0;  // the pieces computed whole so far, the same on all
      auto mine = [&] { return whole++ % parts == p; };
      for (int l = 0; l < layers; ++l) {
        const float *g = layer_grad(l, dy);
        if (cut(l)) {
          const Range c =
              split_range(std::size_t(sizes_[l]), parts, p, kSplitAlign);
          weight_grad(l, int(c.begin), int(c.end), n, g);
        } else if (mine()) {
          weight_grad(l, 0, sizes_[l], n, g);
        }
        if (mine()) bias_grad(l, n, g);
      }
    });
  }

  // G of layer l's output (d_{l+1} x n): dy for the output layer, else the
  // chain's buffer.
  const float *layer_grad(int l, const float *dy) const {
    return l + 1 == num_layers() ? dy : grad_[l + 1].data();
  }

  // dW_l = G_l A_{l-1}^T for the columns [c0, c1) of dW_l (the inputs c0 ..
  // c1-1 of layer l, rows of A_{l-1}); g is the whole G_l, d_{l+1} x n.
  void weight_grad(int l, int c0, int c1, int n, const float *g) {
    const int rows = sizes_[l + 1], cols = sizes_[l];
    float *dw = grads_.data() + w_offset_[l];
    const float *a = act_[l].data() + c0;
    if (rows <= kThinWeightGrad) {
      // dW_l^T, which for one output is dW_l itself.
      float *dwt = rows == 1 ? dw : dwt_[l].data();
      kernels::thin_weight_grad(rows, c1 - c0, n, g, a, cols, dwt + c0, cols);
      if (rows > 1)
        for (int c = c0; c < c1; ++c)
          for (int r = 0; r < rows; ++r)
            dw[r + std::size_t(c) * rows] = dwt[c + std::size_t(r) * cols];
    } else if (cols <= kThinWeightGrad && c0 == 0 && c1 == cols) {
      // Few inputs (a first layer): dW_l = (A_{l-1} G_l^T)^T with the roles
      // exchanged, which gives dW_l in its own layout. (A dW_l of so few
      // columns is never cut.)
      kernels::thin_weight_grad(cols, rows, n, a, g, rows, dw, rows);
    } else {
      gemm(false, true, rows, c1 - c0, n, 1.0f, g, rows, a, cols, 0.0f,
           dw + std::size_t(c0) * rows, rows);
    }
  }

  // db_l = G_l 1: each row summed over the samples j = 0 .. n-1 in order,
  // the order of the fused sum in chain_grad().
  void bias_grad(int l, int n, const float *g) {
    kernels::row_sums(g, sizes_[l + 1], n, grads_.data() + b_offset_[l]);
  }

  // G_{l-1} = (W_l^T G_l) .* [A_{l-1} > 0] into grad_[l], for the columns
  // [c0, c1); g is the whole G_l. With db (only for all the columns), also
  // db_{l-1} = G_{l-1} 1 in the same pass.
  void chain_grad(int l, int c0, int c1, const float *g, float *db) {
    const int rows = sizes_[l + 1], cols = sizes_[l];
    const int width = c1 - c0;
    float *next = grad_[l].data() + std::size_t(c0) * cols;
    const float *a = act_[l].data() + std::size_t(c0) * cols;
    const float *gc = g + std::size_t(c0) * rows;
    if (rows <= kThinChain) {
      kernels::thin_chain(cols, width, rows, transposed_weight(l), gc, a, next,
                          db);
      return;
    }
    gemm(true, false, cols, width, rows, 1.0f, weight(l), rows, gc, rows, 0.0f,
         next, cols);
    kernels::relu_mask(next, a, cols, width, db);
  }

  // dX[input_from:, c0:c1] = W_1[:, input_from:]^T G_1[:, c0:c1]: the
  // trailing columns of W_1 are contiguous in column-major storage.
  void input_grad_columns(int c0, int c1, const float *g, float *input_grad,
                          int input_from) const {
    const int rows = sizes_[1], cols = sizes_[0];
    const int want = cols - input_from;
    const float *w = weight(0) + std::size_t(input_from) * rows;
    const float *gc = g + std::size_t(c0) * rows;
    float *out = input_grad + std::size_t(c0) * want;
    if (want <= kThinForward)
      kernels::dots(want, c1 - c0, rows, w, rows, gc, rows, nullptr, out, want);
    else
      gemm(true, false, want, c1 - c0, rows, 1.0f, w, rows, gc, rows, 0.0f, out,
           want);
  }

  void check_n(int n) const {
    if (n < 1 || n > max_batch_)
      throw InvalidArgument("Mlp: batch of " + std::to_string(n) +
                            " columns, expected 1.." +
                            std::to_string(max_batch_));
  }

  std::vector<int> sizes_;
  int max_batch_ = 0;
  std::vector<std::size_t> w_offset_, b_offset_;
  std::vector<float> params_, grads_;
  std::vector<std::vector<float>> act_;   // A_0 = X .. A_L = Y
  std::vector<std::vector<float>> grad_;  // G_1 .. G_{L-1} (grad_[0] empty)
  std::vector<std::vector<float>> wt_;    // W_l^T where needs_transpose(l)
  std::vector<std::vector<float>> dwt_;   // dW_l^T of thin weight gradients
};

}  // namespace vmfer::sdk::nn
