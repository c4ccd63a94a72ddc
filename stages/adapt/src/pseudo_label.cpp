// Methods that train on pseudo-labels: MV (multiple votes) and SCADANN.
#include <algorithm>

#include "loop.hpp"
#include "myoflow/adapt/methods.hpp"
#include "myoflow/relabel/multiple_vote.hpp"
#include "myoflow/runtime/log.hpp"

namespace myoflow::adapt {

namespace {
std::vector<std::size_t> offsets_for(const Examples& e, Scope scope) {
  if (scope == Scope::recording) return recording_offsets(e);
  return {0, e.size()};
}
}  // namespace

std::vector<std::int32_t> stability_pseudo_labels(model::Network& net, const Examples& target,
                                                  const relabel::StabilityConfig& cfg, Scope scope) {
  const std::vector<float> p = detail::probabilities(net, target);
  const std::vector<std::size_t> offsets = offsets_for(target, scope);
  return relabel::stability_labels(p.data(), target.size(), net.n_classes(), offsets, cfg);
}

FitResult mv(model::Network& net, const Dataset& source, const Examples& target, const MvConfig& cfg,
             std::vector<std::int32_t>* labels) {
  check(source, net.n_classes(), "mv source");
  check(target, "mv target");
  const std::vector<float> p = detail::probabilities(net, target);
  const std::vector<std::size_t> offsets = offsets_for(target, cfg.scope);
  const std::vector<std::int32_t> votes =
      relabel::multiple_vote_labels(p.data(), target.size(), net.n_classes(), offsets, cfg.half_window);
  if (labels != nullptr) *labels = votes;
  FitConfig fit = cfg.fit;
  if (fit.progress) {
    const ProgressFn inner = fit.progress;
    fit.progress = [inner](const Progress& pr) {
      Progress q = pr;
      q.phase = "mv";
      inner(q);
    };
  }
  return train_supervised(net, concat(source, kept(target, votes)), fit);
}

ScadannResult scadann(model::Network& net, const Dataset& source, const Examples& target,
                      const std::vector<Dataset>& replay, const ScadannConfig& cfg) {
  ScadannResult r;
  // Step 1: DANN (or VADA, VADA + DIRT-T) on (labelled source, unlabelled target).
  if (cfg.step1 == ScadannStep1::dann) {
    r.dann = dann(net, source, target, cfg.dann);
  } else {
    r.dann = vada(net, source, target, cfg.vada);
    if (cfg.step1 == ScadannStep1::vada_dirt_t) {
      DirtTConfig d = cfg.dirt_t;
      if (!d.fit.resume && r.dann.best_epoch >= 0) d.fit.resume = std::make_shared<model::AdamState>(r.dann.optimizer);
      const FitResult rd = dirt_t(net, target, d);
      if (rd.best_epoch >= 0) r.dann = rd;
    }
  }
  const AdaBnConfig full_target;  // AdaBN as published: the statistics of every target window
  // The eval-mode labels of step 2 use running statistics; after train-mode passes they follow
  // the last target batch. Those of the whole target are the estimate the labels should use.
  if (cfg.bn_before_labels) adabn(net, target, cfg.label_bn);
  // Step 2: the adapted model labels the target; the heuristic keeps the stable stretches.
  r.pseudo_labels = stability_pseudo_labels(net, target, cfg.heuristic, cfg.scope);
  r.pseudo_labelled = kept(target, r.pseudo_labels);
  if (r.pseudo_labelled.size() < 4) {
    log::warn("scadann: the heuristic kept {} of {} target windows; step 3 needs more, the step-1 model is kept",
              r.pseudo_labelled.size(), target.size());
    if (cfg.bn_after) adabn(net, target, full_target);
    return r;
  }
  // Step 3 from DANN_j with its optimiser, as the reference (notes section 11).
  ScadannConfig c = cfg;
  if (!c.fit.resume && r.dann.best_epoch >= 0) c.fit.resume = std::make_shared<model::AdamState>(r.dann.optimizer);
  r.step3 = scadann_step3(net, source, r.pseudo_labelled, replay, c);
  // Step 3's running statistics mix source and target batches' (the last pass is a target
  // batch); the test data share the target's, estimated on all of it.
  if (cfg.bn_after) adabn(net, target, full_target);
  return r;
}

FitResult scadann_step3(model::Network& net, const Dataset& source, const Dataset& pseudo_labelled,
                        const std::vector<Dataset>& replay, const ScadannConfig& cfg) {
  check(pseudo_labelled, net.n_classes(), "scadann pseudo-labelled target");
  // DANN continued, with pseudo-labels as the target's gesture labels; early stopping on a
  // held-out part of the pseudo-labels.
  Dataset src = source;
  for (const auto& d : replay) {
    check(d, net.n_classes(), "scadann replay session");
    src = concat(src, d);
  }
  const detail::Split split = detail::split_for_stopping(pseudo_labelled, cfg.fit, "scadann pseudo-labelled target");
  const Dataset& tgt_train = split.train;
  model::Adam adam = detail::make_adam(net, cfg.fit, cfg.fit.batch);
  detail::Batches sb(src, &src.y, cfg.fit.batch), tb(tgt_train, &tgt_train.y, cfg.fit.batch);
  const std::size_t k = net.n_classes();
  detail::LossGrads grads;
  grads.reserve(std::max(sb.batch_size(0), tb.batch_size(0)), k);
  const double w = cfg.domain_weight;
  detail::Epoch epoch;
  epoch.train = [&](std::mt19937_64& rng) {
    return detail::zip_epoch(sb, tb, rng, [&] {
      adam.zero_grad();
      const model::Outputs& os = net.forward(sb.x(), sb.size(), model::Mode::train);
      grads.reset(sb.size(), k);
      double loss = 0;
      if (cfg.reference_steps) {
        // The authors': 0.5 CE + w CE_d(0), step; 0.5 CE(pseudo) + 0.5 w CE_d(1) on top of the
        // source gradient (not zeroed), step (notes section 11).
        loss += grads.add_gesture_ce(os, sb.y(), 0.5) + grads.add_domain_ce(os, 0, w);
        net.backward_logits(grads.gesture(), grads.domain());
        adam.step();
        const model::Outputs& ot = net.forward(tb.x(), tb.size(), model::Mode::train);
        grads.reset(tb.size(), k);
        loss += grads.add_gesture_ce(ot, tb.y(), 0.5) + grads.add_domain_ce(ot, 1, 0.5 * w);
        net.backward_logits(grads.gesture(), grads.domain());
        adam.step();
      } else {
        // L = (CE(source) + CE(target, pseudo)) / 2 + w * (CE_d(source) + CE_d(target)) / 2.
        loss += grads.add_gesture_ce(os, sb.y(), 0.5) + grads.add_domain_ce(os, 0, 0.5 * w);
        net.backward_logits(grads.gesture(), grads.domain());
        const model::Outputs& ot = net.forward(tb.x(), tb.size(), model::Mode::train);
        grads.reset(tb.size(), k);
        loss += grads.add_gesture_ce(ot, tb.y(), 0.5) + grads.add_domain_ce(ot, 1, 0.5 * w);
        net.backward_logits(grads.gesture(), grads.domain());
        adam.step();
      }
      return loss;
    });
  };
  epoch.validate = [&] { return evaluate(net, split.stopping()); };
  return detail::run_epochs(net, adam, cfg.fit, "scadann step 3", epoch);
}

}  // namespace myoflow::adapt
