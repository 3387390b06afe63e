// Small fully connected networks on Eigen (float64) for policies and critics with few inputs, one or two
// hidden layers of up to a few hundred units and batches of tens to thousands of samples.
//
// Mlp: layer sizes {in, h1, ..., out}; every hidden layer is tanh(A W + 1 b^T), the output layer is linear.
// Batches are N x in matrices (one sample per row, like the rest of moeps); the output is N x out.
//
// Parameter layout: one contiguous vector holding, for layer l = 0, 1, ... (from the input to the output)
// with fan-in n_l = sizes[l] and fan-out n_{l+1} = sizes[l + 1]:
//   the weight W_l (n_l x n_{l+1}, column-major: entry (i, j) at offset_l + i + j * n_l), then
//   the bias   b_l (n_{l+1} entries),
// so layer l's hidden units are A_{l+1} = tanh(A_l W_l + 1 b_l^T) with A_0 the input. (Column j of W_l holds
// the incoming weights of unit j: the same memory order as a row-major out x in matrix.) Gradients use the same
// layout, so an optimizer (Adam below) sees a single vector.
//
// Determinism: Forward computes each output row with one fixed sequence of IEEE operations that depends only
// on that row and the parameters (products summed in input order, no fused multiply-add, the tanh below), so a
// row gives the same doubles alone or inside any batch. The products and the tanh run in register tiles of
// vectors, in a baseline and an AVX2 copy chosen like models/kernels.h's (kernels::ActiveIsa); both perform
// the same operations per element, so they give the same doubles too. Backward's weight gradients are summed
// over the samples in order (also the same in both copies). A seed fixes the initialisation (InitOrthogonal).
//
// Buffers: Forward and Backward keep their work matrices in the Mlp and reuse them; once the batch size is
// stable they allocate nothing. So an Mlp is not shared between threads while it computes (copy it instead).
//
// Save/load: SerializeMlp / ParseMlp write and read one versioned text block (models/text_io.h style) holding
// the sizes, the parameters and an Adam state; numbers round-trip bit for bit, a malformed block is rejected
// with std::invalid_argument naming the line and the field.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/models/random.h"

namespace moeps {

// out[i] = tanh(x[i]) for i in [0, n) (in place allowed), vectorised (through kernels::Exp). Accurate to a few
// ulp over the whole double range: tests/test_mlp.cc measures it against a long-double reference on 465,000
// arguments from subnormal to the largest double and bounds it at 2 ulp (measured: 1.43 ulp, next to 0.55); tanh(+-0) = +-0, tanh(+-inf) = +-1, NaN gives NaN. Each element's value depends only
// on that element (the same double in any batch).
void Tanh(long n, const double* x, double* out);
// The same tanh for one value (equal to Tanh's element).
double Tanh(double x);

class Mlp {
 public:
  Mlp() = default;
  // sizes = {in, h1, ..., out}: at least two entries, each >= 1 (std::invalid_argument "sizes[i] = v: ..."
  // otherwise). Parameters start at 0; call InitOrthogonal or SetParameters.
  explicit Mlp(std::vector<int> sizes);

  const std::vector<int>& sizes() const { return sizes_; }
  int input_dim() const { return sizes_.empty() ? 0 : sizes_.front(); }
  int output_dim() const { return sizes_.empty() ? 0 : sizes_.back(); }
  // Number of weight layers (sizes().size() - 1).
  int num_layers() const { return sizes_.empty() ? 0 : static_cast<int>(sizes_.size()) - 1; }
  Eigen::Index num_parameters() const { return params_.size(); }

  // All parameters in the documented layout.
  const Eigen::VectorXd& parameters() const { return params_; }
  // A writable view of the same storage (its size cannot change), for optimizers.
  Eigen::Map<Eigen::VectorXd> mutable_parameters() { return {params_.data(), params_.size()}; }
  // Replaces all parameters: size num_parameters(), every entry finite (std::invalid_argument otherwise).
  void SetParameters(const Eigen::Ref<const Eigen::VectorXd>& p);

  // Views of layer l's weight (sizes[l] x sizes[l + 1]) and bias (sizes[l + 1]) inside the parameter vector;
  // l outside [0, num_layers()) is std::invalid_argument.
  Eigen::Map<const Eigen::MatrixXd> weight(int l) const;
  Eigen::Map<const Eigen::VectorXd> bias(int l) const;
  Eigen::Map<Eigen::MatrixXd> mutable_weight(int l);
  Eigen::Map<Eigen::VectorXd> mutable_bias(int l);

  // Orthogonal initialisation: each weight W_l (r x c) becomes gain * Q, where Q has orthonormal columns
  // (r >= c: Q^T Q = I) or orthonormal rows (r < c: Q Q^T = I), taken from the QR factorisation of an
  // max(r, c) x min(r, c) matrix of standard normals drawn from rng (row by row, layer by layer), with the
  // signs of R's diagonal moved into Q so that Q is uniformly (Haar) distributed. gain = hidden_gain for the
  // layers feeding a tanh, output_gain for the last; biases 0. Gains must be finite (std::invalid_argument).
  void InitOrthogonal(Rng& rng, double hidden_gain, double output_gain);

  // The network's output for the batch x (N x input_dim(), N >= 1, finite or not: values propagate),
  // N x output_dim(). The result lives in the Mlp and stays valid until the next Forward; the pass keeps the
  // activations Backward needs. std::invalid_argument if x has the wrong number of columns or no rows.
  const Eigen::MatrixXd& Forward(const Eigen::Ref<const Eigen::MatrixXd>& x);

  // Back-propagation through the last Forward (whose activations it uses, with the current parameters: do
  // not change them in between). dl_dy = dL/dY (N x output_dim(), the N of that Forward) for a scalar loss L
  // of the outputs. Writes dL/dparameters (num_parameters(), the parameter layout) into *grad and, if dl_dx is
  // not null, dL/dX (N x input_dim()) into *dl_dx (both resized as needed). std::invalid_argument if no
  // Forward came first or dl_dy has the wrong shape.
  void Backward(const Eigen::Ref<const Eigen::MatrixXd>& dl_dy, Eigen::VectorXd* grad,
                Eigen::MatrixXd* dl_dx = nullptr);

 private:
  Eigen::Index WeightOffset(int l) const;
  void CheckLayer(int l) const;

  std::vector<int> sizes_;
  std::vector<Eigen::Index> offsets_;  // start of W_l in params_; b_l follows W_l
  Eigen::VectorXd params_;
  // acts_[0] = the input of the last Forward, acts_[l + 1] = layer l's output (tanh for hidden layers, linear
  // for the last); deltas_[l] = dL/d(pre-activation of layer l) during Backward.
  std::vector<Eigen::MatrixXd> acts_;
  std::vector<Eigen::MatrixXd> deltas_;
  Eigen::MatrixXd transposed_;  // Backward: A_l^T for the weight gradient's product
  std::vector<double> pad_;     // the products' zero-padded last rows
  Eigen::Index batch_ = 0;      // rows of the last Forward, 0 before the first
};

struct AdamOptions {
  double learning_rate = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
};

// Adam (Kingma & Ba 2015, Algorithm 1) on a parameter vector. Step t (counting from 1) with gradient g:
//   m = beta1 m + (1 - beta1) g,   v = beta2 v + (1 - beta2) g^2   (elementwise)
//   theta -= learning_rate * (m / (1 - beta1^t)) / (sqrt(v / (1 - beta2^t)) + eps)
// with m = v = 0 before the first step. The moments and the step count are readable and settable for
// checkpoints.
class Adam {
 public:
  Adam() = default;
  // n parameters (>= 0); learning_rate > 0, beta1 and beta2 in [0, 1), eps > 0, all finite (std::invalid_argument
  // naming the option otherwise).
  Adam(Eigen::Index n, const AdamOptions& options);

  // One step: params and grad of size size() (std::invalid_argument otherwise). A non-finite gradient is not
  // checked: it makes the parameters non-finite, which the caller sees.
  void Step(Eigen::Ref<Eigen::VectorXd> params, const Eigen::Ref<const Eigen::VectorXd>& grad);

  Eigen::Index size() const { return m_.size(); }
  const AdamOptions& options() const { return options_; }
  const Eigen::VectorXd& first_moment() const { return m_; }
  const Eigen::VectorXd& second_moment() const { return v_; }
  long step() const { return step_; }
  // Restores a state: m and v of size size(), finite, v >= 0, step >= 0 (std::invalid_argument otherwise).
  void SetState(const Eigen::Ref<const Eigen::VectorXd>& m, const Eigen::Ref<const Eigen::VectorXd>& v, long step);

 private:
  AdamOptions options_;
  Eigen::VectorXd m_, v_;
  long step_ = 0;
};

// Gradient-norm clipping: returns the global L2 norm of *grad before clipping; if it is larger than max_norm,
// *grad is scaled by max_norm / norm (same direction, norm max_norm up to rounding). A non-finite norm leaves
// *grad unchanged (the returned norm tells the caller). max_norm must be finite and > 0 (std::invalid_argument).
double ClipGradientNorm(Eigen::Ref<Eigen::VectorXd> grad, double max_norm);

// The text block of a network and its optimizer:
//   moeps-mlp 1
//   sizes <in> <h1> ... <out>
//   parameters <num_parameters numbers, the parameter layout>
//   adam_learning_rate <x>   adam_beta1 <x>   adam_beta2 <x>   adam_eps <x>   (one line each)
//   adam_step <t>
//   adam_first_moment <num_parameters numbers>
//   adam_second_moment <num_parameters numbers>
//   end
// Numbers in the shortest form that reads back as the same double. adam.size() must equal
// net.num_parameters() (std::invalid_argument otherwise).
std::string SerializeMlp(const Mlp& net, const Adam& adam);

struct MlpState {
  Mlp net;
  Adam adam;
};
// Reads a block written by SerializeMlp. Every error is std::invalid_argument "source: line N: ..." naming the
// field: wrong magic or version, sizes out of [1, 100000], a count that does not match the sizes, a token that
// is not a number, NaN or inf anywhere, invalid Adam options or state, a missing line (truncated), a missing
// 'end'.
MlpState ParseMlp(const std::string& text, const std::string& source = "mlp");

}  // namespace moeps
