#include "calibration.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "mapalign/core.h"
#include "mapalign/image_io.h"

namespace mapalign::cli {
namespace {

constexpr int kBins = 10;

struct Bin {
  int n = 0, right = 0;
  double confidence_sum = 0;
};

std::array<Bin, kBins> Bins(const std::vector<CalibrationPoint>& points) {
  std::array<Bin, kBins> bins{};
  for (const CalibrationPoint& p : points) {
    const int b = std::clamp(static_cast<int>(p.confidence * kBins), 0, kBins - 1);
    ++bins[b].n;
    bins[b].right += p.right;
    bins[b].confidence_sum += p.confidence;
  }
  return bins;
}

}  // namespace

double Auc(const std::vector<CalibrationPoint>& points) {
  std::vector<CalibrationPoint> sorted = points;
  std::sort(sorted.begin(), sorted.end(),
            [](const auto& a, const auto& b) { return a.confidence < b.confidence; });
  // Mann-Whitney: rank sum of the right ones, ties at their mean rank.
  double rank_sum = 0;
  size_t right = 0;
  for (size_t i = 0; i < sorted.size();) {
    size_t j = i;
    while (j < sorted.size() && sorted[j].confidence == sorted[i].confidence) ++j;
    const double mean_rank = 0.5 * static_cast<double>(i + 1 + j);
    for (size_t k = i; k < j; ++k) {
      if (sorted[k].right) rank_sum += mean_rank, ++right;
    }
    i = j;
  }
  const size_t wrong = sorted.size() - right;
  if (right == 0 || wrong == 0) return std::nan("");
  const double r = static_cast<double>(right), w = static_cast<double>(wrong);
  return (rank_sum - r * (r + 1) / 2) / (r * w);
}

std::string CalibrationReport(const std::vector<CalibrationPoint>& points, double threshold) {
  int ok = 0, ok_right = 0, right = 0;
  for (const CalibrationPoint& p : points) {
    right += p.right;
    if (p.confidence >= threshold) ok += 1, ok_right += p.right;
  }
  char line[256];
  std::string out;
  std::snprintf(line, sizeof(line),
                "confidence: AUC %.3f; at threshold %.2f: %d ok, %d right (%.1f%% of ok), "
                "%d/%d right ones kept (%.1f%%)\n",
                Auc(points), threshold, ok, ok_right, ok ? 100.0 * ok_right / ok : 0.0, ok_right,
                right, right ? 100.0 * ok_right / right : 0.0);
  out += line;
  out += "confidence bin  pairs  right  mean confidence  observed\n";
  const auto bins = Bins(points);
  for (int b = 0; b < kBins; ++b) {
    if (bins[b].n == 0) continue;
    std::snprintf(line, sizeof(line), "  [%.1f, %.1f)  %5d  %5d  %15.3f  %8.3f\n", b / 10.0,
                  (b + 1) / 10.0, bins[b].n, bins[b].right, bins[b].confidence_sum / bins[b].n,
                  static_cast<double>(bins[b].right) / bins[b].n);
    out += line;
  }
  return out;
}

void WriteReliabilityPlot(const std::vector<CalibrationPoint>& points, double threshold,
                          const std::string& path) {
  const int size = 480, pad = 60;
  const int inner = size - 2 * pad;
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  auto at = [&](double x, double y) {
    return cv::Point(pad + static_cast<int>(x * inner), size - pad - static_cast<int>(y * inner));
  };
  cv::rectangle(img, at(0, 1), at(1, 0), cv::Scalar(0, 0, 0), 1);
  cv::line(img, at(0, 0), at(1, 1), cv::Scalar(160, 160, 160), 1, cv::LINE_AA);
  cv::line(img, at(threshold, 0), at(threshold, 1), cv::Scalar(0, 140, 255), 1, cv::LINE_AA);
  const auto bins = Bins(points);
  int most = 1;
  for (const Bin& b : bins) most = std::max(most, b.n);
  for (int b = 0; b < kBins; ++b) {
    if (bins[b].n == 0) continue;
    const double observed = static_cast<double>(bins[b].right) / bins[b].n;
    // Bar: the bin's observed success; its shade: how many pairs fell in it.
    const int shade = 220 - static_cast<int>(160.0 * bins[b].n / most);
    cv::rectangle(img, at(b / 10.0 + 0.01, observed), at((b + 1) / 10.0 - 0.01, 0),
                  cv::Scalar(shade, shade, 255), cv::FILLED);
    cv::circle(img, at(bins[b].confidence_sum / bins[b].n, observed), 4, cv::Scalar(200, 0, 0),
               cv::FILLED, cv::LINE_AA);
    cv::putText(img, std::to_string(bins[b].n), at(b / 10.0 + 0.015, observed) + cv::Point(0, -4),
                cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  const double auc = Auc(points);
  char title[128];
  std::snprintf(title, sizeof(title), "reliability: %zu pairs, AUC %.3f", points.size(), auc);
  cv::putText(img, title, cv::Point(pad, pad - 25), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "confidence (bins; dot = mean)", cv::Point(pad, size - pad + 35),
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "observed success", cv::Point(8, pad - 8), cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  for (int k = 0; k <= 10; k += 5) {
    cv::putText(img,
                k == 0   ? "0"
                : k == 5 ? "0.5"
                         : "1",
                at(k / 10.0, 0) + cv::Point(-8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    cv::putText(img,
                k == 0   ? "0"
                : k == 5 ? "0.5"
                         : "1",
                at(0, k / 10.0) + cv::Point(-30, 4), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  WritePng(path, img.cols, img.rows, 3, img.data);
}

}  // namespace mapalign::cli
