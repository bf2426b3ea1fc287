#include "wall_profiles.h"

#include <algorithm>
#include <cmath>

namespace mapalign::internal {
namespace {

constexpr double kBinPx = 2;         // profile and vote bins, px
constexpr double kPeakFloor = 0.1;   // peaks below this fraction of the highest are noise
constexpr size_t kMaxPeaks = 64;     // strongest peaks kept per profile
constexpr double kScaleStep = 0.01;  // relative step of the scale search
constexpr double kMatchPx = 3;       // a source line lands on a destination line this near
constexpr int kOffsetsPerAxis = 3;   // best offsets kept per axis and scale
constexpr double kSameOrientationDeg = 3;
// Profiles longer than this many bins (maps wider than 32768 px across their walls) get no
// wall-profile hypotheses: the vote costs time in proportion to the length at every scale.
constexpr double kMaxProfileBins = 16384;

// A wall line seen in a profile: where along the normal, and its share of the wall points.
struct Peak {
  double at;
  double weight;
};

bool SameOrientation(double a_deg, double b_deg) {
  return AngleDistanceDeg(a_deg, b_deg, 180) <= kSameOrientationDeg;
}

// Peaks of the profile of `values` (one per wall point), ascending by position; none when the
// profile is longer than kMaxProfileBins.
std::vector<Peak> ProfilePeaks(const std::vector<double>& values) {
  if (values.empty()) return {};
  const auto [lo_it, hi_it] = std::minmax_element(values.begin(), values.end());
  const double lo = *lo_it;
  if (!((*hi_it - lo) / kBinPx <= kMaxProfileBins)) return {};
  const size_t n = static_cast<size_t>((*hi_it - lo) / kBinPx) + 4;
  std::vector<double> mass(n, 0.0), smooth(n, 0.0);
  for (double v : values) {
    const double x = (v - lo) / kBinPx + 1;
    const size_t k = static_cast<size_t>(x);
    const double f = x - static_cast<double>(k);
    mass[k] += 1 - f;
    mass[k + 1] += f;
  }
  for (size_t k = 1; k + 1 < n; ++k)
    smooth[k] = 0.25 * mass[k - 1] + 0.5 * mass[k] + 0.25 * mass[k + 1];
  const double highest = *std::max_element(smooth.begin(), smooth.end());
  std::vector<Peak> peaks;
  for (size_t k = 1; k + 1 < n; ++k) {
    const double l = smooth[k - 1], c = smooth[k], r = smooth[k + 1];
    if (!(c > l && c >= r && c >= kPeakFloor * highest)) continue;
    const double at = lo + (static_cast<double>(k) - 1) * kBinPx;  // bin k holds lo + (k - 1) bins
    peaks.push_back(
        {at, (mass[k - 1] + mass[k] + mass[k + 1]) / static_cast<double>(values.size())});
  }
  if (peaks.size() > kMaxPeaks) {
    std::stable_sort(peaks.begin(), peaks.end(),
                     [](const Peak& a, const Peak& b) { return a.weight > b.weight; });
    peaks.resize(kMaxPeaks);
    std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.at < b.at; });
  }
  return peaks;
}

// The peak of `peaks` (ascending) nearest `at`, or null when none is within kMatchPx.
const Peak* Nearest(const std::vector<Peak>& peaks, double at) {
  auto it = std::lower_bound(peaks.begin(), peaks.end(), at,
                             [](const Peak& p, double v) { return p.at < v; });
  const Peak* best = nullptr;
  double best_d = kMatchPx;
  if (it != peaks.end() && std::abs(it->at - at) <= best_d)
    best = &*it, best_d = std::abs(it->at - at);
  if (it != peaks.begin() && std::abs((it - 1)->at - at) <= best_d) best = &*(it - 1);
  return best;
}

// One axis's fit: destination position = scale x source position + offset.
struct AxisFit {
  double offset;
  double rating;  // forward x reverse agreement of the peaks
};

// Buffers BestOffsets and RateOffset reuse across calls.
struct OffsetScratch {
  std::vector<double> votes, windows;
  std::vector<Peak> landed;
};

// The offset refined on the lines it matches, and how well the lines agree both ways: the
// share of source wall mass landing on a destination line, times the share of destination
// wall mass within the source's span that a source line lands on.
AxisFit RateOffset(const std::vector<Peak>& src, const std::vector<Peak>& dst, double scale,
                   double offset, std::vector<Peak>* landed_buffer) {
  double shift = 0, shift_weight = 0;
  for (const Peak& a : src) {
    const Peak* b = Nearest(dst, scale * a.at + offset);
    if (b != nullptr) shift += a.weight * (b->at - scale * a.at - offset), shift_weight += a.weight;
  }
  if (shift_weight > 0) offset += shift / shift_weight;
  std::vector<Peak>& landed = *landed_buffer;
  landed.resize(src.size());
  double forward = 0, src_total = 0;
  for (size_t i = 0; i < src.size(); ++i) {
    landed[i] = {scale * src[i].at + offset, src[i].weight};
    src_total += src[i].weight;
    if (Nearest(dst, landed[i].at) != nullptr) forward += src[i].weight;
  }
  const double lo = landed.front().at - kMatchPx, hi = landed.back().at + kMatchPx;
  double reverse = 0, dst_total = 0;
  for (const Peak& b : dst) {
    if (b.at < lo || b.at > hi) continue;
    dst_total += b.weight;
    if (Nearest(landed, b.at) != nullptr) reverse += b.weight;
  }
  const double rating =
      src_total > 0 && dst_total > 0 ? forward / src_total * reverse / dst_total : 0;
  return {offset, rating};
}

// The best few offsets at `scale`: every source peak votes, with its weight, for the offsets
// that put it on a destination peak; the windows of most votes (kMatchPx wide) are rated.
std::vector<AxisFit> BestOffsets(const std::vector<Peak>& src, const std::vector<Peak>& dst,
                                 double scale, OffsetScratch* scratch) {
  std::vector<double>& votes = scratch->votes;
  std::vector<double>& windows = scratch->windows;
  const double c0 = dst.front().at - scale * src.back().at - kMatchPx;
  const double c1 = dst.back().at - scale * src.front().at + kMatchPx;
  const size_t n = static_cast<size_t>((c1 - c0) / kBinPx) + 3;
  votes.assign(n, 0.0);
  for (const Peak& a : src) {
    for (const Peak& b : dst) {
      const double x = (b.at - scale * a.at - c0) / kBinPx;
      const size_t k = static_cast<size_t>(x);
      const double f = x - static_cast<double>(k);
      votes[k] += a.weight * (1 - f);
      votes[k + 1] += a.weight * f;
    }
  }
  // The best windows, each more than two bins from those before (ties -> the lower bin).
  windows.assign(n, 0.0);
  for (size_t k = 1; k + 1 < n; ++k) windows[k] = votes[k - 1] + votes[k] + votes[k + 1];
  std::vector<size_t> picked;
  std::vector<AxisFit> fits;
  while (static_cast<int>(picked.size()) < kOffsetsPerAxis) {
    double best = 0;
    size_t best_k = 0;
    for (size_t k = 1; k + 1 < n; ++k) {
      const double w = windows[k];
      if (!(w > best)) continue;
      bool apart = true;
      for (size_t p : picked) apart = apart && (k > p ? k - p : p - k) > 2;
      if (apart) best = w, best_k = k;
    }
    if (best_k == 0) break;
    picked.push_back(best_k);
    fits.push_back(
        RateOffset(src, dst, scale, c0 + static_cast<double>(best_k) * kBinPx, &scratch->landed));
  }
  return fits;
}

struct Candidate {
  double rating;
  size_t rotation;
  size_t scale_step;
  double c[2];
};

}  // namespace

// Relative rotations (degrees) that map every source orientation onto a destination one.
std::vector<double> Rotations(const std::vector<double>& src_deg,
                              const std::vector<double>& dst_deg) {
  std::vector<double> out;
  for (double d : dst_deg) {
    for (double s : src_deg) {
      for (double half : {0.0, 180.0}) {
        const double r = std::fmod(d - s + half + 720.0, 360.0);
        bool maps_all = true;
        for (double other : src_deg) {
          bool onto = false;
          for (double d2 : dst_deg) onto = onto || SameOrientation(other + r, d2);
          maps_all = maps_all && onto;
        }
        bool known = false;
        for (double k : out) known = known || AngleDistanceDeg(k, r) < 0.5;
        if (maps_all && !known) out.push_back(r);
      }
    }
  }
  return out;
}

std::vector<double> DistinctOrientations(const std::vector<double>& deg) {
  std::vector<double> out;
  for (double d : deg) {
    if (out.size() < 2 && (out.empty() || !SameOrientation(d, out[0]))) out.push_back(d);
  }
  return out;
}

std::vector<Transform> WallProfileTransforms(const Arrangement& src, const Arrangement& dst,
                                             double min_scale, double max_scale, uint32_t count) {
  std::vector<Transform> out;
  if (count == 0 || src.wall_points.empty() || dst.wall_points.empty()) return out;
  // The destination's two wall normals.
  const std::vector<double> dst_deg = DistinctOrientations(dst.orientations_deg);
  if (dst_deg.size() < 2 || src.orientations_deg.empty()) return out;
  double normal[2][2];
  for (int j = 0; j < 2; ++j) {
    const double a = dst_deg[j] * M_PI / 180.0;
    normal[j][0] = -std::sin(a), normal[j][1] = std::cos(a);
  }
  const double det = normal[0][0] * normal[1][1] - normal[0][1] * normal[1][0];
  if (std::abs(det) < 0.2) return out;  // the two walls' directions nearly alike: no crossing fix

  std::vector<std::vector<Peak>> dst_peaks(2);
  std::vector<double> values;
  for (int j = 0; j < 2; ++j) {
    values.clear();
    for (const Point& q : dst.wall_points)
      values.push_back(normal[j][0] * q.x + normal[j][1] * q.y);
    dst_peaks[j] = ProfilePeaks(values);
    if (dst_peaks[j].empty()) return out;
  }
  const std::vector<double> rotations = Rotations(src.orientations_deg, dst_deg);
  std::vector<Candidate> candidates;
  OffsetScratch scratch;
  for (size_t r = 0; r < rotations.size(); ++r) {
    const double rad = rotations[r] * M_PI / 180.0, cr = std::cos(rad), sr = std::sin(rad);
    std::vector<Peak> src_peaks[2];
    for (int j = 0; j < 2; ++j) {
      // n . (R p) = (R^T n) . p
      const double ux = cr * normal[j][0] + sr * normal[j][1];
      const double uy = -sr * normal[j][0] + cr * normal[j][1];
      values.clear();
      for (const Point& p : src.wall_points) values.push_back(ux * p.x + uy * p.y);
      src_peaks[j] = ProfilePeaks(values);
    }
    if (src_peaks[0].empty() || src_peaks[1].empty()) continue;
    for (size_t k = 0;; ++k) {
      const double scale = min_scale * std::exp(kScaleStep * static_cast<double>(k));
      if (scale > max_scale) break;
      const std::vector<AxisFit> first = BestOffsets(src_peaks[0], dst_peaks[0], scale, &scratch);
      const std::vector<AxisFit> second = BestOffsets(src_peaks[1], dst_peaks[1], scale, &scratch);
      for (const AxisFit& a : first) {
        for (const AxisFit& b : second) {
          if (a.rating * b.rating > 0)
            candidates.push_back({a.rating * b.rating, r, k, {a.offset, b.offset}});
        }
      }
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.rating > b.rating; });
  // Neighbouring scale steps find the same fit again: only the best of them is kept.
  std::vector<const Candidate*> kept;
  for (const Candidate& c : candidates) {
    if (kept.size() >= count) break;
    bool distinct = true;
    for (const Candidate* k : kept) {
      const size_t steps = c.scale_step > k->scale_step ? c.scale_step - k->scale_step
                                                        : k->scale_step - c.scale_step;
      if (k->rotation == c.rotation && steps <= 3 && std::abs(k->c[0] - c.c[0]) <= 8 &&
          std::abs(k->c[1] - c.c[1]) <= 8) {
        distinct = false;
        break;
      }
    }
    if (!distinct) continue;
    kept.push_back(&c);
    const double scale = min_scale * std::exp(kScaleStep * static_cast<double>(c.scale_step));
    const double rad = rotations[c.rotation] * M_PI / 180.0;
    // The translation t with n_j . t = c_j for both normals.
    const double tx = (c.c[0] * normal[1][1] - c.c[1] * normal[0][1]) / det;
    const double ty = (normal[0][0] * c.c[1] - normal[1][0] * c.c[0]) / det;
    out.push_back(Transform{{scale * std::cos(rad), -scale * std::sin(rad), tx,
                             scale * std::sin(rad), scale * std::cos(rad), ty}});
  }
  return out;
}

}  // namespace mapalign::internal
