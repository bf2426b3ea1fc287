#include "mapalign/options.h"

#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <sstream>
#include <utility>

#include "mapalign/core.h"

namespace mapalign {

// Bias, then quality, score, runner_up, wall_forward, wall_reverse, inside, support, faces,
// near_tie, conflict_root, rival_excluded, clean, walls_landed, reverse_conflict_root,
// dst_structure (bench/fit_confidence.py).
constexpr double kConfidenceWeights[] = {-6.029, 2.322, 4.01,   -2.633, 0.9881, 3.34,
                                         4.598,  2.143, 4.025,  -2.007, -8.883, 0.8184,
                                         0.942,  2.522, -9.473, -2.571};

// (model output, probability) knots; the threshold 0.92 is the knot of output 0.78.
constexpr double kConfidenceCalibration[] = {
    0,     0,      0.056, 0.0007, 0.173, 0.0282, 0.242, 0.2,    0.299, 0.2727,
    0.412, 0.2778, 0.568, 0.55,   0.662, 0.8,    0.714, 0.8889, 0.78,  0.92,
    0.815, 0.9365, 0.911, 0.9884, 0.957, 0.9947, 0.988, 0.9996, 1,     1};

proto::AlignOptions DefaultOptions() {
  proto::AlignOptions o;
  auto* in = o.mutable_interpreter();
  in->set_max_pixels(50000000);
  in->set_occupied_below(200);
  in->set_wall_below(100);
  in->set_free_erode_kernel(9);
  in->set_free_median_blur(5);
  in->set_orientation_box_blur(11);
  in->set_orientation_gaussian_blur(11);
  in->set_orientation_sobel_kernel(11);
  in->set_orientation_bins(900);
  in->set_orientation_smoothing(21);
  in->set_manhattan(true);
  in->set_projection_smoothing(11);
  in->set_peak_window(15);
  in->set_peak_min_fraction(0.15);
  in->set_line_clip_margin(20);
  in->set_prune_edge_radius(2);
  in->set_prune_distance_threshold(0.15);
  in->set_max_face_occupancy(0.5);
  in->set_center(proto::InterpreterOptions::VERTEX_MEAN);
  in->set_wall_point_spacing(4);
  in->set_orientation_downsample(4);
  in->set_orientation_refine_deg(1.0);
  in->set_clutter_max_extent(0.03);
  in->set_frontier_lines(true);
  in->set_free_point_spacing(8);
  in->set_free_point_margin(3);
  in->set_open_side_probe_px(20);
  in->set_open_side_fraction(0.5);
  in->set_drawing_outside(true);
  in->set_known_window(true);
  in->set_fill_depth_px(12);
  in->set_upsampling(0);
  in->set_upsample_open_space_px(20);
  in->set_upsample_max_pixels(4194304);
  in->set_downsampling(0);
  in->set_downsample_open_space_px(20);
  in->set_source_pooling(0);
  in->set_destination_pooling(0);

  auto* hy = o.mutable_hypothesizer();
  hy->set_max_axis_scale_mismatch(0.3);
  hy->set_min_scale(0.5);
  hy->set_max_scale(2.0);
  hy->set_open_space_scale_ratio(1.6);
  hy->set_model(proto::HypothesizerOptions::AFFINE);
  hy->set_cut_faces(true);
  hy->set_cut_slack(0.1);
  hy->set_side_fit_max_pairs(100);
  hy->set_wall_profile_hypotheses(32);
  hy->set_wall_correlation_hypotheses(0);
  hy->set_wall_correlation_cell_px(12);
  hy->set_scale_about_resolutions(true);
  hy->set_measured_scale_tolerance(0.15);

  o.mutable_scorer()->set_threads(0);

  auto* se = o.mutable_selection();
  se->set_cluster_threshold(3000);
  se->set_dbscan_eps(0.051);
  se->set_dbscan_min_samples(2);

  auto* re = o.mutable_refinement();
  re->set_enabled(true);
  re->set_candidates(16);
  re->set_gate_px(33);
  re->set_final_gate_px(5);
  re->set_iterations(40);
  re->set_trim_fraction(0.9);
  re->set_distinct_px(8);
  re->set_distinct_deg(1.5);
  re->set_reverse_check(true);
  re->set_wall_pool(256);
  re->set_wall_candidates(4);
  re->set_free_tie(0.1);
  re->set_free_conflict_px(2);
  re->set_free_tie_ratio(0.5);
  re->set_profile_candidates(4);
  re->set_score_exponent(0.25);
  re->set_agreement_px(11);
  re->set_structure_px(5);
  re->set_bend_parts(2);
  re->set_bend_keep(0.99);

  auto* fo = o.mutable_formats();
  fo->set_min_side_px(8);
  fo->set_max_file_bytes(uint64_t{256} << 20);
  fo->set_svg_pixels_per_px(0);
  fo->set_svg_max_side_px(2000);
  fo->set_svg_curve_tolerance_px(0.25);
  fo->set_svg_max_elements(100000);
  fo->set_svg_max_depth(64);
  fo->set_svg_max_segments(1000000);
  fo->set_svg_y_up(false);

  o.mutable_coordinator()->set_journal("");  // in memory
  o.mutable_security()->set_dir("");         // security off

  // Fitted by bench/fit_confidence.py (README: Confidence).
  auto* co = o.mutable_confidence();
  co->set_threshold(0.92);
  co->set_same_answer_fraction(0.12);
  for (double w : kConfidenceWeights) co->add_weights(w);
  for (double k : kConfidenceCalibration) co->add_calibration(k);
  return o;
}

namespace {

class ErrorCollector : public google::protobuf::io::ErrorCollector {
 public:
  explicit ErrorCollector(std::string path) : path_(std::move(path)) {}
  void AddError(int line, int column, const std::string& message) override {
    if (first_.empty()) {
      first_ = path_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " +
               message;
    }
  }
  void AddWarning(int, int, const std::string&) override {}
  const std::string& first() const { return first_; }

 private:
  std::string path_;
  std::string first_;
};

void Require(bool ok, const std::string& where, const std::string& field, const std::string& rule) {
  if (!ok) throw Error(Error::Kind::kConfig, where + ": " + field + " " + rule);
}

bool Odd(uint32_t k) { return k % 2 == 1; }

}  // namespace

proto::AlignOptions LoadOptions(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw Error(Error::Kind::kConfig, path + ": cannot read config file");
  std::stringstream text;
  text << file.rdbuf();

  proto::AlignOptions options = DefaultOptions();
  google::protobuf::TextFormat::Parser parser;
  ErrorCollector errors(path);
  parser.RecordErrorsTo(&errors);
  if (!parser.MergeFromString(text.str(), &options)) {
    throw Error(Error::Kind::kConfig,
                errors.first().empty() ? path + ": cannot parse config" : errors.first());
  }
  // A repeated field merges by appending: weights given in the file replace the defaults.
  proto::AlignOptions own;
  google::protobuf::TextFormat::ParseFromString(text.str(), &own);
  if (own.confidence().weights_size() > 0) {
    *options.mutable_confidence()->mutable_weights() = own.confidence().weights();
  }
  if (own.confidence().calibration_size() > 0) {
    *options.mutable_confidence()->mutable_calibration() = own.confidence().calibration();
  }
  ValidateOptions(options, path);
  return options;
}

void ValidateOptions(const proto::AlignOptions& o, const std::string& where) {
  const auto& in = o.interpreter();
  // Every option has an upper bound as well as a lower one: a request's options are network
  // input, and the bounds keep allocations and float-to-int conversions in range.
  Require(in.max_pixels() > 0 && in.max_pixels() <= 1000000000, where, "interpreter.max_pixels",
          "must be in [1, 1000000000]");
  Require(in.occupied_below() >= 1 && in.occupied_below() <= 255, where,
          "interpreter.occupied_below", "must be in [1, 255]");
  Require(in.wall_below() >= 1 && in.wall_below() <= 255, where, "interpreter.wall_below",
          "must be in [1, 255]");
  Require(Odd(in.free_erode_kernel()) && in.free_erode_kernel() <= 255, where,
          "interpreter.free_erode_kernel", "must be odd and <= 255");
  Require(Odd(in.free_median_blur()) && in.free_median_blur() <= 255, where,
          "interpreter.free_median_blur", "must be odd and <= 255");
  Require(in.orientation_box_blur() >= 1 && in.orientation_box_blur() <= 255, where,
          "interpreter.orientation_box_blur", "must be in [1, 255]");
  Require(Odd(in.orientation_gaussian_blur()) && in.orientation_gaussian_blur() <= 255, where,
          "interpreter.orientation_gaussian_blur", "must be odd and <= 255");
  Require(Odd(in.orientation_sobel_kernel()) && in.orientation_sobel_kernel() <= 31, where,
          "interpreter.orientation_sobel_kernel", "must be odd and <= 31");
  Require(in.orientation_bins() >= 4 && in.orientation_bins() <= 36000, where,
          "interpreter.orientation_bins", "must be in [4, 36000]");
  Require(in.orientation_smoothing() >= 1 && in.orientation_smoothing() <= 36000, where,
          "interpreter.orientation_smoothing", "must be in [1, 36000]");
  Require(in.projection_smoothing() >= 1 && in.projection_smoothing() <= 10000, where,
          "interpreter.projection_smoothing", "must be in [1, 10000]");
  Require(in.peak_window() >= 1 && in.peak_window() <= 10000, where, "interpreter.peak_window",
          "must be in [1, 10000]");
  Require(in.peak_min_fraction() >= 0 && in.peak_min_fraction() < 1, where,
          "interpreter.peak_min_fraction", "must be in [0, 1)");
  Require(in.line_clip_margin() >= 0 && in.line_clip_margin() <= 10000, where,
          "interpreter.line_clip_margin", "must be in [0, 10000]");
  Require(in.prune_edge_radius() > 0 && in.prune_edge_radius() <= 100, where,
          "interpreter.prune_edge_radius", "must be in (0, 100]");
  Require(in.prune_distance_threshold() >= 0 && in.prune_distance_threshold() <= 1e9, where,
          "interpreter.prune_distance_threshold", "must be in [0, 1e9]");
  Require(in.max_face_occupancy() > 0 && in.max_face_occupancy() <= 1, where,
          "interpreter.max_face_occupancy", "must be in (0, 1]");
  Require(proto::InterpreterOptions::CenterKind_IsValid(in.center()), where, "interpreter.center",
          "must be VERTEX_MEAN or INTERIOR_POINT");
  Require(in.wall_point_spacing() >= 1 && in.wall_point_spacing() <= 1000, where,
          "interpreter.wall_point_spacing", "must be in [1, 1000]");
  Require(in.orientation_downsample() >= 1 && in.orientation_downsample() <= 16, where,
          "interpreter.orientation_downsample", "must be in [1, 16]");
  Require(in.orientation_refine_deg() >= 0 && in.orientation_refine_deg() <= 45, where,
          "interpreter.orientation_refine_deg", "must be in [0, 45]");
  Require(in.clutter_max_extent() >= 0 && in.clutter_max_extent() <= 0.5, where,
          "interpreter.clutter_max_extent", "must be in [0, 0.5]");
  Require(in.free_point_spacing() == 0 ||
              (in.free_point_spacing() >= 1 && in.free_point_spacing() <= 10000),
          where, "interpreter.free_point_spacing", "must be 0 or in [1, 10000]");
  Require(in.free_point_margin() >= 0 && in.free_point_margin() <= 1000, where,
          "interpreter.free_point_margin", "must be in [0, 1000]");
  Require(in.open_side_probe_px() >= 0 && in.open_side_probe_px() <= 100, where,
          "interpreter.open_side_probe_px", "must be in [0, 100]");
  Require(in.open_side_fraction() > 0 && in.open_side_fraction() <= 1, where,
          "interpreter.open_side_fraction", "must be in (0, 1]");
  Require(in.fill_depth_px() >= 0 && in.fill_depth_px() <= 10000, where,
          "interpreter.fill_depth_px", "must be in [0, 10000]");
  Require(in.upsampling() <= kMaxUpsampling, where, "interpreter.upsampling",
          "must be in [0, " + std::to_string(kMaxUpsampling) + "]");
  Require(in.upsample_open_space_px() >= 0 && in.upsample_open_space_px() <= 1000, where,
          "interpreter.upsample_open_space_px", "must be in [0, 1000]");
  Require(in.upsample_max_pixels() >= 1 && in.upsample_max_pixels() <= 1e9, where,
          "interpreter.upsample_max_pixels", "must be in [1, 1e9]");
  Require(in.downsampling() <= kMaxDownsampling, where, "interpreter.downsampling",
          "must be in [0, " + std::to_string(kMaxDownsampling) + "]");
  Require(in.upsampling() <= 1 || in.downsampling() <= 1, where, "interpreter.downsampling",
          "must be 0 or 1 when interpreter.upsampling is above 1");
  Require(in.downsample_open_space_px() >= 0 && in.downsample_open_space_px() <= 1000, where,
          "interpreter.downsample_open_space_px", "must be in [0, 1000]");
  for (const auto& [pool, name] : {std::pair{in.source_pooling(), "interpreter.source_pooling"},
                                   {in.destination_pooling(), "interpreter.destination_pooling"}}) {
    Require(pool <= kMaxDownsampling, where, name,
            "must be in [0, " + std::to_string(kMaxDownsampling) + "]");
    Require(pool <= 1 || in.upsampling() <= 1, where, name,
            "must be 0 or 1 when interpreter.upsampling is above 1");
    Require(
        std::max<uint32_t>(1, pool) * std::max<uint32_t>(1, in.downsampling()) <= kMaxDownsampling,
        where, name,
        "times interpreter.downsampling must be at most " + std::to_string(kMaxDownsampling));
  }

  const auto& hy = o.hypothesizer();
  Require(hy.max_axis_scale_mismatch() > 0 && hy.max_axis_scale_mismatch() <= 10, where,
          "hypothesizer.max_axis_scale_mismatch", "must be in (0, 10]");
  Require(hy.min_scale() >= 0.001 && hy.min_scale() <= hy.max_scale(), where,
          "hypothesizer.min_scale", "must be >= 0.001 and <= max_scale");
  Require(hy.max_scale() <= 1000, where, "hypothesizer.max_scale", "must be <= 1000");
  Require(hy.open_space_scale_ratio() == 0 ||
              (hy.open_space_scale_ratio() >= 1 && hy.open_space_scale_ratio() <= 1000),
          where, "hypothesizer.open_space_scale_ratio", "must be 0 or in [1, 1000]");
  Require(hy.measured_scale_tolerance() >= 0 && hy.measured_scale_tolerance() <= 10, where,
          "hypothesizer.measured_scale_tolerance", "must be in [0, 10]");
  Require(proto::HypothesizerOptions::Model_IsValid(hy.model()), where, "hypothesizer.model",
          "must be AFFINE or SIMILARITY");
  Require(hy.cut_slack() >= 0 && hy.cut_slack() <= 1, where, "hypothesizer.cut_slack",
          "must be in [0, 1]");
  Require(hy.side_fit_max_pairs() <= 100000, where, "hypothesizer.side_fit_max_pairs",
          "must be <= 100000");
  Require(hy.wall_profile_hypotheses() <= 10000, where, "hypothesizer.wall_profile_hypotheses",
          "must be <= 10000");
  Require(hy.wall_correlation_hypotheses() <= 10000, where,
          "hypothesizer.wall_correlation_hypotheses", "must be <= 10000");
  Require(hy.wall_correlation_cell_px() >= 1 && hy.wall_correlation_cell_px() <= 1000, where,
          "hypothesizer.wall_correlation_cell_px", "must be in [1, 1000]");

  Require(o.scorer().threads() <= 256, where, "scorer.threads", "must be <= 256");

  const auto& se = o.selection();
  Require(se.cluster_threshold() <= 1000000000, where, "selection.cluster_threshold",
          "must be <= 1000000000");
  Require(se.dbscan_eps() > 0 && se.dbscan_eps() <= 100, where, "selection.dbscan_eps",
          "must be in (0, 100]");
  Require(se.dbscan_min_samples() >= 1 && se.dbscan_min_samples() <= 1000000, where,
          "selection.dbscan_min_samples", "must be in [1, 1000000]");

  const auto& re = o.refinement();
  Require(re.candidates() >= 1 && re.candidates() <= 1000, where, "refinement.candidates",
          "must be in [1, 1000]");
  Require(re.gate_px() >= 0.01 && re.gate_px() <= 10000, where, "refinement.gate_px",
          "must be in [0.01, 10000]");
  Require(re.final_gate_px() >= 0.01 && re.final_gate_px() <= 10000, where,
          "refinement.final_gate_px", "must be in [0.01, 10000]");
  Require(re.structure_px() >= 0.01 && re.structure_px() <= 10000, where, "refinement.structure_px",
          "must be in [0.01, 10000]");
  Require(re.agreement_px() >= 0.01 && re.agreement_px() <= 10000, where, "refinement.agreement_px",
          "must be in [0.01, 10000]");
  Require(re.iterations() <= 1000, where, "refinement.iterations", "must be <= 1000");
  Require(re.trim_fraction() > 0 && re.trim_fraction() <= 1, where, "refinement.trim_fraction",
          "must be in (0, 1]");
  Require(re.distinct_px() >= 0 && re.distinct_px() <= 1e6, where, "refinement.distinct_px",
          "must be in [0, 1e6]");
  Require(re.distinct_deg() >= 0 && re.distinct_deg() <= 180, where, "refinement.distinct_deg",
          "must be in [0, 180]");
  Require(re.wall_pool() <= 10000, where, "refinement.wall_pool", "must be <= 10000");
  Require(re.wall_candidates() <= 1000, where, "refinement.wall_candidates", "must be <= 1000");
  Require(re.profile_candidates() <= 1000, where, "refinement.profile_candidates",
          "must be <= 1000");
  Require(re.score_exponent() >= 0 && re.score_exponent() <= 10, where, "refinement.score_exponent",
          "must be in [0, 10]");
  Require(re.bend_parts() <= 8, where, "refinement.bend_parts", "must be <= 8");
  Require(re.bend_keep() >= 0 && re.bend_keep() <= 1, where, "refinement.bend_keep",
          "must be in [0, 1]");
  Require(re.free_tie() >= 0 && re.free_tie() < 1, where, "refinement.free_tie",
          "must be in [0, 1)");
  Require(re.free_conflict_px() >= 0 && re.free_conflict_px() <= 10000, where,
          "refinement.free_conflict_px", "must be in [0, 10000]");
  Require(re.free_tie_ratio() > 0 && re.free_tie_ratio() <= 1, where, "refinement.free_tie_ratio",
          "must be in (0, 1]");

  Require(o.coordinator().journal().size() <= 4096, where, "coordinator.journal",
          "must be at most 4096 characters");
  Require(o.security().dir().size() <= 4096, where, "security.dir",
          "must be at most 4096 characters");

  const auto& co = o.confidence();
  Require(co.threshold() >= 0 && co.threshold() <= 1, where, "confidence.threshold",
          "must be in [0, 1]");
  Require(co.weights_size() == static_cast<int>(std::size(kConfidenceWeights)), where,
          "confidence.weights",
          "must be " + std::to_string(std::size(kConfidenceWeights)) +
              " numbers (bias, then one per feature)");
  for (double w : co.weights()) {
    Require(std::isfinite(w), where, "confidence.weights", "must be finite");
  }
  Require(co.same_answer_fraction() >= 0 && co.same_answer_fraction() <= 1, where,
          "confidence.same_answer_fraction", "must be in [0, 1]");
  const auto& knots = co.calibration();
  Require(knots.size() % 2 == 0, where, "confidence.calibration",
          "must be (model output, probability) pairs");
  for (int k = 0; k < knots.size(); ++k) {
    Require(knots[k] >= 0 && knots[k] <= 1, where, "confidence.calibration",
            "values must be in [0, 1]");
    Require(k < 2 || knots[k] >= knots[k - 2], where, "confidence.calibration",
            "must ascend in both the model output and the probability");
  }

  const auto& fo = o.formats();
  Require(fo.min_side_px() >= 1 && fo.min_side_px() <= 4096, where, "formats.min_side_px",
          "must be in [1, 4096]");
  Require(fo.max_file_bytes() >= 1024 && fo.max_file_bytes() <= (uint64_t{4} << 30), where,
          "formats.max_file_bytes", "must be in [1024, 4 GiB]");
  Require(fo.svg_pixels_per_px() >= 0 && fo.svg_pixels_per_px() <= 100, where,
          "formats.svg_pixels_per_px", "must be in [0, 100]");
  Require(fo.svg_max_side_px() >= 16 && fo.svg_max_side_px() <= 46340, where,
          "formats.svg_max_side_px", "must be in [16, 46340]");
  Require(fo.svg_curve_tolerance_px() >= 0.01 && fo.svg_curve_tolerance_px() <= 10, where,
          "formats.svg_curve_tolerance_px", "must be in [0.01, 10]");
  Require(fo.svg_max_elements() >= 1 && fo.svg_max_elements() <= 10000000, where,
          "formats.svg_max_elements", "must be in [1, 10000000]");
  Require(fo.svg_max_depth() >= 1 && fo.svg_max_depth() <= 1000, where, "formats.svg_max_depth",
          "must be in [1, 1000]");
  Require(fo.svg_max_segments() >= 1 && fo.svg_max_segments() <= 100000000, where,
          "formats.svg_max_segments", "must be in [1, 100000000]");
}

proto::InterpreterOptions MapReadingOptions(const proto::InterpreterOptions& pair, MapRole role) {
  proto::InterpreterOptions one = pair;
  const uint32_t pool =
      role == MapRole::kSource ? pair.source_pooling() : pair.destination_pooling();
  if (pool > 1) one.set_downsampling(std::max<uint32_t>(1, pair.downsampling()) * pool);
  one.clear_source_pooling();
  one.clear_destination_pooling();
  return one;
}

}  // namespace mapalign
