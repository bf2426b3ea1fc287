// How well `confidence` predicts success, for `mapalign eval`: the AUC, what the threshold
// keeps, a reliability table and plot (confidence bins against observed success).
#pragma once

#include <string>
#include <vector>

namespace mapalign::cli {

struct CalibrationPoint {
  double confidence = 0;  // 0 when the pair has no estimate
  bool right = false;     // the estimate passes the strict criterion
};

// Probability that a right pair has a higher confidence than a wrong one (ties count half);
// NaN when either class is empty.
double Auc(const std::vector<CalibrationPoint>& points);

// Lines: AUC; at `threshold`: ok results, how many right (precision), right ones kept (recall);
// the reliability table in ten bins.
std::string CalibrationReport(const std::vector<CalibrationPoint>& points, double threshold);

// The reliability diagram as a PNG: per bin, observed success against mean confidence, bar
// shaded by count, the diagonal for reference. Throws (image_io.h) if it cannot be written.
void WriteReliabilityPlot(const std::vector<CalibrationPoint>& points, double threshold,
                          const std::string& path);

}  // namespace mapalign::cli
