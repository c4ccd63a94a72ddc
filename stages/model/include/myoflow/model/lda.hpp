#pragma once
// Linear discriminant analysis with a shared covariance: the classic EMG baseline, exactly as
// scikit-learn's LinearDiscriminantAnalysis with its defaults (solver "svd", no shrinkage,
// priors from the class frequencies, tol 1e-4), on any feature vector. fit() repeats sklearn
// 1.2's _solve_svd step by step, in double precision:
//
//   means_k  = mean of class k's rows            priors_k = n_k / n       xbar = priors' means
//   Xc       = each row minus its class mean;   std_j = population std of column j of Xc (0 -> 1)
//   SVD of  Xc / std / sqrt(n - K)  ->  S, V;   r = #(S > tol)
//   W        = V[:, :r] / std / S[:r]                                    (d x r, whitening)
//   SVD of  B = diag(sqrt(n priors / (K - 1))) (means - xbar) W  ->  S2, V2;  r2 = #(S2 > tol S2[0])
//   scalings = W V2[:, :r2]        c = (means - xbar) scalings
//   coef     = c scalings'         intercept_k = -|c_k|^2 / 2 + log priors_k - xbar . coef_k
//   two classes: coef = coef_1 - coef_0 (1 x d), intercept = intercept_1 - intercept_0
//
// and predicts as sklearn: decision = X coef' + intercept; K > 2: argmax (first on ties) and
// softmax; K = 2: class 1 iff decision > 0, P(1) = 1 / (1 + exp(-decision)), P(0) = 1 - P(1).
// tests/unit/model/lda_test.cpp holds it to sklearn's values (tests/data/lda/README.md).
//
// Rows are windows, columns features: X is (n_samples x n_features). An Lda is immutable after
// fit or load; every const member is safe to call from several threads at once.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Dense>

#include "myoflow/model/model_file.hpp"

namespace myoflow::model {

inline constexpr std::string_view lda_architecture = "lda";

struct LdaConfig {
  /// sklearn's tol: singular values of the scaled within-class data at or below it are dropped
  /// (collinear or constant features), and between-class ones at or below tol * the largest.
  double tol = 1e-4;
};

class Lda {
 public:
  /// Fits on X (n_samples x n_features) with labels y[i] in 0..n_classes-1; n_classes = 0 takes
  /// max(y) + 1. Throws Error(Exit::data) for: y.size() != rows of X, no features, a label out
  /// of range, a class without a sample, fewer than 2 classes, n_samples <= n_classes, NaN/Inf
  /// in X (naming row and column), features without any within-class variance.
  static Lda fit(const Eigen::Ref<const Eigen::MatrixXd>& X, std::span<const std::int32_t> y,
                 std::size_t n_classes = 0, const LdaConfig& config = {});

  std::size_t n_classes() const noexcept { return static_cast<std::size_t>(means_.rows()); }
  std::size_t n_features() const noexcept { return static_cast<std::size_t>(coef_.cols()); }

  /// sklearn's decision_function: (n x K), (n x 1) for K = 2 (the score of class 1).
  /// Throws Error(Exit::data) if X has not n_features() columns or holds NaN/Inf.
  Eigen::MatrixXd decision_function(const Eigen::Ref<const Eigen::MatrixXd>& X) const;
  /// (n x K), each row sums to 1. Throws as decision_function.
  Eigen::MatrixXd predict_proba(const Eigen::Ref<const Eigen::MatrixXd>& X) const;
  /// Class of each row. Throws as decision_function.
  std::vector<std::int32_t> predict(const Eigen::Ref<const Eigen::MatrixXd>& X) const;

  /// One window for the inference path: no allocation, no throw. Writes the K class
  /// probabilities into proba[0..K) and returns the class, or -1 (proba untouched) if
  /// features.size() != n_features(), proba.size() < n_classes() or a feature is NaN/Inf.
  /// Accumulates in double; agrees with predict_proba to float precision.
  std::int32_t predict_one(std::span<const float> features, std::span<float> proba) const noexcept;

  // Fitted parameters, sklearn's names without the trailing underscore.
  const Eigen::MatrixXd& coef() const noexcept { return coef_; }            // (K x d), (1 x d) for K = 2
  const Eigen::VectorXd& intercept() const noexcept { return intercept_; }  // (K), (1) for K = 2
  const Eigen::MatrixXd& means() const noexcept { return means_; }          // (K x d)
  const Eigen::VectorXd& priors() const noexcept { return priors_; }        // (K)
  /// Rank kept of the within-class scatter (r above); d unless features are collinear. 0 when
  /// loaded from a model file (not stored).
  std::size_t within_rank() const noexcept { return within_rank_; }

  /// The parameters as float32 tensors: "coef" (K' x d), "intercept" (K'), "classes" (K, the
  /// values 0..K-1), "means" (K x d), "priors" (K), with K' = 1 for K = 2 else K.
  std::vector<NamedTensor> tensors() const;
  /// A model file of this LDA: meta as given, with architecture set to "lda". Throws
  /// Error(Exit::data) if meta names another number of classes than the model has.
  ModelFile to_model_file(ModelMeta meta) const;
  /// The LDA stored in a model file. Throws Error(Exit::data) naming model.origin if the
  /// architecture is not "lda", or a tensor is missing or of a shape that does not fit the
  /// metadata's class count and the coef's feature count, or classes/priors are not what an
  /// LDA stores (0..K-1; positive, summing to 1).
  static Lda from_model_file(const ModelFile& model);

 private:
  Lda() = default;
  /// X coef' + intercept after checking X's width and finiteness (what names the caller).
  Eigen::MatrixXd scores(const Eigen::Ref<const Eigen::MatrixXd>& X, const char* what) const;

  Eigen::MatrixXd coef_;       // (K' x d)
  Eigen::VectorXd intercept_;  // (K')
  Eigen::MatrixXd means_;      // (K x d)
  Eigen::VectorXd priors_;     // (K)
  std::size_t within_rank_ = 0;
};

}  // namespace myoflow::model
