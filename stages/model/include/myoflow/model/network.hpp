#pragma once
// A network of the SCADANN family: a feature extractor, then a gesture head (logits) and a
// domain head behind gradient reversal. What the networks share: the batched forward in train
// or eval mode, the preallocated inference path, and every tensor addressed by its PyTorch
// state_dict key. Concrete networks: SpectrogramConvNet (convnet.hpp), TsdDnn (tsd_dnn.hpp).
//
//   auto net = std::make_unique<TsdDnn>(TsdDnnConfig{});        // 385 -> 3 x 200 -> 11 (+ 2)
//   import_state_dict(*net, "models/tsd_dnn/init");             // state_dict.hpp
//   const Outputs& o = net->forward(window_tsd, 1, Mode::eval); // no allocation
//   o.probabilities.data[k] ...
//
// Input: `batch` examples, each input_size() floats laid out as input_shape() in C order
// (PyTorch's layout: (4, 10, 24) [frame][electrode][frequency] for the ConvNet, (385) for the TSD
// DNN). Outputs are (batch, k) row-major views into the network's buffers, valid until the next
// forward (tensor.hpp).
//
// Allocation: none in forward() for batch <= reserved_batch() (reserve(); 1 after construction).
// A larger batch grows the buffers once. predict() runs any number of examples in chunks of
// reserved_batch().
// Errors: setup calls throw Error naming the key and the two values that disagree; forward()
// throws Error(usage) only for a null input or batch 0, and in train mode for batch 1 (batch
// norm). Not thread-safe: one network per thread (it owns its scratch).
//
// Parameters change through set() (checked) or parameter_data() (a raw view for an optimiser:
// call parameters_changed() after writing, so that eval mode refreshes its cached weights).
//
// Training: forward(x, batch, Mode::train), then backward(gesture_labels, domain_labels, w) for
// L = CE(gesture) + w * CE(domain), both mean over the batch. Gradients are ADDED to one buffer
// per parameter (gradient(key), same shape and layout as the tensor), as PyTorch accumulates
// .grad; zero_grad() clears them. The gradient reversal sits between the features and the
// domain head, so (fixtures' gradient_notes) the domain head receives d(w * CE_d) while
// everything below the features, the gesture head and input_gradient() receive
// d(CE_g - lambda * w * CE_d). No allocation in backward() for batch <= reserved_batch().

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "myoflow/model/named_tensor.hpp"
#include "myoflow/model/tensor.hpp"

namespace myoflow::model {

struct Outputs {
  ConstTensorView features;        // (batch, feature_size()): the vector before the heads
  ConstTensorView gesture_logits;  // (batch, n_classes())
  ConstTensorView probabilities;   // (batch, n_classes()): softmax of gesture_logits
  ConstTensorView domain_logits;   // (batch, 2): 0 source, 1 target
};

class Network {
 public:
  static constexpr std::size_t n_domains = 2;

  virtual ~Network() = default;
  Network(const Network&) = delete;
  Network& operator=(const Network&) = delete;

  /// "spectrogram-convnet" or "tsd-dnn".
  virtual std::string architecture() const = 0;
  /// One example's shape in PyTorch layout, e.g. {4, 10, 24} or {385}.
  virtual Shape input_shape() const = 0;
  std::size_t input_size() const { return shape_numel(input_shape()); }
  virtual std::size_t n_classes() const noexcept = 0;
  virtual std::size_t feature_size() const noexcept = 0;

  /// Preallocates every buffer for batches up to max_batch (>= 1).
  void reserve(std::size_t max_batch);
  std::size_t reserved_batch() const noexcept { return reserved_; }

  /// Runs `batch` examples. Eval mode: running statistics, no dropout. Train mode: batch
  /// statistics (running statistics updated), dropout, and it keeps what backward needs.
  const Outputs& forward(const float* input, std::size_t batch, Mode mode);
  /// Eval-mode class probabilities of n examples into probabilities[n][n_classes()], computed in
  /// chunks of reserved_batch() (each row equals a batch-1 forward bit for bit).
  void predict(const float* inputs, std::size_t n, float* probabilities);

  /// Back-propagates L = CE(gesture) + domain_weight * CE(domain) through the last forward, which
  /// must have been a train-mode one; labels: one per example of that batch, gesture labels in
  /// [0, n_classes()), domain labels in {0, 1} (may be empty when domain_weight is 0, the domain
  /// head then gets zero gradients). Returns L and adds the parameter gradients (see above).
  /// Throws Error(usage) after an eval forward or for a label count or value out of range.
  double backward(std::span<const int> gesture_labels, std::span<const int> domain_labels, double domain_weight);
  /// Back-propagates given loss gradients through the last (train-mode) forward: d_gesture is
  /// dL/d gesture logits (batch x n_classes()), d_domain dL/d domain logits (batch x 2, or empty
  /// for none), both row-major. The losses of losses.hpp write such gradients; summing several
  /// of them into one buffer back-propagates their sum. Adds the parameter gradients and sets
  /// input_gradient(). Throws Error(usage) after an eval forward or for a wrong size.
  void backward_logits(std::span<const float> d_gesture, std::span<const float> d_domain);
  /// The same, but only input_gradient() changes: the parameter gradients are left as they
  /// were (VAT's dD/dx, which must not train the network).
  void input_gradient_only(std::span<const float> d_gesture, std::span<const float> d_domain);
  /// dL/d input of the last backward, (batch, input_size()) in the input's (PyTorch) layout;
  /// empty after a backward() or backward_logits() with the input gradient switched off.
  ConstTensorView input_gradient() const noexcept { return dinput_.view(); }
  /// Whether backward() and backward_logits() compute input_gradient() (on by default). A
  /// training loop reads only the parameter gradients and switches it off: the first layer's
  /// input gradient is the ConvNet's largest col2im and the TSD DNN's largest product.
  /// input_gradient_only() computes it either way. Parameter gradients do not change.
  void set_input_gradient(bool on) noexcept { input_gradient_ = on; }
  bool input_gradient_enabled() const noexcept { return input_gradient_; }
  /// The gradient buffer of a parameter. Throws Error(usage) for an unknown key or a buffer.
  std::span<float> gradient(const std::string& key);
  /// Sets every parameter gradient to 0.
  void zero_grad();

  /// Every float tensor (parameters and running statistics) and integer buffer, in state_dict
  /// order: what a training loop keeps of its best epoch. restore() needs a snapshot of this
  /// network (or one of the same architecture and sizes) and throws Error(usage) otherwise.
  struct Snapshot {
    std::vector<float> values;
    std::vector<std::int64_t> counters;
  };
  void snapshot(Snapshot& out) const;
  void restore(const Snapshot& s);

  // ---- named tensors (state_dict keys, PyTorch shapes; named_tensor.hpp) ----
  /// Every key, parameters and buffers, in state_dict order.
  std::vector<std::string> state_names() const;
  /// Trainable tensors only (what parameter_count() counts).
  std::vector<std::string> parameter_names() const;
  /// Batch-norm running statistics and counters.
  std::vector<std::string> buffer_names() const;
  /// The attribute-name key for a `.net.N.` alias of the reference's state_dict; any other key
  /// unchanged.
  std::string canonical_name(const std::string& key) const;
  bool contains(const std::string& key) const;
  /// Throws Error(usage) for an unknown key (also for the getters below).
  Shape shape(const std::string& key) const;
  TensorKind kind(const std::string& key) const;
  std::vector<double> get(const std::string& key) const;
  /// Why set(key, shape, values) would be refused, or "" if it would not: unknown key, a shape
  /// other than shape(key) (a scalar may be given as {} or {1}), a value count that does not fill
  /// the shape, a non-finite value, or a non-integral value for an integer buffer.
  std::string refusal(const std::string& key, const Shape& given, std::span<const double> values) const;
  /// Copies values (C order) into the tensor. Throws Error(Exit::data) with refusal()'s text.
  void set(const std::string& key, const Shape& given, std::span<const double> values);
  void set(const std::string& key, const Shape& given, std::span<const float> values);
  /// Raw writable view of a float tensor (parameters and running statistics), for optimisers.
  std::span<float> tensor_data(const std::string& key);
  /// Invalidates cached weights after writes through tensor_data().
  void parameters_changed() noexcept;
  /// Number of trainable values (weight-norm g and v, biases, batch-norm gamma and beta, both
  /// heads), from the layers' shapes; buffers not counted.
  std::size_t parameter_count() const;
  /// Effective weight of a weight-normalised (or plain) conv or linear layer, PyTorch layout,
  /// e.g. effective_weight("_network_TCN.0.conv1"). Throws Error(usage) for an unknown layer.
  virtual std::vector<float> effective_weight(const std::string& layer) = 0;

  /// PyTorch's default initialisation, from a seed (not PyTorch's random stream), batch norm reset.
  virtual void initialise(std::uint64_t seed) = 0;
  /// Drop probability of every dropout layer (0 makes train mode deterministic).
  virtual void set_dropout(float p) = 0;
  virtual float dropout() const noexcept = 0;
  /// Batch-norm momentum of every layer (PyTorch convention, batch_norm.hpp); 1 makes the running
  /// statistics those of the next train-mode batch exactly (AdaBN over a whole set).
  virtual void set_bn_momentum(double momentum) = 0;
  virtual double bn_momentum() const noexcept = 0;

 protected:
  Network() = default;
  Network(Network&&) = default;
  /// Appends every tensor, full key, in state_dict order.
  virtual void collect(std::vector<TensorRef>& out) = 0;
  virtual std::vector<std::pair<std::string, std::string>> aliases() const = 0;  // alias -> key
  virtual void reserve_layers(std::size_t max_batch) = 0;
  /// Fills features, gesture_logits and domain_logits.
  virtual void run(const float* input, std::size_t batch, Mode mode, Outputs& out) = 0;
  virtual void layers_changed() noexcept = 0;
  /// Back-propagates dL/d gesture logits and dL/d domain logits (both (batch, k)) through the
  /// last train forward (whose features are `features`); writes dL/d input, PyTorch layout, or,
  /// with d_input null, leaves the first layer's input gradient uncomputed.
  virtual void backprop(ConstTensorView features, ConstTensorView d_gesture, ConstTensorView d_domain,
                        float* d_input) = 0;

 private:
  void backward_from_logits(std::span<const float> d_gesture, std::span<const float> d_domain, bool input_gradient);
  std::vector<TensorRef> refs() const;
  TensorRef ref(const std::string& key) const;  // throws for an unknown key

  Tensor probabilities_;  // (batch, n_classes)
  Outputs outputs_;
  Mode last_mode_ = Mode::eval;
  Tensor d_gesture_;      // (batch, n_classes) dL/d gesture logits
  Tensor d_domain_;       // (batch, 2) dL/d domain logits
  Tensor dinput_;         // (batch, input_size())
  bool input_gradient_ = true;
  std::vector<float> grad_stash_;               // input_gradient_only(): the gradients it keeps
  std::vector<std::span<float>> grad_views_;    // every parameter's gradient buffer
  std::size_t input_numel_ = 0;  // input_size(), cached by reserve()
  std::size_t reserved_ = 0;
};

}  // namespace myoflow::model
