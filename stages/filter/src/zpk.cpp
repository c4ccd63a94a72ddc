#include "zpk.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <numeric>

#include "myoflow/runtime/error.hpp"

namespace myoflow::filter::detail {
namespace {

bool is_real(Complex x) noexcept { return x.imag() == 0.0; }

Complex add(Complex a, Complex b) noexcept { return {a.real() + b.real(), a.imag() + b.imag()}; }
Complex sub(Complex a, Complex b) noexcept { return {a.real() - b.real(), a.imag() - b.imag()}; }
Complex neg(Complex a) noexcept { return {-a.real(), -a.imag()}; }

// NumPy's complex product of a sequence (multiply.reduce): left to right from the first element.
Complex prod(const std::vector<Complex>& v) noexcept {
  if (v.empty()) return {1.0, 0.0};
  Complex acc = v[0];
  for (std::size_t i = 1; i < v.size(); ++i) acc = mul(acc, v[i]);
  return acc;
}

// One output of numpy.convolve(a, [1, -root]) between its two ends: the complex dot product
// x0 y0 + x1 y1 as NumPy's own loop accumulates it (term by term, each a complex product).
Complex dot2(Complex x0, Complex y0, Complex x1, Complex y1) noexcept {
  double re = 0.0, im = 0.0;
  re += x0.real() * y0.real() - x0.imag() * y0.imag();
  im += x0.real() * y0.imag() + x0.imag() * y0.real();
  re += x1.real() * y1.real() - x1.imag() * y1.imag();
  im += x1.real() * y1.imag() + x1.imag() * y1.real();
  return {re, im};
}

// Indices 0..n-1 ordered by key, ties in index order (NumPy's argsort on these short arrays is
// an insertion sort, hence stable).
template <class Key> std::vector<std::size_t> stable_order(std::size_t n, Key key) {
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return key(i) < key(j); });
  return order;
}

// scipy.signal._filter_design._cplxreal, concatenated as zpk2sos uses it: one member (imag > 0)
// of each conjugate pair, averaged with its partner, then the real values; each group sorted.
std::vector<Complex> conjugate_pairs_then_reals(const std::vector<Complex>& values) {
  if (values.empty()) return {};
  const double tol = 100.0 * std::numeric_limits<double>::epsilon();

  // Sort by real part, then by |imag|.
  std::vector<Complex> z(values);
  std::stable_sort(z.begin(), z.end(), [](Complex a, Complex b) { return std::fabs(a.imag()) < std::fabs(b.imag()); });
  std::stable_sort(z.begin(), z.end(), [](Complex a, Complex b) { return a.real() < b.real(); });

  std::vector<Complex> reals, zp, zn;
  for (Complex v : z) {
    if (std::fabs(v.imag()) <= tol * std::abs(v)) {
      reals.emplace_back(v.real(), 0.0);
    } else if (v.imag() > 0.0) {
      zp.push_back(v);
    } else {
      zn.push_back(v);
    }
  }
  if (zp.size() != zn.size())
    throw Error(Exit::software, "zpk: {} roots above the real axis but {} below; they must come in conjugate pairs",
                zp.size(), zn.size());

  // Within each run of (nearly) equal real parts, order by |imag|.
  const auto by_abs_imag = [](Complex a, Complex b) { return std::fabs(a.imag()) < std::fabs(b.imag()); };
  std::size_t i = 0;
  while (i + 1 < zp.size()) {
    std::size_t j = i;
    while (j + 1 < zp.size() && zp[j + 1].real() - zp[j].real() <= tol * std::abs(zp[j])) ++j;
    if (j > i) {
      const auto first = static_cast<std::ptrdiff_t>(i), last = static_cast<std::ptrdiff_t>(j + 1);
      std::stable_sort(zp.begin() + first, zp.begin() + last, by_abs_imag);
      std::stable_sort(zn.begin() + first, zn.begin() + last, by_abs_imag);
    }
    i = j + 1;
  }

  std::vector<Complex> out;
  out.reserve(zp.size() + reals.size());
  for (std::size_t n = 0; n < zp.size(); ++n) {
    const Complex partner = std::conj(zn[n]);
    if (std::abs(sub(zp[n], partner)) > tol * std::abs(zn[n]))
      throw Error(Exit::software, "zpk: root ({}, {}) has no matching conjugate", zp[n].real(), zp[n].imag());
    out.push_back(div(add(zp[n], partner), Complex{2.0, 0.0}));
  }
  out.insert(out.end(), reals.begin(), reals.end());
  return out;
}

// The root closest to the unit circle (first on ties), as zpk2sos's idx_worst for digital
// filters, among the candidate indices (never empty where it is called).
std::size_t index_worst(const std::vector<Complex>& p, const std::vector<std::size_t>& candidates) noexcept {
  std::size_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t c : candidates) {
    const double d = std::fabs(1.0 - std::abs(p[c]));
    if (d < best_d) {
      best = c;
      best_d = d;
    }
  }
  return best;
}

std::vector<std::size_t> all_indices(std::size_t n) {
  std::vector<std::size_t> v(n);
  std::iota(v.begin(), v.end(), std::size_t{0});
  return v;
}

enum class Want { any, real, complex };

// zpk2sos's _nearest_real_complex_idx: the element of `from` nearest to `to` of the wanted kind.
std::size_t index_nearest(const std::vector<Complex>& from, Complex to, Want want) {
  const auto order = stable_order(from.size(), [&](std::size_t i) { return std::abs(sub(from[i], to)); });
  for (std::size_t i : order) {
    if (want == Want::any || (want == Want::real) == is_real(from[i])) return i;
  }
  throw Error(Exit::software, "zpk2sos: no {} zero left to pair with pole ({}, {})",
              want == Want::real ? "real" : "complex", to.real(), to.imag());
}

Complex take(std::vector<Complex>& v, std::size_t i) {
  const Complex x = v[i];
  v.erase(v.begin() + static_cast<std::ptrdiff_t>(i));
  return x;
}

// _single_zpksos: one section from up to two zeros and two poles, gain 1, right-aligned.
std::array<double, 6> section(const std::vector<Complex>& z, const std::vector<Complex>& p) {
  const std::vector<double> b = poly(z);
  const std::vector<double> a = poly(p);
  std::array<double, 6> s{};
  std::copy(b.begin(), b.end(), s.begin() + static_cast<std::ptrdiff_t>(3 - b.size()));
  std::copy(a.begin(), a.end(), s.begin() + static_cast<std::ptrdiff_t>(6 - a.size()));
  return s;
}

}  // namespace

Complex mul(Complex a, Complex b) noexcept {
  return {a.real() * b.real() - a.imag() * b.imag(), a.real() * b.imag() + a.imag() * b.real()};
}

Complex div(Complex a, Complex b) noexcept {
  const double br_abs = std::fabs(b.real()), bi_abs = std::fabs(b.imag());
  if (br_abs >= bi_abs) {
    if (br_abs == 0.0 && bi_abs == 0.0) return {a.real() / br_abs, a.imag() / br_abs};
    const double rat = b.imag() / b.real();
    const double scl = 1.0 / (b.real() + b.imag() * rat);
    return {(a.real() + a.imag() * rat) * scl, (a.imag() - a.real() * rat) * scl};
  }
  const double rat = b.real() / b.imag();
  const double scl = 1.0 / (b.imag() + b.real() * rat);
  return {(a.real() * rat + a.imag()) * scl, (a.imag() * rat - a.real()) * scl};
}

Zpk butterworth_prototype(int order) {
  // p_m = -exp(j pi m / (2 order)), m = -order+1, -order+3, ..., order-1; the middle pole of an
  // odd order is exactly -1.
  Zpk lp;
  const Complex two_n{2.0 * order, 0.0};
  for (int m = -order + 1; m < order; m += 2) {
    const Complex arg = div(mul(Complex{0.0, std::numbers::pi}, Complex{static_cast<double>(m), 0.0}), two_n);
    lp.p.push_back(neg(std::exp(arg)));
  }
  lp.k = 1.0;
  return lp;
}

Zpk lowpass_to_bandpass(const Zpk& lp, double wo, double bw) {
  const double wo2 = wo * wo;
  const auto transform = [&](const std::vector<Complex>& roots) {
    std::vector<Complex> scaled, out;
    for (Complex r : roots) scaled.push_back(div(mul(r, Complex{bw, 0.0}), Complex{2.0, 0.0}));
    std::vector<Complex> shift;
    for (Complex s : scaled) shift.push_back(std::sqrt(sub(mul(s, s), Complex{wo2, 0.0})));
    for (std::size_t i = 0; i < scaled.size(); ++i) out.push_back(add(scaled[i], shift[i]));
    for (std::size_t i = 0; i < scaled.size(); ++i) out.push_back(sub(scaled[i], shift[i]));
    return out;
  };
  const std::size_t degree = lp.p.size() - lp.z.size();
  Zpk bp;
  bp.z = transform(lp.z);
  bp.p = transform(lp.p);
  bp.z.insert(bp.z.end(), degree, Complex{0.0, 0.0});  // zeros at the origin ...
  bp.k = lp.k * std::pow(bw, static_cast<double>(degree));  // ... the other `degree` stay at infinity
  return bp;
}

Zpk bilinear(const Zpk& analog, double fs) {
  const std::size_t degree = analog.p.size() - analog.z.size();
  const Complex fs2{2.0 * fs, 0.0};
  Zpk d;
  std::vector<Complex> z_minus, p_minus;
  for (Complex z : analog.z) {
    z_minus.push_back(sub(fs2, z));
    d.z.push_back(div(add(fs2, z), z_minus.back()));
  }
  for (Complex p : analog.p) {
    p_minus.push_back(sub(fs2, p));
    d.p.push_back(div(add(fs2, p), p_minus.back()));
  }
  d.z.insert(d.z.end(), degree, Complex{-1.0, 0.0});  // zeros at infinity go to Nyquist
  d.k = analog.k * div(prod(z_minus), prod(p_minus)).real();
  return d;
}

std::vector<double> poly(const std::vector<Complex>& roots) {
  std::vector<Complex> c{Complex{1.0, 0.0}};
  for (Complex root : roots) {
    const Complex y0 = neg(root), y1{1.0, 0.0};  // the kernel [1, -root], reversed
    std::vector<Complex> next(c.size() + 1);
    if (c.size() == 1) {
      next[0] = mul(c[0], y1);
      next[1] = mul(y0, c[0]);
    } else {
      next[0] = mul(c[0], y1);
      for (std::size_t j = 1; j < c.size(); ++j) next[j] = dot2(c[j - 1], y0, c[j], y1);
      next[c.size()] = mul(c.back(), y0);
    }
    c = std::move(next);
  }
  std::vector<double> out(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) out[i] = c[i].real();
  return out;
}

TransferFunction to_tf(const Zpk& zpk) {
  TransferFunction tf{poly(zpk.z), poly(zpk.p)};
  for (double& b : tf.b) b = zpk.k * b;
  return tf;
}

Sos to_sos(const Zpk& zpk) {
  if (zpk.z.empty() && zpk.p.empty()) return Sos{{{zpk.k, 0.0, 0.0, 1.0, 0.0, 0.0}}};

  std::vector<Complex> z = zpk.z, p = zpk.p;
  if (p.size() < z.size()) p.resize(z.size(), Complex{0.0, 0.0});
  if (z.size() < p.size()) z.resize(p.size(), Complex{0.0, 0.0});
  const std::size_t n_sections = (p.size() + 1) / 2;
  if (p.size() % 2 == 1) {
    p.emplace_back(0.0, 0.0);
    z.emplace_back(0.0, 0.0);
  }
  z = conjugate_pairs_then_reals(z);
  p = conjugate_pairs_then_reals(p);

  const auto count_real = [](const std::vector<Complex>& v) {
    return static_cast<std::size_t>(std::count_if(v.begin(), v.end(), is_real));
  };

  Sos sos;
  sos.sections.resize(n_sections);
  // Built from the last section back, so the poles nearest the unit circle come last.
  for (std::size_t si = n_sections; si-- > 0;) {
    const Complex p1 = take(p, index_worst(p, all_indices(p.size())));
    if (is_real(p1) && count_real(p) == 0) {
      // The last real pole: alone in its section, with the nearest real zero.
      const Complex z1 = take(z, index_nearest(z, p1, Want::real));
      sos.sections[si] = section({z1, Complex{0.0, 0.0}}, {p1, Complex{0.0, 0.0}});
    } else if (p.size() + 1 == z.size() && !is_real(p1) && count_real(p) == 1 && count_real(z) == 1) {
      // One real pole and one real zero left: this complex pole must take a complex zero.
      const Complex z1 = take(z, index_nearest(z, p1, Want::complex));
      sos.sections[si] = section({z1, std::conj(z1)}, {p1, std::conj(p1)});
    } else {
      Complex p2;
      if (is_real(p1)) {
        std::vector<std::size_t> real_idx;
        for (std::size_t i = 0; i < p.size(); ++i)
          if (is_real(p[i])) real_idx.push_back(i);
        p2 = take(p, index_worst(p, real_idx));
      } else {
        p2 = std::conj(p1);
      }
      if (z.empty()) {
        sos.sections[si] = section({}, {p1, p2});
      } else {
        const Complex z1 = take(z, index_nearest(z, p1, Want::any));
        if (!is_real(z1)) {
          sos.sections[si] = section({z1, std::conj(z1)}, {p1, p2});
        } else if (!z.empty()) {
          const Complex z2 = take(z, index_nearest(z, p1, Want::real));
          sos.sections[si] = section({z1, z2}, {p1, p2});
        } else {
          sos.sections[si] = section({z1}, {p1, p2});
        }
      }
    }
  }
  for (std::size_t i = 0; i < 3; ++i) sos.sections[0][i] *= zpk.k;
  return sos;
}

}  // namespace myoflow::filter::detail
