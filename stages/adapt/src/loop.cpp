#include "loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "myoflow/model/losses.hpp"
#include "myoflow/model/schedule.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt::detail {

Batches::Batches(const Examples& e, const std::vector<std::int32_t>* labels, std::size_t batch, bool drop_last)
    : e_(&e), labels_(labels), order_(e.size()) {
  std::iota(order_.begin(), order_.end(), std::size_t{0});
  batch_ = std::max<std::size_t>(1, std::min(batch, e.size()));
  count_ = drop_last ? e.size() / batch_ : (e.size() + batch_ - 1) / batch_;
  x_.resize(batch_ * e.example_size);
  y_.resize(batch_);
}

void Batches::shuffle(std::mt19937_64& rng) { model::shuffle(order_, rng); }

std::size_t Batches::batch_size(std::size_t b) const noexcept {
  return std::min(batch_, e_->size() - b * batch_);
}

void Batches::gather(std::size_t b) {
  size_ = batch_size(b);
  at_ = b * batch_;
  const std::size_t in = e_->example_size;
  for (std::size_t i = 0; i < size_; ++i) {
    const std::size_t k = order_[b * batch_ + i];
    std::copy(e_->example(k), e_->example(k) + in, x_.data() + i * in);
    y_[i] = labels_ != nullptr ? (*labels_)[k] : -1;
  }
}

void LossGrads::reserve(std::size_t batch, std::size_t classes) {
  g_.reserve(batch * classes);
  d_.reserve(batch * model::Network::n_domains);
  tmp_.reserve(batch * std::max(classes, model::Network::n_domains));
  domain_labels_.reserve(batch);
}

void LossGrads::reset(std::size_t batch, std::size_t classes) {
  g_.assign(batch * classes, 0.0f);
  d_.assign(batch * model::Network::n_domains, 0.0f);
}

namespace {
void axpy(std::span<float> y, std::span<const float> x, double w) {
  for (std::size_t i = 0; i < y.size(); ++i) y[i] += static_cast<float>(w * static_cast<double>(x[i]));
}
std::span<const float> values(const model::ConstTensorView& v) { return {v.data, v.dims.numel()}; }
}  // namespace

double LossGrads::add_gesture_ce(const model::Outputs& o, std::span<const int> labels, double weight) {
  tmp_.resize(g_.size());
  const double l = model::softmax_cross_entropy(values(o.gesture_logits), o.gesture_logits.dims.c, labels, tmp_);
  axpy(g_, tmp_, weight);
  return weight * l;
}

double LossGrads::add_domain_ce(const model::Outputs& o, int domain, double weight) {
  domain_labels_.assign(o.domain_logits.dims.n, domain);
  tmp_.resize(d_.size());
  const double l = model::softmax_cross_entropy(values(o.domain_logits), model::Network::n_domains, domain_labels_, tmp_);
  axpy(d_, tmp_, weight);
  return weight * l;
}

double LossGrads::add_entropy(const model::Outputs& o, double weight) {
  tmp_.resize(g_.size());
  const double l = model::conditional_entropy(values(o.gesture_logits), o.gesture_logits.dims.c, tmp_);
  axpy(g_, tmp_, weight);
  return weight * l;
}

double LossGrads::add_kl(const model::Outputs& o, const float* target, double weight) {
  tmp_.resize(g_.size());
  const double l = model::kl_divergence({target, g_.size()}, values(o.gesture_logits), o.gesture_logits.dims.c, tmp_);
  axpy(g_, tmp_, weight);
  return weight * l;
}

FitResult run_epochs(model::Network& net, model::Adam& adam, const FitConfig& cfg, const std::string& phase,
                     const Epoch& epoch) {
  if (cfg.max_epochs < 1 || cfg.patience < 1)
    throw Error(Exit::usage, "{}: max_epochs {} and patience {} must be at least 1", phase, cfg.max_epochs,
                cfg.patience);
  const auto t0 = std::chrono::steady_clock::now();
  std::mt19937_64 rng(cfg.seed);
  model::ReduceLROnPlateau plateau(adam.config().lr, cfg.plateau);
  // The reference keeps going until the epoch after best + 10: 11 epochs without improvement,
  // an improvement being val + 1e-8 < best (notes section 5).
  model::EarlyStopping stop(cfg.patience + 1, 1e-8);
  model::Network::Snapshot best;
  FitResult r;
  for (int e = 0; e < cfg.max_epochs; ++e) {
    const double train_loss = epoch.train(rng);
    const Evaluation v = epoch.validate();
    if (!std::isfinite(train_loss) || !std::isfinite(v.loss))
      throw Error(Exit::software, "{}: the loss became non-finite at epoch {} (train {}, validation {})", phase, e,
                  train_loss, v.loss);
    const std::int64_t best_before = stop.best_epoch();
    const bool done = stop.step(v.loss);
    const bool improved = stop.best_epoch() != best_before;
    if (improved) {
      net.snapshot(best);
      r.optimizer = adam.state();
      r.best_epoch = e;
      r.best_val = v.loss;
    }
    if (plateau.step(v.loss)) adam.set_lr(plateau.lr());
    r.epochs = e + 1;
    if (cfg.progress) {
      Progress p;
      p.phase = phase;
      p.epoch = e;
      p.max_epochs = cfg.max_epochs;
      p.train_loss = train_loss;
      p.val_loss = v.loss;
      p.val_accuracy = v.accuracy;
      p.lr = adam.config().lr;
      p.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      p.improved = improved;
      cfg.progress(p);
    }
    if (done) break;
  }
  if (r.best_epoch >= 0) net.restore(best);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

model::Adam make_adam(model::Network& net, const FitConfig& cfg, std::size_t batch) {
  net.reserve(std::max<std::size_t>(batch, 512));
  // Every training loop reads only the parameter gradients (VAT asks for its input gradients
  // through input_gradient_only, which computes them anyway): skip the first layer's.
  net.set_input_gradient(false);
  model::AdamConfig a;
  a.lr = cfg.lr > 0 ? cfg.lr : default_lr(net.architecture());
  model::Adam adam(net, a);
  if (cfg.resume) {
    adam.set_state(*cfg.resume);
    if (cfg.lr > 0) adam.set_lr(cfg.lr);
  }
  return adam;
}

std::vector<float> probabilities(model::Network& net, const Examples& e) {
  std::vector<float> p(e.size() * net.n_classes());
  if (e.size() > 0) net.predict(e.x.data(), e.size(), p.data());
  return p;
}

double mean_entropy(model::Network& net, const Examples& e) {
  const std::vector<float> p = probabilities(net, e);
  const std::size_t k = net.n_classes();
  double total = 0;
  for (std::size_t i = 0; i < e.size(); ++i)
    for (std::size_t j = 0; j < k; ++j) {
      const double q = static_cast<double>(p[i * k + j]);
      if (q > 0) total -= q * std::log(q);
    }
  return e.size() > 0 ? total / static_cast<double>(e.size()) : 0.0;
}

Split split_for_stopping(const Dataset& d, const FitConfig& cfg, const char* what) {
  const model::IndexSplit s = model::split_indices(d.size(), cfg.validation_fraction, cfg.seed);
  Split out{select(d, s.train), select(d, s.validation)};
  need_windows(out.train, what);
  return out;
}

void need_windows(const Examples& e, const char* what) {
  if (e.size() < 2)
    throw Error(Exit::data, "{}: {} window(s); training needs at least 2 (batch normalisation)", what, e.size());
}

}  // namespace myoflow::adapt::detail
