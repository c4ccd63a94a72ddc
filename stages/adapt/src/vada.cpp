// VADA and DIRT-T (Shu et al. 2018): DANN + cluster assumption (conditional entropy) + local
// smoothness (VAT), then a target-only refinement that follows the natural gradient by staying
// close (KL) to the previous round's model.
#include <algorithm>

#include "loop.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/runtime/error.hpp"

namespace myoflow::adapt {

namespace {
// Copies the softmax of the last forward: VAT's fixed p (the network's buffers are overwritten
// by VAT's own forwards).
void keep_probabilities(const model::Outputs& o, std::vector<float>& out) {
  out.assign(o.probabilities.data, o.probabilities.data + o.probabilities.dims.numel());
}
}  // namespace

FitResult vada(model::Network& net, const Dataset& source, const Examples& target, const VadaConfig& cfg) {
  check(source, net.n_classes(), "vada source");
  check(target, "vada target");
  const detail::Split split = detail::split_for_stopping(source, cfg.fit, "vada source");
  const Dataset& train = split.train;
  detail::need_windows(target, "vada target");
  model::Adam adam = detail::make_adam(net, cfg.fit, cfg.fit.batch);
  detail::Batches src(train, &train.y, cfg.fit.batch), tgt(target, nullptr, cfg.fit.batch);
  const std::size_t k = net.n_classes(), max_batch = std::max(src.batch_size(0), tgt.batch_size(0));
  detail::LossGrads grads;
  grads.reserve(max_batch, k);
  Vat vat(max_batch, net.input_size(), k, cfg.vat, cfg.fit.seed ^ 0x5641'5400ULL);
  std::vector<float> clean;
  clean.reserve(max_batch * k);
  const double w = cfg.domain_weight;
  detail::Epoch epoch;
  epoch.train = [&](std::mt19937_64& rng) {
    return detail::zip_epoch(src, tgt, rng, [&] {
      adam.zero_grad();
      // Source: CE + w * CE_d(0) / 2 + lambda_vs * VAT.
      const model::Outputs& os = net.forward(src.x(), src.size(), model::Mode::train);
      grads.reset(src.size(), k);
      double loss = grads.add_gesture_ce(os, src.y(), 1.0) + grads.add_domain_ce(os, 0, 0.5 * w);
      keep_probabilities(os, clean);
      net.backward_logits(grads.gesture(), grads.domain());
      loss += cfg.source_vat * vat.backward(net, src.x(), src.size(), clean.data(), cfg.source_vat);
      // Target, back-propagated: w * CE_d(1) / 2 + lambda_c * H + lambda_vt * VAT.
      const model::Outputs& ot = net.forward(tgt.x(), tgt.size(), model::Mode::train);
      grads.reset(tgt.size(), k);
      loss += grads.add_domain_ce(ot, 1, 0.5 * w) + grads.add_entropy(ot, cfg.target_entropy);
      keep_probabilities(ot, clean);
      net.backward_logits(grads.gesture(), grads.domain());
      loss += cfg.target_vat * vat.backward(net, tgt.x(), tgt.size(), clean.data(), cfg.target_vat);
      adam.step();
      return loss;
    });
  };
  epoch.validate = [&] { return evaluate(net, split.stopping()); };
  return detail::run_epochs(net, adam, cfg.fit, "vada", epoch);
}

FitResult dirt_t(model::Network& net, const Examples& target, const DirtTConfig& cfg) {
  check(target, "dirt-t target");
  detail::need_windows(target, "dirt-t target");
  if (cfg.teacher_every < 1) throw Error(Exit::usage, "dirt-t: teacher_every {} must be at least 1", cfg.teacher_every);
  model::Adam adam = detail::make_adam(net, cfg.fit, cfg.fit.batch);
  detail::Batches tgt(target, nullptr, cfg.fit.batch, /*drop_last=*/false);
  const std::size_t k = net.n_classes(), max_batch = tgt.batch_size(0);
  detail::LossGrads grads;
  grads.reserve(max_batch, k);
  Vat vat(max_batch, net.input_size(), k, cfg.vat, cfg.fit.seed ^ 0x4449'5254ULL);
  std::vector<float> clean, teacher, rows(max_batch * k);
  clean.reserve(max_batch * k);
  int epoch_index = 0;
  detail::Epoch epoch;
  epoch.train = [&](std::mt19937_64& rng) {
    // The teacher is the model as it was at the start of this round (eval mode).
    if (epoch_index % cfg.teacher_every == 0) teacher = detail::probabilities(net, target);
    ++epoch_index;
    tgt.shuffle(rng);
    double total = 0;
    std::size_t used = 0;
    for (std::size_t b = 0; b < tgt.count(); ++b) {
      tgt.gather(b);
      if (tgt.size() < 2) continue;  // batch norm cannot train on one window
      const auto idx = tgt.indices();
      for (std::size_t i = 0; i < idx.size(); ++i)
        std::copy(teacher.data() + idx[i] * k, teacher.data() + (idx[i] + 1) * k, rows.data() + i * k);
      adam.zero_grad();
      const model::Outputs& o = net.forward(tgt.x(), tgt.size(), model::Mode::train);
      grads.reset(tgt.size(), k);
      double loss = grads.add_kl(o, rows.data(), cfg.teacher_weight) + grads.add_entropy(o, cfg.entropy_weight);
      keep_probabilities(o, clean);
      net.backward_logits(grads.gesture(), grads.domain());
      loss += cfg.vat_weight * vat.backward(net, tgt.x(), tgt.size(), clean.data(), cfg.vat_weight);
      adam.step();
      total += loss;
      ++used;
    }
    return total / static_cast<double>(std::max<std::size_t>(used, 1));
  };
  // No labels on this side: the mean conditional entropy of the target is the stopping metric.
  epoch.validate = [&] {
    Evaluation e;
    e.loss = detail::mean_entropy(net, target);
    e.accuracy = -1;
    e.n = target.size();
    return e;
  };
  return detail::run_epochs(net, adam, cfg.fit, "dirt-t", epoch);
}

}  // namespace myoflow::adapt
