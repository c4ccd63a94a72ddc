// Training and adaptation (stages/adapt): the network entry points they rest on, VAT's input
// gradient against finite differences, exact full-target AdaBN statistics, determinism, no
// allocation per batch, each method on a synthetic domain shift, and no target label read.

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <unistd.h>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "myoflow/adapt/methods.hpp"
#include "myoflow/adapt/train.hpp"
#include "myoflow/adapt/vat.hpp"
#include "myoflow/model/adam.hpp"
#include "myoflow/model/classifier.hpp"
#include "myoflow/model/losses.hpp"
#include "myoflow/model/tsd_dnn.hpp"
#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/npy.hpp"
#include "myoflow/runtime/process.hpp"

long model_test_allocations() noexcept;

using namespace myoflow;
using namespace myoflow::adapt;

namespace {

constexpr std::size_t k_in = 8, k_classes = 3;

model::TsdDnn small_net(std::uint64_t seed = 3, float dropout = 0.5f) {
  model::TsdDnnConfig c;
  c.n_inputs = k_in;
  c.n_classes = k_classes;
  c.hidden = {16, 16};
  c.dropout = dropout;
  c.seed = seed;
  return model::TsdDnn(c);
}

// Gesture runs in time order: class c is a blob around mean(c) (+ shift for the other domain),
// 40 windows per run, one recording per run, as a session of held gestures would be. The other
// domain: a gain on every feature and an offset on some, as a re-donned armband changes both.
Dataset blobs(std::size_t runs, double shift, std::uint64_t seed, double gain = 1.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.6f);
  Dataset d;
  d.example_size = k_in;
  for (std::size_t r = 0; r < runs; ++r) {
    const auto c = static_cast<std::int32_t>(r % k_classes);
    for (int w = 0; w < 40; ++w) {
      for (std::size_t j = 0; j < k_in; ++j) {
        const double mean = j % k_classes == static_cast<std::size_t>(c) ? 2.0 : 0.0;
        // The offset lands on class 0's features: unadapted, everything looks a bit like class 0.
        const double offset = j % k_classes == 0 ? shift : 0.0;
        d.x.push_back(static_cast<float>(gain * (mean + static_cast<double>(noise(rng))) + offset));
      }
      d.y.push_back(c);
      d.recording.push_back(static_cast<std::int32_t>(r));
    }
  }
  return d;
}

FitConfig quick_fit(std::size_t batch = 32) {
  FitConfig f = fit_config(batch);
  f.max_epochs = 30;
  f.lr = 0.01;
  return f;
}

std::vector<double> all_state(const model::Network& net) {
  std::vector<double> out;
  for (const auto& k : net.state_names()) {
    const auto v = net.get(k);
    out.insert(out.end(), v.begin(), v.end());
  }
  return out;
}

std::vector<float> grads_of(model::Network& net) {
  std::vector<float> out;
  for (const auto& k : net.parameter_names()) {
    const auto g = net.gradient(k);
    out.insert(out.end(), g.begin(), g.end());
  }
  return out;
}

}  // namespace

TEST_SUITE("adapt") {

TEST_CASE("backward_logits with cross-entropy gradients gives what backward gives") {
  const Dataset d = blobs(3, 0.0, 1);
  auto a = small_net(5, 0.0f), b = small_net(5, 0.0f);
  std::vector<int> y(d.y.begin(), d.y.begin() + 16), dom(16, 1);
  a.zero_grad();
  a.forward(d.x.data(), 16, model::Mode::train);
  const double loss = a.backward(y, dom, 0.1);
  b.zero_grad();
  const model::Outputs& o = b.forward(d.x.data(), 16, model::Mode::train);
  std::vector<float> g(16 * k_classes), dd(16 * 2);
  double l2 = model::softmax_cross_entropy({o.gesture_logits.data, g.size()}, k_classes, y, g);
  l2 += 0.1 * model::softmax_cross_entropy({o.domain_logits.data, dd.size()}, 2, dom, dd);
  for (auto& v : dd) v *= 0.1f;
  b.backward_logits(g, dd);
  CHECK(l2 == doctest::Approx(loss).epsilon(1e-12));
  const auto ga = grads_of(a), gb = grads_of(b);
  REQUIRE(ga.size() == gb.size());
  float scale = 0;
  for (auto v : ga) scale = std::max(scale, std::abs(v));
  for (std::size_t i = 0; i < ga.size(); ++i) REQUIRE(std::abs(ga[i] - gb[i]) <= 1e-5f * scale);
}

TEST_CASE("input_gradient_only leaves the parameter gradients as they were") {
  const Dataset d = blobs(3, 0.0, 2);
  auto net = small_net(5, 0.0f);
  std::vector<int> y(d.y.begin(), d.y.begin() + 16);
  net.zero_grad();
  net.forward(d.x.data(), 16, model::Mode::train);
  net.backward(y, {}, 0.0);
  const auto before = grads_of(net);
  const std::vector<float> dinput_full(net.input_gradient().data, net.input_gradient().data + 16 * k_in);
  // Same forward again, same logit gradient, input only: the input gradient is the same and
  // the parameter gradients keep the first backward's values.
  const model::Outputs& o = net.forward(d.x.data(), 16, model::Mode::train);
  std::vector<float> g(16 * k_classes);
  model::softmax_cross_entropy({o.gesture_logits.data, g.size()}, k_classes, y, g);
  net.input_gradient_only(g, {});
  CHECK(grads_of(net) == before);
  for (std::size_t i = 0; i < dinput_full.size(); ++i)
    CHECK(static_cast<double>(net.input_gradient().data[i]) ==
          doctest::Approx(static_cast<double>(dinput_full[i])).epsilon(1e-5).scale(1e-7));
}

TEST_CASE("the KL input gradient VAT follows matches finite differences") {
  const Dataset d = blobs(3, 0.0, 3);
  auto net = small_net(7, 0.0f);
  const std::size_t batch = 12;
  std::vector<float> x(d.x.begin(), d.x.begin() + static_cast<std::ptrdiff_t>(batch * k_in));
  const model::Outputs& o0 = net.forward(x.data(), batch, model::Mode::train);
  std::vector<float> p(o0.probabilities.data, o0.probabilities.data + batch * k_classes);
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = 0.5f * p[i] + 0.5f / static_cast<float>(k_classes);  // p != q
  std::vector<float> g(batch * k_classes);
  const auto kl_at = [&](const std::vector<float>& xx) {
    const model::Outputs& o = net.forward(xx.data(), batch, model::Mode::train);
    return model::kl_divergence(p, {o.gesture_logits.data, g.size()}, k_classes, g);
  };
  kl_at(x);
  net.input_gradient_only(g, {});
  const std::vector<float> analytic(net.input_gradient().data, net.input_gradient().data + x.size());
  const float h = 1e-2f;
  double worst = 0, scale = 0;
  for (auto v : analytic) scale = std::max(scale, static_cast<double>(std::abs(v)));
  for (std::size_t i = 0; i < x.size(); i += 7) {
    auto xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    const double fd = (kl_at(xp) - kl_at(xm)) / (2.0 * static_cast<double>(h));
    worst = std::max(worst, std::abs(fd - static_cast<double>(analytic[i])));
  }
  CHECK(scale > 0);
  CHECK(worst <= 2e-2 * scale + 1e-6);
}

TEST_CASE("vat backward adds gradients, returns a finite smoothness loss and allocates nothing") {
  const Dataset d = blobs(3, 0.0, 4);
  auto net = small_net(9, 0.5f);
  const std::size_t batch = 16;
  net.reserve(batch);
  Vat vat(batch, k_in, k_classes, {}, 11);
  const model::Outputs& o = net.forward(d.x.data(), batch, model::Mode::train);
  std::vector<float> clean(o.probabilities.data, o.probabilities.data + batch * k_classes);
  net.zero_grad();
  net.forward(d.x.data(), batch, model::Mode::train);  // the grad stash is sized on the first call
  vat.backward(net, d.x.data(), batch, clean.data(), 1.0);
  net.zero_grad();
  const long before = model_test_allocations();
  const double loss = vat.backward(net, d.x.data(), batch, clean.data(), 1.0);
  CHECK(model_test_allocations() == before);
  CHECK(std::isfinite(loss));
  CHECK(loss >= 0.0);
  const auto g = grads_of(net);
  CHECK(std::any_of(g.begin(), g.end(), [](float v) { return v != 0.0f; }));
}

TEST_CASE("full-target adabn stores the mean and unbiased variance of the whole target set") {
  const Dataset t = blobs(6, 1.5, 5);
  auto net = small_net(13, 0.5f);
  adabn(net, t);
  // Block 0's batch norm sees x W^T + b, W the effective (weight-normed) weight.
  const std::vector<float> w = net.effective_weight("_network.0.fully_connected_1");
  const auto b = net.get("_network.0.fully_connected_1.bias");
  const auto mean = net.get("_network.0.batch_norm1.running_mean");
  const auto var = net.get("_network.0.batch_norm1.running_var");
  const std::size_t n = t.size(), h = mean.size();
  for (std::size_t j = 0; j < h; ++j) {
    double s = 0, s2 = 0;
    for (std::size_t i = 0; i < n; ++i) {
      double a = b[j];
      for (std::size_t k = 0; k < k_in; ++k) a += static_cast<double>(w[j * k_in + k]) * static_cast<double>(t.example(i)[k]);
      s += a;
      s2 += a * a;
    }
    const double m = s / static_cast<double>(n), v = (s2 - static_cast<double>(n) * m * m) / static_cast<double>(n - 1);
    CHECK(mean[j] == doctest::Approx(m).epsilon(1e-4).scale(1e-4));
    CHECK(var[j] == doctest::Approx(v).epsilon(1e-3));
  }
  CHECK(static_cast<double>(net.dropout()) == doctest::Approx(0.5));   // restored
  CHECK(net.bn_momentum() == doctest::Approx(0.99));
}

// The mean over windows of each feature.
std::vector<double> feature_means(const Examples& e) {
  std::vector<double> m(e.example_size, 0.0);
  for (std::size_t i = 0; i < e.size(); ++i)
    for (std::size_t j = 0; j < e.example_size; ++j) m[j] += static_cast<double>(e.example(i)[j]) / static_cast<double>(e.size());
  return m;
}

TEST_CASE("shifted_source moves every source window by the target's offset from the means of its predicted classes") {
  const Dataset source = blobs(6, 0.0, 1);
  const Dataset session = blobs(6, 1.5, 2);  // the other domain: +1.5 on class 0's features
  // A short session: its first run only, one gesture (class 0), predicted right.
  std::vector<std::size_t> first(40);
  for (std::size_t i = 0; i < first.size(); ++i) first[i] = i;
  const Examples short_session = select(static_cast<const Examples&>(session), first);
  const std::vector<std::int32_t> predicted(first.size(), 0);
  const Examples moved = shifted_source(source, short_session, predicted, k_classes);
  REQUIRE(moved.size() == source.size());
  // The offset, computed here the plain way: the session's mean minus the source's class-0 mean.
  std::vector<std::size_t> class0;
  for (std::size_t i = 0; i < source.size(); ++i)
    if (source.y[i] == 0) class0.push_back(i);
  const std::vector<double> m0 = feature_means(select(static_cast<const Examples&>(source), class0));
  const std::vector<double> ms = feature_means(short_session);
  for (std::size_t i = 0; i < source.size(); ++i)
    for (std::size_t j = 0; j < k_in; ++j)
      CHECK(static_cast<double>(moved.example(i)[j]) ==
            doctest::Approx(static_cast<double>(source.example(i)[j]) + (ms[j] - m0[j])).epsilon(1e-5).scale(1e-5));
  // What it is for: the whole session's mean, which one gesture's windows miss by far.
  const std::vector<double> whole = feature_means(session), got = feature_means(moved);
  for (std::size_t j = 0; j < k_in; ++j) {
    CHECK(std::abs(got[j] - whole[j]) < 0.3);
    if (j % k_classes != 0) CHECK(std::abs(ms[j] - whole[j]) > 0.4);  // class 0 is low on these features
  }
}

TEST_CASE("batch-norm statistics shrunk towards the shifted source start near the whole session's from one gesture") {
  // The session differs from the source by an offset, the change that shifted_source models.
  const Dataset source = blobs(9, 0.0, 1);
  const Dataset session = blobs(9, 1.5, 2);
  auto trained = small_net(13);
  train_supervised(trained, source, quick_fit());
  model::Network::Snapshot calibration;
  trained.snapshot(calibration);
  const std::vector<std::int32_t> classes = predicted_classes(trained, session);
  std::size_t right = 0;
  for (std::size_t i = 0; i < session.size(); ++i) right += classes[i] == session.y[i] ? 1 : 0;
  CHECK(right > session.size() / 2);  // the offset alone leaves most windows recognised
  std::vector<std::size_t> first(40);
  for (std::size_t i = 0; i < first.size(); ++i) first[i] = i;
  const Examples short_session = select(static_cast<const Examples&>(session), first);  // one gesture
  // The means: an offset moves them, not the variances (the short session's variances, one
  // gesture's, are off by as much either way).
  const std::vector<std::string> keys = {"_network.0.batch_norm1.running_mean", "_network.1.batch_norm1.running_mean"};
  auto state = [&](const model::Network& n) {
    std::vector<double> v;
    for (const auto& k : keys)
      for (double x : n.get(k)) v.push_back(x);
    return v;
  };
  auto with = [&](const Examples& target, AdaBnConfig c) {
    trained.restore(calibration);
    adabn(trained, source);  // the calibration's own statistics, exactly
    adabn(trained, target, c);
    return state(trained);
  };
  const std::vector<double> whole = with(session, {});
  AdaBnConfig shrunk;
  shrunk.target_weight = 0.01;  // almost all of it the prior, which is what differs
  const std::vector<double> from_own = with(short_session, shrunk);
  shrunk.shifted_from = &source;
  const std::vector<double> from_shifted = with(short_session, shrunk);
  auto distance = [&](const std::vector<double>& a) {
    double s = 0;
    for (std::size_t j = 0; j < a.size(); ++j) s += (a[j] - whole[j]) * (a[j] - whole[j]);
    return std::sqrt(s);
  };
  CHECK(distance(from_shifted) < 0.3 * distance(from_own));
}

TEST_CASE("shifted_source refuses predictions that do not fit") {
  const Dataset source = blobs(2, 0.0, 1);  // classes 0 and 1 only
  const Examples target = blobs(1, 0.0, 2);
  CHECK_THROWS_AS(shifted_source(source, target, std::vector<std::int32_t>(3, 0), k_classes), Error);
  CHECK_THROWS_AS(shifted_source(source, target, std::vector<std::int32_t>(target.size(), 2), k_classes), Error);
  CHECK_THROWS_AS(shifted_source(source, target, std::vector<std::int32_t>(target.size(), -1), k_classes), Error);
  CHECK_NOTHROW(shifted_source(source, target, std::vector<std::int32_t>(target.size(), 1), k_classes));
}

TEST_CASE("supervised training learns, is deterministic for a seed and differs for another") {
  const Dataset s = blobs(9, 0.0, 6), test = blobs(6, 0.0, 7);
  auto a = small_net(), b = small_net(), c = small_net();
  FitConfig f = quick_fit();
  const FitResult ra = train_supervised(a, s, f);
  train_supervised(b, s, f);
  f.seed = 2;
  train_supervised(c, s, f);
  CHECK(ra.epochs >= 1);
  CHECK(ra.best_epoch >= 0);
  CHECK(evaluate(a, test).accuracy > 0.95);
  CHECK(all_state(a) == all_state(b));
  CHECK(all_state(a) != all_state(c));
}

TEST_CASE("a training epoch allocates nothing per batch") {
  // Setup, validation and best-epoch snapshots allocate; batches must not. Three times the data
  // (81 instead of 27 batches an epoch, 108 more over 2 epochs) must not cost more allocations.
  const auto allocations = [&](std::size_t runs) {
    const Dataset s = blobs(runs, 0.0, 8);
    auto net = small_net();
    FitConfig f = quick_fit(16);
    f.max_epochs = 2;
    f.patience = 100;
    f.validation_fraction = 0.1;
    const long before = model_test_allocations();
    train_supervised(net, s, f);
    return model_test_allocations() - before;
  };
  const long small = allocations(12), large = allocations(36);
  CHECK(large - small < 10);
}

TEST_CASE("adam resumes from a saved state exactly where it left off") {
  const Dataset s = blobs(3, 0.0, 9);
  std::vector<int> y(s.y.begin(), s.y.begin() + 16);
  auto a = small_net(21, 0.0f), b = small_net(21, 0.0f);
  model::Adam oa(a, {}), ob(b, {});
  const auto step = [&](model::Network& n, model::Adam& o) {
    o.zero_grad();
    n.forward(s.x.data(), 16, model::Mode::train);
    n.backward(y, {}, 0.0);
    o.step();
  };
  step(a, oa);
  step(b, ob);
  model::Adam oc(b, {});  // a fresh optimiser over b, given a's state
  oc.set_state(oa.state());
  step(a, oa);
  step(b, oc);
  CHECK(all_state(a) == all_state(b));
  model::AdamState bad = oa.state();
  bad.m.pop_back();
  CHECK_THROWS_AS(oc.set_state(bad), Error);
}

TEST_CASE("every adaptation method improves on no adaptation under a domain shift") {
  const Dataset source = blobs(9, 0.0, 10), target = blobs(9, 2.5, 11, 0.7), test = blobs(6, 2.5, 12, 0.7);
  auto base = small_net(31);
  train_supervised(base, source, quick_fit());
  const double none = evaluate(base, test).accuracy;
  const auto copy = [&] {
    auto n = small_net(31);
    n.restore([&] {
      model::Network::Snapshot s;
      base.snapshot(s);
      return s;
    }());
    return n;
  };
  CHECK(none < 0.9);  // the shift hurts
  auto n1 = copy();
  adabn(n1, target);
  CHECK(evaluate(n1, test).accuracy > none);
  auto n2 = copy();
  AdaBnConfig last;
  last.mode = AdaBnMode::last_batch;
  last.batch = 32;
  adabn(n2, target, last);
  CHECK(evaluate(n2, test).accuracy > none);
  auto n3 = copy();
  DannConfig dc;
  dc.fit = quick_fit();
  dann(n3, source, target, dc);
  CHECK(evaluate(n3, test).accuracy > none);
  auto n4 = copy();
  ScadannConfig sc;
  sc.dann.fit = quick_fit();
  sc.fit = quick_fit();
  const ScadannResult r = scadann(n4, source, target, {}, sc);
  CHECK(r.pseudo_labelled.size() > 0);
  CHECK(r.pseudo_labels.size() == target.size());
  CHECK(evaluate(n4, test).accuracy > none);
  // VADA, DIRT-T and MV run to a finite model here; their benefit is measured on real data.
  auto n5 = copy();
  VadaConfig vc;
  vc.fit = quick_fit();
  const FitResult rv = vada(n5, source, target, vc);
  CHECK(rv.best_epoch >= 0);
  DirtTConfig tc;
  tc.fit = quick_fit();
  const FitResult rt = dirt_t(n5, target, tc);
  CHECK(std::isfinite(rt.best_val));
  auto n6 = copy();
  MvConfig mc;
  mc.fit = quick_fit();
  std::vector<std::int32_t> votes;
  mv(n6, source, target, mc, &votes);
  CHECK(votes.size() == target.size());
  for (const auto& v : all_state(n6)) REQUIRE(std::isfinite(v));
}

TEST_CASE("bad training data is refused with the window and what is wrong") {
  Dataset s = blobs(3, 0.0, 13);
  auto net = small_net();
  s.y[5] = 7;
  CHECK_THROWS_WITH_AS(train_supervised(net, s, quick_fit()), doctest::Contains("window 5 has label 7"), Error);
  s.y[5] = 0;
  s.x[3 * k_in] = std::nanf("");
  CHECK_THROWS_WITH_AS(train_supervised(net, s, quick_fit()), doctest::Contains("window 3 holds a non-finite"), Error);
}

TEST_CASE("myoflow adapt reads no target label: scrambled target labels give the same model") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / fmt::format("myoflow-label-leak-{}", ::getpid());
  fs::remove_all(dir);
  const Dataset source = blobs(9, 0.0, 14), target = blobs(9, 1.0, 15);
  const auto write = [&](const fs::path& where, const Dataset& d, const std::vector<std::int32_t>& labels) {
    fs::create_directories(where);
    runtime::write_npy((where / "tsd.npy").string(), {d.size(), k_in}, d.x.data());
    runtime::write_npy((where / "labels.npy").string(), {d.size()}, labels.data());
    std::vector<std::int32_t> windows;
    for (std::size_t i = 0; i < d.size(); ++i) windows.insert(windows.end(), {0, d.recording[i], 0, 0});
    runtime::write_npy((where / "windows.npy").string(), {d.size(), 4}, windows.data());
  };
  std::vector<std::int32_t> scrambled = target.y;
  std::mt19937_64 rng(3);
  std::shuffle(scrambled.begin(), scrambled.end(), rng);
  for (auto& v : scrambled) v = (v + 1) % static_cast<std::int32_t>(k_classes);
  write(dir / "source", source, source.y);
  write(dir / "target", target, target.y);
  write(dir / "target-scrambled", target, scrambled);
  const std::string tool = runtime::executable_dir() + "/myoflow";
  const auto run = [&](const std::string& args) {
    const std::string cmd = fmt::format("{} {} --quiet > {}/log.txt 2>&1", tool, args, dir.string());
    REQUIRE_MESSAGE(std::system(cmd.c_str()) == 0, cmd);
  };
  run(fmt::format("train --source {0}/source --arch tsd-dnn --max-epochs 8 --out {0}/m.myom", dir.string()));
  for (const char* method : {"scadann", "mv", "dann", "adabn"}) {
    for (const char* t : {"target", "target-scrambled"})
      run(fmt::format("adapt --model {0}/m.myom --source {0}/source --target {0}/{1} --method {2} --max-epochs 4 "
                      "--out {0}/{1}-{2}.myom --pseudo-out {0}/{1}-{2}.npy",
                      dir.string(), t, method));
    const auto a = model::load(dir / fmt::format("target-{}.myom", method));
    const auto b = model::load(dir / fmt::format("target-scrambled-{}.myom", method));
    REQUIRE(a.tensors.size() == b.tensors.size());
    for (std::size_t i = 0; i < a.tensors.size(); ++i) {
      INFO(method, " ", a.tensors[i].name);
      CHECK(a.tensors[i].values == b.tensors[i].values);
    }
  }
  fs::remove_all(dir);
}

}  // TEST_SUITE
