// DANN (Ganin et al. 2016) as SCADANN's step 1 and as a baseline.
#include "loop.hpp"
#include "myoflow/adapt/methods.hpp"

namespace myoflow::adapt {

FitResult dann(model::Network& net, const Dataset& source, const Examples& target, const DannConfig& cfg) {
  check(source, net.n_classes(), "dann source");
  check(target, "dann target");
  const detail::Split split = detail::split_for_stopping(source, cfg.fit, "dann source");
  const Dataset& train = split.train;
  detail::need_windows(target, "dann target");
  model::Adam adam = detail::make_adam(net, cfg.fit, cfg.fit.batch);
  detail::Batches src(train, &train.y, cfg.fit.batch), tgt(target, nullptr, cfg.fit.batch);
  detail::LossGrads grads;
  grads.reserve(cfg.fit.batch, net.n_classes());
  const std::size_t k = net.n_classes();
  const double w = cfg.domain_weight;
  detail::Epoch epoch;
  epoch.train = [&](std::mt19937_64& rng) {
    return detail::zip_epoch(src, tgt, rng, [&] {
      adam.zero_grad();
      // Source and target are separate passes, so each batch is normalised with its own
      // statistics (what the reference's passes do, too).
      const model::Outputs& os = net.forward(src.x(), src.size(), model::Mode::train);
      grads.reset(src.size(), k);
      double loss = 0;
      if (cfg.reference_steps) {
        // The authors': 0.5 CE + w CE_d(0), step; then 0.25 w CE_d(1) on top of the source
        // gradient, which is not zeroed, step again (notes section 6).
        loss += grads.add_gesture_ce(os, src.y(), 0.5) + grads.add_domain_ce(os, 0, w);
        net.backward_logits(grads.gesture(), grads.domain());
        adam.step();
        const model::Outputs& ot = net.forward(tgt.x(), tgt.size(), model::Mode::train);
        grads.reset(tgt.size(), k);
        loss += grads.add_domain_ce(ot, 1, 0.25 * w);
        net.backward_logits(grads.gesture(), grads.domain());
        adam.step();
      } else {
        // L = CE(gesture, source) + w * (CE_d(source, 0) + CE_d(target, 1)) / 2, one step.
        loss += grads.add_gesture_ce(os, src.y(), 1.0) + grads.add_domain_ce(os, 0, 0.5 * w);
        net.backward_logits(grads.gesture(), grads.domain());
        const model::Outputs& ot = net.forward(tgt.x(), tgt.size(), model::Mode::train);
        grads.reset(tgt.size(), k);
        loss += grads.add_domain_ce(ot, 1, 0.5 * w);
        net.backward_logits(grads.gesture(), grads.domain());
        adam.step();
      }
      return loss;
    });
  };
  epoch.validate = [&] { return evaluate(net, split.stopping()); };
  return detail::run_epochs(net, adam, cfg.fit, "dann", epoch);
}

}  // namespace myoflow::adapt
