// `mapalign eval --gt GT.json`: aligns every selected ground-truth pair, each map interpreted
// once, writes results.jsonl for evaluate.py and prints evaluate.py's table.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include "calibration.h"
#include "evaluation.h"
#include "mapalign/coordinator.h"
#include "mapalign/formats.h"
#include "mapalign/interpreter.h"
#include "result_json.h"
#include "subcommand.h"

namespace mapalign::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct EvalFlags {
  std::string gt, pairs = "all", out, config, prefer_ext, plot;
  int threads = -1;
  bool quiet = false;
  bool progress = false;
};

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// --prefer-ext svg: every map that has a file of the same name with that extension beside it
// is read from that file instead (e.g. a layout's SVG drawing instead of its PNG export).
void PreferExtension(GroundTruth* gt, const std::string& extension) {
  for (auto& [name, path] : gt->maps) {
    const std::filesystem::path file(gt->MapPath(name));
    const std::filesystem::path other = std::filesystem::path(file).replace_extension(extension);
    std::error_code ec;
    if (std::filesystem::is_regular_file(other, ec)) {
      path = std::filesystem::path(path).replace_extension(extension).string();
    }
  }
}

int RunEval(const EvalFlags& f) {
  const proto::AlignOptions options = LoadConfig(f.config, f.threads);
  GroundTruth gt = LoadGroundTruth(f.gt);
  if (!f.prefer_ext.empty()) PreferExtension(&gt, f.prefer_ext);
  const std::vector<GtPair> pairs = SelectPairs(gt, f.pairs);
  if (pairs.empty()) throw Error(Error::Kind::kInput, f.gt + ": no pair of kind " + f.pairs);

  std::unique_ptr<std::ofstream> out;
  if (!f.out.empty()) {
    out = std::make_unique<std::ofstream>(f.out, std::ios::binary | std::ios::trunc);
    if (!*out) throw Error(Error::Kind::kInput, f.out + ": cannot open for writing");
  }
  // Progress on stderr: a live line on a terminal; elsewhere (a log, a pipe) or with
  // --progress, one line per pair once it is judged (none with --quiet unless --progress).
  const bool live = isatty(fileno(stderr)) && !f.progress;
  const bool per_pair = !live && (f.progress || !f.quiet);
  const bool progress = live;

  // Each map is looked at once and interpreted once per reading its pairs need; a pair's time
  // is what `mapalign align` would spend on it (both maps read as they are, or their details
  // taken first: LookAt; each read again as the pair reads it if that is otherwise; then
  // hypothesize, score, select), without reading the files. A map that cannot be read fails
  // its pairs (null matrix) without stopping the others; the exit code says so at the end.
  struct Looked {
    MapDetail detail;
    std::optional<MapFrame> frame;  // for the scale window (OptionsForFrames)
    double seconds = 0;             // the detail, or the reading as given
    bool read = false;              // read as given (LookAt)
  };
  // By map and how it is read (PairReading).
  using Reading = std::pair<std::string, std::pair<uint32_t, uint32_t>>;
  std::map<Reading, Looked> looked;
  std::map<Reading, Arrangement> cache;
  std::map<Reading, double> interpret_seconds;
  std::map<std::string, std::string> unreadable;  // map name -> why
  size_t scaled_by_resolutions = 0;       // pairs whose scale window the maps' resolutions set
  size_t scaled_by_open_space = 0;        // pairs whose window their open spaces widened
  size_t upsampled = 0, downsampled = 0;  // pairs read upsampled, pooled
  size_t pooled_alone = 0;                // pairs of which one map is pooled more than the other
  auto key = [](const std::string& name, const proto::InterpreterOptions& reading) {
    const ReadingScale scale = ReadingScaleOf(reading);
    return Reading{name, {scale.up, scale.down}};
  };
  auto load = [&](const std::string& name) -> std::optional<LoadedMap> {
    if (unreadable.count(name)) return std::nullopt;
    try {
      return LoadMapFile(gt.MapPath(name), options);
    } catch (const Error& e) {
      if (e.kind() != Error::Kind::kInput) throw;
      unreadable[name] = e.what();
      std::fprintf(stderr, "%smapalign: eval: %s (its pairs count as failures)\n",
                   progress ? "\r\033[K" : "", e.what());
      return std::nullopt;
    }
  };
  auto interpret = [&](const std::string& name, const MapImage& image,
                       const proto::InterpreterOptions& reading) -> const Arrangement* {
    const auto start = Clock::now();
    Arrangement a = Interpret(image, reading);
    interpret_seconds[key(name, reading)] = SecondsSince(start);
    return &cache.emplace(key(name, reading), std::move(a)).first->second;
  };
  auto looked_at = [&](const std::string& name,
                       const proto::InterpreterOptions& as_given) -> const Looked* {
    auto it = looked.find(key(name, as_given));
    if (it != looked.end()) return &it->second;
    const std::optional<LoadedMap> map = load(name);
    if (!map) return nullptr;
    const auto start = Clock::now();
    FirstLook look = LookAt(map->image, as_given);
    Looked l{look.detail, map->frame, SecondsSince(start), look.arrangement.has_value()};
    if (l.read) {
      interpret_seconds[key(name, as_given)] = l.seconds;
      cache.emplace(key(name, as_given), std::move(*look.arrangement));
    }
    return &looked.emplace(key(name, as_given), std::move(l)).first->second;
  };
  auto interpreted_map = [&](const std::string& name,
                             const proto::InterpreterOptions& reading) -> const Arrangement* {
    auto it = cache.find(key(name, reading));
    if (it != cache.end()) return &it->second;
    const std::optional<LoadedMap> map = load(name);
    return map ? interpret(name, map->image, reading) : nullptr;
  };
  // What `align` spends on reading one map of a pair.
  auto reading_seconds = [&](const Looked& l, const std::string& name,
                             const proto::InterpreterOptions& as_given,
                             const proto::InterpreterOptions& reading) {
    if (l.read && key(name, reading) == key(name, as_given)) return l.seconds;
    return l.seconds + interpret_seconds.at(key(name, reading));
  };
  const proto::InterpreterOptions src_as_given =
      MapReadingOptions(options.interpreter(), MapRole::kSource);
  const proto::InterpreterOptions dst_as_given =
      MapReadingOptions(options.interpreter(), MapRole::kDestination);

  std::vector<Verdict> verdicts;
  std::vector<CalibrationPoint> calibration;
  std::vector<double> pair_seconds, align_seconds;
  std::string slowest;
  double slowest_seconds = -1;
  for (size_t k = 0; k < pairs.size(); ++k) {
    const GtPair& p = pairs[k];
    if (progress) {
      std::fprintf(stderr, "\r\033[K[%zu/%zu] %s -> %s", k + 1, pairs.size(), p.src.c_str(),
                   p.dst.c_str());
      std::fflush(stderr);
    }
    const Looked* src_looked = looked_at(p.src, src_as_given);
    const Looked* dst_looked = looked_at(p.dst, dst_as_given);
    const Arrangement* src = nullptr;
    const Arrangement* dst = nullptr;
    proto::InterpreterOptions src_reading, dst_reading;
    proto::AlignOptions job;
    if (src_looked != nullptr && dst_looked != nullptr) {
      const MapDetail &src_detail = src_looked->detail, &dst_detail = dst_looked->detail;
      const proto::AlignOptions framed =
          OptionsForFrames(options, src_looked->frame, dst_looked->frame);
      const proto::AlignOptions windowed = WindowAboutOpenSpace(framed, src_detail, dst_detail);
      const bool moved =
          windowed.hypothesizer().min_scale() != options.hypothesizer().min_scale() ||
          windowed.hypothesizer().max_scale() != options.hypothesizer().max_scale();
      scaled_by_resolutions += moved && framed.hypothesizer().open_space_scale_ratio() == 0;
      scaled_by_open_space += moved && framed.hypothesizer().open_space_scale_ratio() > 0;
      job = PairOptions(framed, src_detail, dst_detail);
      const ReadingScale scale = ReadingScaleOf(job.interpreter());
      upsampled += scale.up > 1;
      downsampled += scale.down > 1;
      pooled_alone += scale.src_pool != scale.dst_pool;
      src_reading = MapReadingOptions(job.interpreter(), MapRole::kSource);
      dst_reading = MapReadingOptions(job.interpreter(), MapRole::kDestination);
      src = interpreted_map(p.src, src_reading);
      dst = interpreted_map(p.dst, dst_reading);
    }
    const auto start = Clock::now();
    AlignmentResult r;
    if (src != nullptr && dst != nullptr) r = AlignArrangements(*src, *dst, job);
    const double align = SecondsSince(start);
    double seconds = align;
    if (src != nullptr && dst != nullptr) {
      seconds += reading_seconds(*src_looked, p.src, src_as_given, src_reading) +
                 reading_seconds(*dst_looked, p.dst, dst_as_given, dst_reading);
    }
    if (seconds > slowest_seconds) {
      slowest_seconds = seconds;
      slowest = p.src + "->" + p.dst;
    }
    pair_seconds.push_back(seconds);
    align_seconds.push_back(align);
    // The method's answer is judged, whatever its confidence; the confidence is judged apart.
    std::optional<Transform> estimate;
    if (r.has_estimate) estimate = r.transform;
    verdicts.push_back(Judge(p, estimate));
    verdicts.back().seconds = seconds;
    calibration.push_back({r.has_estimate ? r.confidence : 0.0, verdicts.back().success});
    if (per_pair) {
      std::fprintf(stderr, "eval [%zu/%zu] %s -> %s: %s, %.3f s\n", k + 1, pairs.size(),
                   p.src.c_str(), p.dst.c_str(),
                   verdicts.back().success ? "success"
                   : r.has_estimate        ? "failure"
                                           : "failure (no alignment)",
                   seconds);
      std::fflush(stderr);
    }
    if (out) {
      const ConfidenceFeatures& c = r.features;
      *out << "{\"src\":" << JsonString(p.src) << ",\"dst\":" << JsonString(p.dst)
           << ",\"matrix\":" << (r.has_estimate ? MatrixJson(r.transform) : "null")
           << ",\"env\":" << JsonString(p.env) << ",\"kind\":" << JsonString(p.kind)
           << ",\"status\":" << JsonString(r.aligned ? "ok" : "no_alignment")
           << ",\"score\":" << JsonNumber(r.score) << ",\"confidence\":" << JsonNumber(r.confidence)
           << ",\"success\":" << (verdicts.back().success ? "true" : "false") << ",\"features\":["
           << JsonNumber(c.quality) << "," << JsonNumber(c.score) << "," << JsonNumber(c.runner_up)
           << "," << JsonNumber(c.wall_forward) << "," << JsonNumber(c.wall_reverse) << ","
           << JsonNumber(c.inside) << "," << JsonNumber(c.support) << "," << JsonNumber(c.faces)
           << "," << JsonNumber(c.conflict) << "," << JsonNumber(c.rival_conflict) << ","
           << JsonNumber(c.reverse_conflict) << "," << JsonNumber(c.dst_structure) << "]"
           << ",\"seconds\":" << JsonNumber(seconds) << "}\n";
      out->flush();
    }
  }
  if (progress) std::fprintf(stderr, "\r\033[K");
  if (out) {
    out->close();
    if (!*out) throw Error(Error::Kind::kInput, f.out + ": write failed");
  }

  std::vector<double> interpretations;
  for (const auto& [reading, seconds] : interpret_seconds) interpretations.push_back(seconds);
  char times[512];
  std::snprintf(times, sizeof(times),
                "seconds per pair (interpret both maps + align): median %.3f, max %.3f (%s); "
                "align only: median %.3f; interpretation per map: median %.3f (%zu readings)\n",
                Median(pair_seconds), slowest_seconds, slowest.c_str(), Median(align_seconds),
                Median(interpretations), interpretations.size());
  std::string extra = times;
  if (upsampled > 0) {
    extra += "read upsampled (interpreter.upsampling): " + std::to_string(upsampled) + " of " +
             std::to_string(pairs.size()) + " pairs\n";
  }
  if (downsampled > 0) {
    extra += "read pooled (interpreter.downsampling): " + std::to_string(downsampled) + " of " +
             std::to_string(pairs.size()) + " pairs\n";
  }
  if (pooled_alone > 0) {
    extra +=
        "read with one map pooled further (interpreter.source_pooling, destination_pooling): " +
        std::to_string(pooled_alone) + " of " + std::to_string(pairs.size()) + " pairs\n";
  }
  if (scaled_by_resolutions > 0) {
    extra += "scale window from the maps' resolutions (hypothesizer.scale_about_resolutions): " +
             std::to_string(scaled_by_resolutions) + " of " + std::to_string(pairs.size()) +
             " pairs\n";
  }
  if (scaled_by_open_space > 0) {
    extra +=
        "scale window widened about the maps' open spaces "
        "(hypothesizer.open_space_scale_ratio): " +
        std::to_string(scaled_by_open_space) + " of " + std::to_string(pairs.size()) + " pairs\n";
  }
  const double threshold = options.confidence().threshold();
  std::fputs(Report(verdicts, f.quiet, extra + CalibrationReport(calibration, threshold)).c_str(),
             stdout);
  if (!f.plot.empty()) WriteReliabilityPlot(calibration, threshold, f.plot);
  if (!unreadable.empty()) {
    std::fprintf(stderr, "mapalign: eval: %zu map(s) could not be read; their pairs failed\n",
                 unreadable.size());
    return kExitInput;
  }
  return kExitOk;
}

Runner SetupEval(CLI::App* cmd) {
  auto f = std::make_shared<EvalFlags>();
  cmd->add_option("--gt", f->gt, "ground truth (e.g. /work/shared/halmstad/gt.json)")->required();
  cmd->add_option("--pairs", f->pairs, "which pairs")
      ->check(CLI::IsMember({"sensor-layout", "sensor-sensor", "all"}));
  cmd->add_option("--out", f->out,
                  "write results.jsonl lines {src, dst, matrix, status, confidence, success, "
                  "features, ...} here (evaluate.py reads them)");
  cmd->add_option("--plot", f->plot,
                  "write the reliability plot (confidence bins vs observed success) to this PNG");
  cmd->add_option("--config", f->config, "text-format options (configs/default.textproto)");
  cmd->add_option("--threads", f->threads, "scorer threads (0 = all cores); overrides the config")
      ->check(CLI::Range(0, 256));
  cmd->add_option("--prefer-ext", f->prefer_ext,
                  "read each map from the file of the same name with this extension where one "
                  "exists (e.g. svg: the layouts' vector drawings)");
  cmd->add_flag("--quiet", f->quiet,
                "no per-pair lines, only the table (and no progress lines on stderr)");
  cmd->add_flag("--progress", f->progress,
                "one progress line per pair on stderr (the default when stderr is not a "
                "terminal; on a terminal a single live line)");
  return [f] { return RunEval(*f); };
}

}  // namespace

MAPALIGN_REGISTER_SUBCOMMAND(eval, "align every ground-truth pair and print the success table",
                             SetupEval);

}  // namespace mapalign::cli
