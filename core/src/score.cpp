#include "haptics/score.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>
#include <limits>

#include "haptics/huge_pages.h"

namespace haptics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Published {
  double k;
  bool ok;
};

Published Of(const TelemetryRecord& r, Estimator e) {
  switch (e) {
    case Estimator::kSmnn: return {r.k_nn, r.k_ok != 0.0};
    case Estimator::kRls: return {r.k_rls, r.k_rls_ok != 0.0};
    case Estimator::kHuntCrossley: return {r.k_hc, r.k_hc_ok != 0.0};
  }
  return {kNaN, false};
}

double RelativeError(double k, double k_true) { return std::abs(k / k_true - 1.0); }

// The nearest-rank q-quantile and the median of `v`, reordering it (nth_element): the
// values are those of a sorted copy, without the copy.
double QuantileInPlace(std::vector<double>& v, double q) {
  if (v.empty()) return kNaN;
  // Nearest rank: the smallest value with at least q·N values at or below it.
  const double rank = std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size()));
  const std::size_t k = rank < 1.0 ? 0 : static_cast<std::size_t>(rank) - 1;
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

double MedianInPlace(std::vector<double>& v) {
  if (v.empty()) return kNaN;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  if (v.size() % 2 == 1) return v[mid];
  const double upper = v[mid];
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + mid));
}

}  // namespace

const char* EstimatorName(Estimator e) {
  switch (e) {
    case Estimator::kSmnn: return "smnn";
    case Estimator::kRls: return "rls";
    case Estimator::kHuntCrossley: return "hc";
  }
  return "?";
}

const StiffnessScore& EstimatorScores::operator[](Estimator e) const {
  return e == Estimator::kSmnn ? smnn : e == Estimator::kRls ? rls : hc;
}
StiffnessScore& EstimatorScores::operator[](Estimator e) {
  return e == Estimator::kSmnn ? smnn : e == Estimator::kRls ? rls : hc;
}

double Median(std::vector<double> v) { return MedianInPlace(v); }

double Quantile(std::vector<double> v, double q) { return QuantileInPlace(v, q); }

RunScore ScoreRun(const std::vector<TelemetryRecord>& records, const BandSpec& bands, const ScoreOptions& o) {
  RunScorer scorer;
  scorer.Reset(o, records.size());
  for (const TelemetryRecord& r : records) scorer.Add(r);
  return scorer.Finish(bands);
}

void RunScorer::Reset(const ScoreOptions& options, std::size_t samples) {
  o_ = options;
  ReserveOnHugePages(touched_, samples);
  ReserveOnHugePages(residual_, samples);
  for (std::size_t e = 0; e < kCount; ++e) {  // one selection's at most
    ReserveOnHugePages(errors_[e], samples);
    ReserveOnHugePages(ks_[e], samples);
  }
  ReserveOnHugePages(k_true_, samples);
  score_ = RunScore{};
  first_contact_ = contact_start_ = -1.0;
  p_max_ = 0.0;
  touched_.clear();
  residual_.clear();
}

void RunScorer::Add(const TelemetryRecord& r) {
  score_.peak_force = std::max(score_.peak_force, r.f_e);
  if (r.p > 0.0) {
    if (first_contact_ < 0.0) {
      first_contact_ = r.t;
      residual_.clear();  // the training residual counts from the first contact on
    }
    if (contact_start_ < 0.0) contact_start_ = r.t;
  } else {
    contact_start_ = -1.0;
  }
  // Without any contact the residual counts from t = 0: every sample until one arrives.
  residual_.push_back({r.t, r.s});
  if (!(r.p > 0.0)) return;
  TouchedSample c{r.t, r.p, r.k_true, {}, {}, r.t >= o_.settle_after};
  for (std::size_t e = 0; e < kCount; ++e) {
    const Published pub = Of(r, kEstimators[e]);
    c.k[e] = pub.k;
    c.ok[e] = pub.ok;
  }
  touched_.push_back(c);
  if (c.contact) {
    p_max_ = std::max(p_max_, r.p);
    // Tracking: in settled contact only (after a re-contact's impact transient).
    if (r.t - contact_start_ >= o_.contact_settle) {
      score_.max_pos_err = std::max(score_.max_pos_err, std::abs(r.x_m - r.x_s));
      score_.max_force_err = std::max(score_.max_force_err, std::abs(r.f_h - r.f_e));
    }
  }
}

EstimatorScores RunScorer::ScoreSelection(int which) {
  long long contact = 0;
  std::array<long long, kCount> identified{}, wrong{};
  // t_identify_s: the first identified sample since the last one outside ±identify_error.
  std::array<double, kCount> settled_since;
  settled_since.fill(-1.0);
  for (std::size_t e = 0; e < kCount; ++e) {
    errors_[e].clear();
    ks_[e].clear();
  }
  for (std::size_t i = 0; i < touched_.size(); ++i) {
    if (which != kAll && band_[i] != which) continue;
    const TouchedSample& c = touched_[i];
    if (c.contact) ++contact;
    for (std::size_t e = 0; e < kCount; ++e) {
      if (!c.ok[e]) continue;
      const double err = RelativeError(c.k[e], c.k_true);
      if (!(err <= o_.identify_error)) {
        settled_since[e] = -1.0;
      } else if (settled_since[e] < 0.0) {
        settled_since[e] = c.t;
      }
      if (!c.contact) continue;
      ++identified[e];
      errors_[e].push_back(err);
      ks_[e].push_back(c.k[e]);
      if (!(err <= o_.wrong_error)) ++wrong[e];
    }
  }
  EstimatorScores out;
  for (std::size_t e = 0; e < kCount; ++e) {
    StiffnessScore& s = out[kEstimators[e]];
    s.contact = contact;
    s.identified = identified[e];
    s.coverage = contact > 0 ? static_cast<double>(identified[e]) / contact : 0.0;
    s.wrong_share = identified[e] > 0 ? static_cast<double>(wrong[e]) / identified[e] : 0.0;
    s.k_err_p50 = QuantileInPlace(errors_[e], 0.5);
    s.k_err_p90 = QuantileInPlace(errors_[e], 0.9);
    s.k_median = MedianInPlace(ks_[e]);
    s.t_identify_s = settled_since[e] < 0.0 ? std::numeric_limits<double>::infinity()
                                            : settled_since[e] - std::max(first_contact_, 0.0);
  }
  return out;
}

double RunScorer::MedianTrue(int which) {
  k_true_.clear();
  for (std::size_t i = 0; i < touched_.size(); ++i) {
    if (touched_[i].contact && (which == kAll || band_[i] == which)) k_true_.push_back(touched_[i].k_true);
  }
  return MedianInPlace(k_true_);
}

RunScore RunScorer::Finish(const BandSpec& band_spec) {
  RunScore score = score_;
  score.first_contact = std::max(first_contact_, 0.0);

  // Stiffness, pointwise, over all contact and per band.
  score.k = ScoreSelection(kAll);
  score.k_true = MedianTrue(kAll);
  std::vector<double> lower{0.0};
  if (band_spec.thirds) {
    lower = {0.0, p_max_ / 3.0, 2.0 * p_max_ / 3.0};
  } else {
    lower.insert(lower.end(), band_spec.edges.begin(), band_spec.edges.end());
  }
  if (lower.size() == 1) {
    score.bands.push_back({0.0, p_max_, score.k_true, score.k});  // one band: all contact
  } else {
    band_.resize(touched_.size());
    for (std::size_t i = 0; i < touched_.size(); ++i) {  // lower[b] < p ≤ lower[b + 1]
      band_[i] = static_cast<int>(std::lower_bound(lower.begin() + 1, lower.end(), touched_[i].p) - lower.begin()) - 1;
    }
    for (std::size_t b = 0; b < lower.size(); ++b) {
      const double hi = b + 1 < lower.size() ? lower[b + 1] : p_max_;
      const int which = static_cast<int>(b);
      const double k_true = MedianTrue(which);
      score.bands.push_back({lower[b], hi, k_true, ScoreSelection(which)});
    }
  }

  // Training residual: the last sample after first contact with |S| at or above the bound.
  const double bound = o_.converged_fraction * score.peak_force;
  double last_bad = score.first_contact;
  for (const ResidualSample& r : residual_) {
    if (r.t >= score.first_contact && std::abs(r.s) >= bound) last_bad = r.t;
  }
  score.residual.convergence_s = last_bad - score.first_contact;
  double sum_sq = 0.0;
  long long n_after = 0;
  for (const ResidualSample& r : residual_) {
    if (r.t > last_bad) {
      sum_sq += r.s * r.s;
      ++n_after;
    }
  }
  score.residual.rmse = n_after > 0 ? std::sqrt(sum_sq / n_after) : kNaN;
  return score;
}

}  // namespace haptics
