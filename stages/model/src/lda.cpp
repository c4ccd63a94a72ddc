// LDA, scikit-learn's svd solver: the steps and their sklearn counterparts are in lda.hpp.

#include "myoflow/model/lda.hpp"

#include <cmath>
#include <string>

#include <fmt/format.h>

#include "myoflow/runtime/error.hpp"

namespace myoflow::model {

namespace {

// First non-finite entry of X, as "row r, column c", or empty.
std::string first_non_finite(const Eigen::Ref<const Eigen::MatrixXd>& X) {
  for (Eigen::Index c = 0; c < X.cols(); ++c)
    for (Eigen::Index r = 0; r < X.rows(); ++r)
      if (!std::isfinite(X(r, c))) return fmt::format("{} at row {}, column {}", X(r, c), r, c);
  return {};
}

Eigen::Index count_above(const Eigen::VectorXd& s, double threshold) {
  Eigen::Index n = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i) n += s(i) > threshold ? 1 : 0;
  return n;
}

NamedTensor to_tensor(std::string name, const Eigen::MatrixXd& m) {
  NamedTensor t{std::move(name), {static_cast<std::uint32_t>(m.rows()), static_cast<std::uint32_t>(m.cols())}, {}};
  t.values.reserve(static_cast<std::size_t>(m.size()));
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) t.values.push_back(static_cast<float>(m(r, c)));
  return t;
}

NamedTensor to_tensor(std::string name, const Eigen::VectorXd& v) {
  NamedTensor t{std::move(name), {static_cast<std::uint32_t>(v.size())}, {}};
  for (Eigen::Index i = 0; i < v.size(); ++i) t.values.push_back(static_cast<float>(v(i)));
  return t;
}

}  // namespace

Lda Lda::fit(const Eigen::Ref<const Eigen::MatrixXd>& X, std::span<const std::int32_t> y, std::size_t n_classes,
             const LdaConfig& config) {
  const Eigen::Index n = X.rows();
  const Eigen::Index d = X.cols();
  if (static_cast<std::size_t>(n) != y.size())
    throw Error(Exit::data, "LDA fit: X has {} rows but y has {} labels; give one label per row", n, y.size());
  if (d == 0) throw Error(Exit::data, "LDA fit: X has no columns (features)");
  if (const auto bad = first_non_finite(X); !bad.empty())
    throw Error(Exit::data, "LDA fit: X holds {}; remove or repair non-finite features before training", bad);
  if (!(config.tol >= 0.0) || !std::isfinite(config.tol)) throw Error(Exit::usage, "LDA fit: tol {} must be finite and >= 0", config.tol);

  std::int32_t max_label = -1;
  for (std::size_t i = 0; i < y.size(); ++i) {
    if (y[i] < 0) throw Error(Exit::data, "LDA fit: label {} of row {} is negative; classes are 0..K-1", y[i], i);
    max_label = std::max(max_label, y[i]);
  }
  const std::size_t k_classes = n_classes != 0 ? n_classes : static_cast<std::size_t>(max_label + 1);
  if (max_label >= 0 && static_cast<std::size_t>(max_label) >= k_classes)
    throw Error(Exit::data, "LDA fit: label {} is out of range for {} classes (0..{})", max_label, k_classes, k_classes - 1);
  if (k_classes < 2) throw Error(Exit::data, "LDA fit: {} class(es); an LDA separates at least 2", k_classes);
  const auto K = static_cast<Eigen::Index>(k_classes);
  if (n <= K)
    throw Error(Exit::data, "LDA fit: {} samples for {} classes; the number of samples must be more than the number of classes", n, K);

  Lda lda;
  // Class means, summed in sample order as sklearn's np.add.at, then divided by the counts.
  Eigen::VectorXd count = Eigen::VectorXd::Zero(K);
  lda.means_ = Eigen::MatrixXd::Zero(K, d);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<Eigen::Index>(y[static_cast<std::size_t>(i)]);
    lda.means_.row(k) += X.row(i);
    count(k) += 1.0;
  }
  for (Eigen::Index k = 0; k < K; ++k)
    if (count(k) == 0.0)
      throw Error(Exit::data, "LDA fit: class {} of {} has no sample; give every class training windows or fewer classes", k, K);
  lda.means_.array().colwise() /= count.array();
  lda.priors_ = count / static_cast<double>(n);
  const Eigen::RowVectorXd xbar = lda.priors_.transpose() * lda.means_;  // (d)

  // 1) Within-class centred data, scaled by each feature's within-class std (numpy's std:
  //    population, about the column mean).
  Eigen::MatrixXd Xc(n, d);  // (n x d)
  for (Eigen::Index i = 0; i < n; ++i) Xc.row(i) = X.row(i) - lda.means_.row(y[static_cast<std::size_t>(i)]);
  Eigen::RowVectorXd std_dev(d);
  for (Eigen::Index j = 0; j < d; ++j) {
    const double mean = Xc.col(j).mean();
    const double s = std::sqrt((Xc.col(j).array() - mean).square().sum() / static_cast<double>(n));
    std_dev(j) = s == 0.0 ? 1.0 : s;
  }
  const double sqrt_fac = std::sqrt(1.0 / static_cast<double>(n - K));
  for (Eigen::Index j = 0; j < d; ++j) Xc.col(j) = sqrt_fac * (Xc.col(j) / std_dev(j));

  // 2) SVD of the scaled within-class data; keep singular values above tol.
  const Eigen::JacobiSVD<Eigen::MatrixXd> within(Xc, Eigen::ComputeThinV);
  const Eigen::VectorXd& S = within.singularValues();
  const Eigen::Index rank = count_above(S, config.tol);
  if (rank == 0)
    throw Error(Exit::data, "LDA fit: the {} features have no within-class variance above tol {} (constant features?)", d, config.tol);
  lda.within_rank_ = static_cast<std::size_t>(rank);
  Eigen::MatrixXd W = within.matrixV().leftCols(rank);  // (d x rank): V' 1/S, per feature 1/std
  for (Eigen::Index j = 0; j < d; ++j) W.row(j) /= std_dev(j);
  for (Eigen::Index r = 0; r < rank; ++r) W.col(r) /= S(r);

  // 3) Between-class: SVD of the prior-weighted, centred class means in the whitened space.
  const double fac = 1.0 / static_cast<double>(K - 1);
  const Eigen::MatrixXd centred_means = lda.means_.rowwise() - xbar;  // (K x d)
  Eigen::MatrixXd B = centred_means * W;                               // (K x rank)
  for (Eigen::Index k = 0; k < K; ++k) B.row(k) *= std::sqrt(static_cast<double>(n) * lda.priors_(k) * fac);
  const Eigen::JacobiSVD<Eigen::MatrixXd> between(B, Eigen::ComputeThinV);
  const Eigen::VectorXd& S2 = between.singularValues();
  const Eigen::Index rank2 = count_above(S2, config.tol * S2(0));
  const Eigen::MatrixXd scalings = W * between.matrixV().leftCols(rank2);  // (d x rank2)

  const Eigen::MatrixXd c = centred_means * scalings;  // (K x rank2)
  Eigen::VectorXd intercept(K);
  for (Eigen::Index k = 0; k < K; ++k) intercept(k) = -0.5 * c.row(k).squaredNorm() + std::log(lda.priors_(k));
  Eigen::MatrixXd coef = c * scalings.transpose();  // (K x d)
  intercept -= coef * xbar.transpose();

  if (K == 2) {  // sklearn's binary form: the score of class 1 against class 0
    lda.coef_ = coef.row(1) - coef.row(0);
    lda.intercept_ = Eigen::VectorXd::Constant(1, intercept(1) - intercept(0));
  } else {
    lda.coef_ = std::move(coef);
    lda.intercept_ = std::move(intercept);
  }
  return lda;
}

Eigen::MatrixXd Lda::scores(const Eigen::Ref<const Eigen::MatrixXd>& X, const char* what) const {
  if (X.cols() != coef_.cols())
    throw Error(Exit::data, "LDA {}: the features have {} values per window, this model takes {}", what, X.cols(), coef_.cols());
  if (const auto bad = first_non_finite(X); !bad.empty()) throw Error(Exit::data, "LDA {}: the features hold {}", what, bad);
  Eigen::MatrixXd s(X.rows(), coef_.rows());  // (n x K')
  s.noalias() = X * coef_.transpose();
  s.rowwise() += intercept_.transpose();
  return s;
}

Eigen::MatrixXd Lda::decision_function(const Eigen::Ref<const Eigen::MatrixXd>& X) const {
  return scores(X, "decision_function");
}

Eigen::MatrixXd Lda::predict_proba(const Eigen::Ref<const Eigen::MatrixXd>& X) const {
  const Eigen::MatrixXd s = scores(X, "predict_proba");
  const auto K = static_cast<Eigen::Index>(n_classes());
  Eigen::MatrixXd proba(X.rows(), K);  // (n x K)
  if (K == 2) {  // scipy's expit, then 1 - p, as sklearn
    for (Eigen::Index i = 0; i < X.rows(); ++i) {
      const double p = 1.0 / (1.0 + std::exp(-s(i, 0)));
      proba(i, 0) = 1.0 - p;
      proba(i, 1) = p;
    }
    return proba;
  }
  for (Eigen::Index i = 0; i < X.rows(); ++i) {  // sklearn's softmax: subtract the row max first
    const double top = s.row(i).maxCoeff();
    proba.row(i) = (s.row(i).array() - top).exp();
    proba.row(i) /= proba.row(i).sum();
  }
  return proba;
}

std::vector<std::int32_t> Lda::predict(const Eigen::Ref<const Eigen::MatrixXd>& X) const {
  const Eigen::MatrixXd s = scores(X, "predict");
  std::vector<std::int32_t> out(static_cast<std::size_t>(X.rows()));
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    Eigen::Index best = 0;
    if (s.cols() == 1) {
      best = s(i, 0) > 0.0 ? 1 : 0;
    } else {
      for (Eigen::Index k = 1; k < s.cols(); ++k)
        if (s(i, k) > s(i, best)) best = k;  // first maximum, as numpy's argmax
    }
    out[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(best);
  }
  return out;
}

std::int32_t Lda::predict_one(std::span<const float> features, std::span<float> proba) const noexcept {
  const auto d = static_cast<Eigen::Index>(coef_.cols());
  const std::size_t K = n_classes();
  if (features.size() != static_cast<std::size_t>(d) || proba.size() < K) return -1;
  for (const float v : features)
    if (!std::isfinite(v)) return -1;
  auto score = [&](Eigen::Index k) {
    double s = intercept_(k);
    for (Eigen::Index j = 0; j < d; ++j) s += coef_(k, j) * static_cast<double>(features[static_cast<std::size_t>(j)]);
    return s;
  };
  if (K == 2) {
    const double s = score(0);
    const double p = 1.0 / (1.0 + std::exp(-s));
    proba[0] = static_cast<float>(1.0 - p);
    proba[1] = static_cast<float>(p);
    return s > 0.0 ? 1 : 0;
  }
  // Scores are recomputed per pass rather than kept: no scratch, no allocation (K x d is small).
  Eigen::Index best = 0;
  double top = score(0);
  for (Eigen::Index k = 1; k < static_cast<Eigen::Index>(K); ++k)
    if (const double s = score(k); s > top) {
      top = s;
      best = k;
    }
  double sum = 0.0;
  for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(K); ++k) sum += std::exp(score(k) - top);
  for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(K); ++k)
    proba[static_cast<std::size_t>(k)] = static_cast<float>(std::exp(score(k) - top) / sum);
  return static_cast<std::int32_t>(best);
}

std::vector<NamedTensor> Lda::tensors() const {
  std::vector<NamedTensor> t;
  t.push_back(to_tensor("coef", coef_));
  t.push_back(to_tensor("intercept", intercept_));
  t.push_back(to_tensor("classes", Eigen::VectorXd::LinSpaced(means_.rows(), 0.0, static_cast<double>(means_.rows() - 1)).eval()));
  t.push_back(to_tensor("means", means_));
  t.push_back(to_tensor("priors", priors_));
  return t;
}

ModelFile Lda::to_model_file(ModelMeta meta) const {
  if (meta.class_names.empty())
    for (std::size_t k = 0; k < n_classes(); ++k) meta.class_names.push_back(fmt::format("{}", k));
  if (meta.class_names.size() != n_classes())
    throw Error(Exit::data, "LDA model file: the metadata names {} classes, the model has {}", meta.class_names.size(), n_classes());
  meta.architecture = std::string(lda_architecture);
  return ModelFile{std::move(meta), tensors(), {}};
}

Lda Lda::from_model_file(const ModelFile& model) {
  const std::string_view origin = model.origin.empty() ? std::string_view("model") : std::string_view(model.origin);
  if (model.meta.architecture != lda_architecture)
    throw Error(Exit::data, "{}: architecture '{}' is not an LDA ('{}')", origin, model.meta.architecture, lda_architecture);
  const auto K = static_cast<std::uint32_t>(model.meta.n_classes());
  if (K < 2) throw Error(Exit::data, "{}: an LDA model needs at least 2 classes, the metadata names {}", origin, K);
  const std::uint32_t k_rows = K == 2 ? 1 : K;
  const NamedTensor* coef = model.find("coef");
  if (coef == nullptr || coef->shape.size() != 2 || coef->shape[1] == 0)
    throw Error(Exit::data, "{}: the LDA model has no tensor 'coef' of shape [{}, n_features]; re-export the model", origin, k_rows);
  const std::uint32_t d = coef->shape[1];
  model.tensor("coef", {k_rows, d});
  const NamedTensor& intercept = model.tensor("intercept", {k_rows});
  const NamedTensor& classes = model.tensor("classes", {K});
  const NamedTensor& means = model.tensor("means", {K, d});
  const NamedTensor& priors = model.tensor("priors", {K});
  double prior_sum = 0.0;
  for (std::uint32_t k = 0; k < K; ++k) {
    if (classes.values[k] != static_cast<float>(k))
      throw Error(Exit::data, "{}: LDA tensor 'classes' holds {} at index {}; an LDA's classes are 0..{}", origin, classes.values[k], k, K - 1);
    if (!(priors.values[k] > 0.0f))
      throw Error(Exit::data, "{}: LDA prior of class {} is {}; priors must be positive", origin, k, priors.values[k]);
    prior_sum += static_cast<double>(priors.values[k]);
  }
  if (std::abs(prior_sum - 1.0) > 1e-5) throw Error(Exit::data, "{}: LDA priors sum to {}, not 1", origin, prior_sum);

  Lda lda;
  lda.coef_.resize(k_rows, d);
  lda.intercept_.resize(k_rows);
  for (std::uint32_t k = 0; k < k_rows; ++k) {
    for (std::uint32_t j = 0; j < d; ++j) lda.coef_(k, j) = static_cast<double>(coef->values[std::size_t{k} * d + j]);
    lda.intercept_(k) = static_cast<double>(intercept.values[k]);
  }
  lda.means_.resize(K, d);
  lda.priors_.resize(K);
  for (std::uint32_t k = 0; k < K; ++k) {
    for (std::uint32_t j = 0; j < d; ++j) lda.means_(k, j) = static_cast<double>(means.values[std::size_t{k} * d + j]);
    lda.priors_(k) = static_cast<double>(priors.values[k]);
  }
  return lda;
}

}  // namespace myoflow::model
