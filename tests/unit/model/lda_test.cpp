#include "myoflow/model/lda.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "myoflow/runtime/error.hpp"
#include "myoflow/runtime/npy.hpp"

using namespace myoflow;
using namespace myoflow::model;

namespace {

// tests/data/lda/ was written by tests/data/lda/make_expected.py (scikit-learn 1.2.1, see its README.md).
runtime::NpyArray lda_data(const std::string& name) {
  return runtime::read_npy(std::string(MYOFLOW_SOURCE_DIR) + "/tests/data/lda/" + name);
}

Eigen::MatrixXd matrix(const runtime::NpyArray& a) {
  REQUIRE(a.shape.size() == 2);
  const auto rows = static_cast<Eigen::Index>(a.shape[0]), cols = static_cast<Eigen::Index>(a.shape[1]);
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(a.values.data(), rows, cols);
}

std::vector<std::int32_t> labels(const runtime::NpyArray& a) {
  REQUIRE(a.shape.size() == 1);
  return {a.values.begin(), a.values.end()};  // int32 values, exact in double
}

// max |a - b| / max |b|: the error relative to the tensor's scale.
double rel_max_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  REQUIRE(a.rows() == b.rows());
  REQUIRE(a.cols() == b.cols());
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

struct Split {
  Eigen::MatrixXd train_X, test_X;
  std::vector<std::int32_t> train_y, test_y;
};

const Split& htd() {
  static const Split s{matrix(lda_data("train_X.npy")), matrix(lda_data("test_X.npy")), labels(lda_data("train_y.npy")),
                       labels(lda_data("test_y.npy"))};
  return s;
}

// Rows of X whose label is at most max_label, and their labels.
Split two_classes(const Split& s) {
  Split out;
  auto pick = [](const Eigen::MatrixXd& X, const std::vector<std::int32_t>& y, Eigen::MatrixXd& X_out,
                 std::vector<std::int32_t>& y_out) {
    std::vector<Eigen::Index> rows;
    for (std::size_t i = 0; i < y.size(); ++i)
      if (y[i] <= 1) rows.push_back(static_cast<Eigen::Index>(i));
    X_out.resize(static_cast<Eigen::Index>(rows.size()), X.cols());
    for (std::size_t i = 0; i < rows.size(); ++i) {
      X_out.row(static_cast<Eigen::Index>(i)) = X.row(rows[i]);
      y_out.push_back(y[static_cast<std::size_t>(rows[i])]);
    }
  };
  pick(s.train_X, s.train_y, out.train_X, out.train_y);
  pick(s.test_X, s.test_y, out.test_X, out.test_y);
  return out;
}

std::size_t mismatches(const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b) {
  REQUIRE(a.size() == b.size());
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) n += a[i] != b[i] ? 1 : 0;
  return n;
}

// Two Gaussian blobs in d dimensions, means 0 and 4 on feature 0, unit variance.
Split blobs(Eigen::Index d, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Split s;
  for (auto* part : {&s.train_X, &s.test_X}) {
    auto& y = part == &s.train_X ? s.train_y : s.test_y;
    part->resize(200, d);
    for (Eigen::Index i = 0; i < 200; ++i) {
      const std::int32_t k = static_cast<std::int32_t>(i % 2);
      for (Eigen::Index j = 0; j < d; ++j) (*part)(i, j) = g(rng) + (j == 0 ? 4.0 * k : 0.0);
      y.push_back(k);
    }
  }
  return s;
}

}  // namespace

TEST_SUITE("model.lda") {

TEST_CASE("11-class HTD LDA equals scikit-learn: every one of 1979 test predictions, coef to 1e-9, probabilities to 1e-9") {
  const Split& s = htd();
  REQUIRE(s.train_X.rows() == 2144);
  REQUIRE(s.train_X.cols() == 40);
  const Lda lda = Lda::fit(s.train_X, s.train_y);
  CHECK(lda.n_classes() == 11);
  CHECK(lda.n_features() == 40);
  CHECK(lda.within_rank() == 40);

  const double coef_err = rel_max_diff(lda.coef(), matrix(lda_data("expected_coef.npy")));
  const auto expected_intercept = lda_data("expected_intercept.npy");
  const Eigen::VectorXd ei = Eigen::Map<const Eigen::VectorXd>(expected_intercept.values.data(),
                                                               static_cast<Eigen::Index>(expected_intercept.size()));
  const double intercept_err = rel_max_diff(lda.intercept(), ei);
  const auto pred = lda.predict(s.test_X);
  const double proba_err = (lda.predict_proba(s.test_X) - matrix(lda_data("expected_proba.npy"))).cwiseAbs().maxCoeff();
  MESSAGE("vs scikit-learn: coef rel. max diff ", coef_err, ", intercept ", intercept_err, ", probability max |diff| ", proba_err);
  CHECK(coef_err < 1e-9);
  CHECK(intercept_err < 1e-9);
  CHECK(proba_err < 1e-9);
  CHECK(mismatches(pred, labels(lda_data("expected_predictions.npy"))) == 0);

  // Not a sklearn property but a sanity check of the data: 3DC HTD LDA is well above chance (1/11).
  CHECK(static_cast<double>(s.test_y.size() - mismatches(pred, s.test_y)) / static_cast<double>(s.test_y.size()) > 0.8);
}

TEST_CASE("two-class LDA equals scikit-learn's binary form: one coef row, P(1) = expit(score), all predictions") {
  const Split b = two_classes(htd());
  const Lda lda = Lda::fit(b.train_X, b.train_y);
  REQUIRE(lda.coef().rows() == 1);
  REQUIRE(lda.intercept().size() == 1);
  const double coef_err = rel_max_diff(lda.coef(), matrix(lda_data("expected_binary_coef.npy")));
  const double intercept_err = std::abs(lda.intercept()(0) - lda_data("expected_binary_intercept.npy").values[0]) /
                               std::abs(lda_data("expected_binary_intercept.npy").values[0]);
  const double proba_err =
      (lda.predict_proba(b.test_X) - matrix(lda_data("expected_binary_proba.npy"))).cwiseAbs().maxCoeff();
  MESSAGE("binary vs scikit-learn: coef rel. max diff ", coef_err, ", intercept ", intercept_err, ", probability ", proba_err);
  CHECK(coef_err < 1e-9);
  CHECK(intercept_err < 1e-9);
  CHECK(proba_err < 1e-9);
  CHECK(mismatches(lda.predict(b.test_X), labels(lda_data("expected_binary_predictions.npy"))) == 0);
  CHECK(lda.decision_function(b.test_X).cols() == 1);
}

TEST_CASE("predict_one on float features gives predict's class and its probabilities to 1e-6") {
  const Split& s = htd();
  for (const Split& data : {s, two_classes(s)}) {
    const Lda lda = Lda::fit(data.train_X, data.train_y);
    const auto pred = lda.predict(data.test_X);
    const Eigen::MatrixXd proba = lda.predict_proba(data.test_X);
    std::vector<float> x(40), p(lda.n_classes());
    double worst = 0;
    for (Eigen::Index i = 0; i < data.test_X.rows(); ++i) {
      for (Eigen::Index j = 0; j < 40; ++j) x[static_cast<std::size_t>(j)] = static_cast<float>(data.test_X(i, j));
      REQUIRE(lda.predict_one(x, p) == pred[static_cast<std::size_t>(i)]);
      for (std::size_t k = 0; k < p.size(); ++k)
        worst = std::max(worst, std::abs(static_cast<double>(p[k]) - proba(i, static_cast<Eigen::Index>(k))));
    }
    CHECK(worst < 1e-6);
  }
}

TEST_CASE("predict_one returns -1 and leaves proba alone for a wrong length, a short proba or a NaN") {
  const Lda lda = Lda::fit(htd().train_X, htd().train_y);
  std::vector<float> x(40, 1.0f), p(11, -7.0f);
  CHECK(lda.predict_one(std::span<const float>(x).first(39), p) == -1);
  CHECK(lda.predict_one(x, std::span<float>(p).first(10)) == -1);
  x[3] = std::numeric_limits<float>::quiet_NaN();
  CHECK(lda.predict_one(x, p) == -1);
  x[3] = std::numeric_limits<float>::infinity();
  CHECK(lda.predict_one(x, p) == -1);
  for (const float v : p) CHECK(v == -7.0f);
}

TEST_CASE("two unit-variance blobs 4 sd apart are separated with at least 95 percent accuracy") {
  const Split s = blobs(5, 7);
  const Lda lda = Lda::fit(s.train_X, s.train_y);
  const auto pred = lda.predict(s.test_X);
  CHECK(static_cast<double>(pred.size() - mismatches(pred, s.test_y)) / static_cast<double>(pred.size()) >= 0.95);
  // The discriminant is along feature 0: its weight dominates the noise features'.
  for (Eigen::Index j = 1; j < 5; ++j) CHECK(std::abs(lda.coef()(0, j)) < 0.25 * std::abs(lda.coef()(0, 0)));
  const Eigen::MatrixXd p = lda.predict_proba(s.test_X);
  CHECK((p.rowwise().sum().array() - 1.0).abs().maxCoeff() < 1e-12);
}

TEST_CASE("a duplicated and a constant feature lose one rank each and change no prediction") {
  const Split& s = htd();
  auto widen = [](const Eigen::MatrixXd& X) {
    Eigen::MatrixXd W(X.rows(), X.cols() + 2);
    W << X, X.col(5), Eigen::VectorXd::Constant(X.rows(), 3.0);
    return W;
  };
  const Lda plain = Lda::fit(s.train_X, s.train_y);
  const Lda wide = Lda::fit(widen(s.train_X), s.train_y);
  CHECK(wide.within_rank() == 40);
  CHECK(mismatches(wide.predict(widen(s.test_X)), plain.predict(s.test_X)) == 0);
  CHECK((wide.predict_proba(widen(s.test_X)) - plain.predict_proba(s.test_X)).cwiseAbs().maxCoeff() < 1e-6);
}

TEST_CASE("fit refuses NaN or Inf, a class without samples, mismatched sizes, one class and too few samples") {
  const Split s = blobs(3, 1);
  auto refuses = [](auto&& f, const std::string& words) {
    try {
      f();
      FAIL("no error; expected one saying: " << words);
    } catch (const Error& e) {
      CHECK_MESSAGE(std::string(e.what()).find(words) != std::string::npos, e.what());
      CHECK(e.code() == Exit::data);
    }
  };
  Eigen::MatrixXd bad = s.train_X;
  bad(17, 2) = std::numeric_limits<double>::quiet_NaN();
  refuses([&] { Lda::fit(bad, s.train_y); }, "row 17, column 2");
  bad(17, 2) = std::numeric_limits<double>::infinity();
  refuses([&] { Lda::fit(bad, s.train_y); }, "inf at row 17");
  refuses([&] { Lda::fit(s.train_X, s.train_y, 3); }, "class 2 of 3 has no sample");
  std::vector<std::int32_t> gap = s.train_y;
  for (auto& v : gap) v = v == 1 ? 2 : 0;  // classes 0 and 2 only
  refuses([&] { Lda::fit(s.train_X, gap); }, "class 1 of 3 has no sample");
  refuses([&] { Lda::fit(s.train_X, std::span(s.train_y).first(199)); }, "200 rows but y has 199");
  refuses([&] { Lda::fit(s.train_X, s.train_y, 1); }, "out of range");
  refuses([&] { Lda::fit(s.train_X, std::vector<std::int32_t>(200, 0)); }, "at least 2");
  refuses([&] { Lda::fit(s.train_X.topRows(2), std::vector<std::int32_t>{0, 1}); }, "more than the number of classes");
  std::vector<std::int32_t> negative = s.train_y;
  negative[4] = -1;
  refuses([&] { Lda::fit(s.train_X, negative); }, "negative");
  refuses([&] { Lda::fit(Eigen::MatrixXd::Ones(200, 3), s.train_y); }, "no within-class variance");

  const Lda lda = Lda::fit(s.train_X, s.train_y);
  refuses([&] { lda.predict(s.test_X.leftCols(2)); }, "2 values per window, this model takes 3");
  refuses([&] { lda.predict_proba(Eigen::MatrixXd::Zero(1, 4)); }, "4 values per window");
  Eigen::MatrixXd nan_row = s.test_X.topRows(3);
  nan_row(1, 0) = std::numeric_limits<double>::quiet_NaN();
  refuses([&] { lda.decision_function(nan_row); }, "row 1, column 0");
}

TEST_CASE("an LDA through a float32 model file keeps all 1979 predictions and its probabilities to 1e-5") {
  const Split& s = htd();
  const Lda lda = Lda::fit(s.train_X, s.train_y);
  ModelMeta meta;
  meta.feature_set = "htd";
  meta.window_ms = 150;
  meta.hop_ms = 50;
  meta.n_channels = 10;
  meta.sample_rate_hz = 1000;
  meta.training_data = "bundled 3DC participant 1, train split, cycles 0 and 1";
  meta.model_version = 3;
  const ModelFile file = lda.to_model_file(meta);
  CHECK(file.meta.architecture == "lda");
  CHECK(file.meta.n_classes() == 11);
  CHECK(file.parameter_count() == 11 * 40 + 11 + 11 + 11 * 40 + 11);

  const Lda back = Lda::from_model_file(parse(serialize(file), "lda round trip"));
  CHECK(back.n_classes() == 11);
  CHECK(back.n_features() == 40);
  CHECK(rel_max_diff(back.coef(), lda.coef()) < 1e-7);        // float32 rounding only
  CHECK(rel_max_diff(back.means(), lda.means()) < 1e-7);
  CHECK((back.priors() - lda.priors()).cwiseAbs().maxCoeff() < 1e-7);
  const std::size_t flips = mismatches(back.predict(s.test_X), lda.predict(s.test_X));
  const double proba_err = (back.predict_proba(s.test_X) - lda.predict_proba(s.test_X)).cwiseAbs().maxCoeff();
  MESSAGE("float32 model file: ", flips, " of 1979 predictions differ, probability max |diff| ", proba_err);
  CHECK(flips == 0);  // the smallest top-2 decision gap on this test set is 0.013 (README.md)
  CHECK(proba_err < 1e-5);

  const Lda binary = Lda::fit(two_classes(s).train_X, two_classes(s).train_y);
  const Lda binary_back = Lda::from_model_file(parse(serialize(binary.to_model_file({})), "binary"));
  CHECK(binary_back.coef().rows() == 1);
  CHECK(mismatches(binary_back.predict(two_classes(s).test_X), binary.predict(two_classes(s).test_X)) == 0);
}

TEST_CASE("from_model_file refuses another architecture, shapes that do not fit and bad classes or priors") {
  const Split s = blobs(3, 2);
  const Lda lda = Lda::fit(s.train_X, s.train_y);
  const ModelFile good = lda.to_model_file({});
  auto refuses = [](const ModelFile& f, const std::string& words) {
    try {
      Lda::from_model_file(f);
      FAIL("no error; expected one saying: " << words);
    } catch (const Error& e) {
      CHECK_MESSAGE(std::string(e.what()).find(words) != std::string::npos, e.what());
    }
  };
  ModelFile f = good;
  f.origin = "models/x.myom";
  f.meta.architecture = "tsd-dnn";
  refuses(f, "models/x.myom: architecture 'tsd-dnn' is not an LDA");
  f = good;
  f.meta.class_names.push_back("2");  // three classes in the metadata, a binary coef in the tensors
  refuses(f, "tensor 'coef' has shape [1, 3], expected [3, 3]");
  f = good;
  f.tensors[3].shape = {2, 2};  // means
  f.tensors[3].values.resize(4);
  refuses(f, "tensor 'means' has shape [2, 2], expected [2, 3]");
  f = good;
  f.tensors.erase(f.tensors.begin() + 4);
  refuses(f, "no tensor 'priors'");
  f = good;
  f.tensors[2].values[1] = 5.0f;
  refuses(f, "'classes' holds 5 at index 1");
  f = good;
  f.tensors[4].values = {0.5f, 0.0f};
  refuses(f, "prior of class 1 is 0");
  f = good;
  f.tensors[4].values = {0.5f, 0.6f};
  refuses(f, "priors sum to");
  ModelMeta three;
  three.class_names = {"a", "b", "c"};
  CHECK_THROWS_AS(lda.to_model_file(three), Error);
}

}  // TEST_SUITE
