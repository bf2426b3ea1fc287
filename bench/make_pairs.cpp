// Writes a set of generated alignment pairs (tests/support/pair_generator.h) as a ground-truth
// directory that `mapalign eval --gt OUT/gt.json` and align_bench read: maps/*.png + gt.json.
//
// usage: make_pairs OUT_DIR [--count N] [--seed S] [--styles
// rooms,identical,two_angles,ring_hall,curved_wing]
//                   [--layout NAME=FILE]... [--ambiguous] [--white | --black] [--noise F]
//                   [--blur SIGMA] [--symbols] [--hollow] [--bend DEG] [--scales LO,HI]
//                   [--ros-maps] [--shrink N]
//   N pairs per style (default 20) from procedural plans, and N per --layout from that image
//   (e.g. a dev building's layout: furnished, cropped and warped copies of it). The env of a
//   pair is its style or layout name; its kind is "furnished->layout". Same seed, same set.
//   Crops that fit another place of the plan as well as their own are drawn again unless
//   --ambiguous; every pair records that best other fit ("other_agreement"). --white draws both
//   maps on white (no unknown space anywhere), as drawing programs export plans; --black draws
//   the source's unknown space black (a crop turned with a black fill). --noise sets the
//   fraction of the source's seen pixels flipped to random wall or free (default 0.002).
//   --blur blurs both maps by a Gaussian of SIGMA px (anti-aliased or scanned drawings).
//   --hollow draws the plan's walls as outlines (two 1 px edges, white between), as CAD does.
//   --bend bends the source as a SLAM map drifts, its heading turning steadily by half to all of
//   DEG degrees across it along an axis of its own: the truth is the least-squares similarity
//   of the keypoints and rms_residual what it leaves (the Halmstad set's convention).
//   --symbols draws procedural plans as architects do: door leaves and swing arcs, windows,
//   room labels (in both maps: the source is made from the plan). --scales sets the range the
//   source is scaled in (default 0.7,1.4). --ros-maps writes every map as a ROS map (YAML +
//   PGM) instead of a PNG: the plan at 0.05 m a pixel, the source at the resolution that makes
//   the truth's scale, off by up to 3 % (a SLAM map's own scale error). --shrink N draws both
//   maps at 1/N of their resolution (each N x N block a wall if any of it is, else free if
//   mostly free, else unknown): buildings whose rooms span few pixels (a coarse grid, a small
//   scan).
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "floor_plan.h"
#include "gt_json.h"
#include "mapalign/formats.h"
#include "mapalign/options.h"
#include "pair_generator.h"

namespace {

using namespace mapalign;
using bench::Points;
using namespace mapalign::testing;

[[noreturn]] void Usage(const std::string& why) {
  std::fprintf(
      stderr,
      "make_pairs: %s\nusage: make_pairs OUT_DIR [--count N] [--seed S] "
      "[--styles rooms,identical,two_angles,ring_hall,curved_wing] [--layout NAME=FILE]... "
      "[--ambiguous] [--white | --black] [--noise F] [--blur SIGMA] [--symbols] [--hollow]\n"
      "                  [--bend DEG] [--scales LO,HI] [--ros-maps] [--shrink N]\n",
      why.c_str());
  std::exit(2);
}

// Each n x n block: a wall if any pixel of it is one, else free if mostly free, else unknown.
MapImage Shrunk(const MapImage& map, int n) {
  MapImage out;
  out.width = map.width / n;
  out.height = map.height / n;
  out.pixels.resize(static_cast<size_t>(out.width) * out.height);
  for (int y = 0; y < out.height; ++y) {
    for (int x = 0; x < out.width; ++x) {
      int darkest = 255, free = 0;
      for (int dy = 0; dy < n; ++dy) {
        for (int dx = 0; dx < n; ++dx) {
          const int v = map.at(x * n + dx, y * n + dy);
          darkest = std::min(darkest, v);
          free += v > 200;
        }
      }
      out.pixels[static_cast<size_t>(y) * out.width + x] =
          darkest < 100 ? 0 : (2 * free >= n * n ? 255 : 127);
    }
  }
  return out;
}

// The pair drawn at 1/n: block b's centre is pixel n b + (n - 1) / 2 of the map as drawn.
void Shrink(int n, GeneratedPair* pair) {
  const Transform to_drawn = BlockScaling(n);
  Transform to_shrunk;
  Invert(to_drawn, &to_shrunk);
  pair->src = Shrunk(pair->src, n);
  pair->dst = Shrunk(pair->dst, n);
  pair->truth = Compose(to_shrunk, Compose(pair->truth, to_drawn));
  for (auto* points : {&pair->src_keypoints, &pair->dst_keypoints}) {
    for (Point& p : *points) p = to_shrunk.Apply(p);
  }
  pair->rms_residual /= n;
}

std::string Matrix(const Transform& t) {
  char buffer[320];
  std::snprintf(buffer, sizeof(buffer), "[[%.17g, %.17g, %.17g], [%.17g, %.17g, %.17g], [0, 0, 1]]",
                t.m[0], t.m[1], t.m[2], t.m[3], t.m[4], t.m[5]);
  return buffer;
}

constexpr double kPlanResolution = 0.05;  // m a pixel, of the plans written as ROS maps

struct Source {
  std::string env;
  MapImage plan;  // empty: a procedural plan per pair
  PlanStyle style = PlanStyle::kRooms;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argv[1][0] == '-') Usage("OUT_DIR first");
  const std::filesystem::path out = argv[1];
  int count = 20;
  unsigned seed = 1;
  std::vector<Source> sources;
  std::string styles = "rooms,identical,two_angles";
  std::vector<std::pair<std::string, std::string>> layouts;
  bool ambiguous = false, white = false, black = false, symbols = false, hollow = false,
       ros_maps = false;
  double min_scale = PairRecipe().min_scale, max_scale = PairRecipe().max_scale;
  double noise = PairRecipe().noise_fraction;
  double blur = 0, bend = 0;
  int shrink = 1;
  for (int i = 2; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--ambiguous" || flag == "--symbols" || flag == "--hollow" ||
        flag == "--ros-maps") {
      (flag == "--ambiguous" ? ambiguous
       : flag == "--symbols" ? symbols
       : flag == "--hollow"  ? hollow
                             : ros_maps) = true;
      continue;
    }
    if (flag == "--white" || flag == "--black") {
      if (white || black) Usage("--white and --black: one surround only");
      (flag == "--white" ? white : black) = true;
      continue;
    }
    if (i + 1 >= argc) Usage(flag + " needs a value");
    const std::string value = argv[++i];
    if (flag == "--count") {
      count = std::atoi(value.c_str());
      if (count < 1) Usage("--count takes a positive number");
    } else if (flag == "--seed") {
      seed = static_cast<unsigned>(std::strtoul(value.c_str(), nullptr, 10));
    } else if (flag == "--noise") {
      noise = std::atof(value.c_str());
      if (!(noise >= 0 && noise <= 0.5)) Usage("--noise takes a fraction in [0, 0.5]");
    } else if (flag == "--blur") {
      blur = std::atof(value.c_str());
      if (!(blur >= 0 && blur <= 10)) Usage("--blur takes a sigma in [0, 10] px");
    } else if (flag == "--bend") {
      bend = std::atof(value.c_str());
      if (!(bend >= 0 && bend <= 90)) Usage("--bend takes degrees in [0, 90]");
    } else if (flag == "--scales") {
      if (std::sscanf(value.c_str(), "%lf,%lf", &min_scale, &max_scale) != 2 ||
          !(min_scale > 0 && min_scale <= max_scale && max_scale <= 10)) {
        Usage("--scales takes LO,HI with 0 < LO <= HI <= 10");
      }
    } else if (flag == "--shrink") {
      shrink = std::atoi(value.c_str());
      if (shrink < 1 || shrink > 8) Usage("--shrink takes N in [1, 8]");
    } else if (flag == "--styles") {
      styles = value;
    } else if (flag == "--layout") {
      const size_t eq = value.find('=');
      if (eq == std::string::npos || eq == 0) Usage("--layout takes NAME=FILE");
      layouts.emplace_back(value.substr(0, eq), value.substr(eq + 1));
    } else {
      Usage("unknown flag " + flag);
    }
  }
  for (const PlanStyle style : {PlanStyle::kRooms, PlanStyle::kIdentical, PlanStyle::kTwoAngles,
                                PlanStyle::kRingHall, PlanStyle::kCurvedWing}) {
    const std::string name = PlanStyleName(style);
    if (("," + styles + ",").find("," + name + ",") != std::string::npos) {
      sources.push_back({name, {}, style});
    }
  }
  const proto::AlignOptions options = DefaultOptions();
  for (const auto& [name, file] : layouts) {
    try {
      sources.push_back({name, LoadMapFile(file, options).image, PlanStyle::kRooms});
    } catch (const std::exception& e) {
      std::fprintf(stderr, "make_pairs: %s\n", e.what());
      return 3;
    }
  }

  const double plan_resolution = kPlanResolution * shrink;  // m a pixel of the plan
  std::filesystem::create_directories(out / "maps");
  std::string maps, pairs;
  for (const Source& source : sources) {
    for (int k = 0; k < count; ++k) {
      const unsigned pair_seed = seed * 100003u + static_cast<unsigned>(k) * 131u +
                                 static_cast<unsigned>(std::hash<std::string>{}(source.env) % 997);
      PairRecipe recipe;
      recipe.seed = pair_seed;
      recipe.identifiable_only = !ambiguous;
      recipe.white_surround = white;
      recipe.black_surround = black;
      recipe.noise_fraction = noise;
      recipe.blur_px = blur;
      recipe.hollow_walls = hollow;
      recipe.bend_deg = bend;
      recipe.min_scale = min_scale;
      recipe.max_scale = max_scale;
      // A procedural plan with no crop anyone could place (a building symmetric under a half
      // turn: every part of it fits its opposite part) is drawn again.
      MapImage plan;
      GeneratedPair pair;
      for (unsigned attempt = 0; attempt < (source.plan.pixels.empty() ? 10u : 1u); ++attempt) {
        plan = source.plan.pixels.empty()
                   ? GeneratePlan(source.style, pair_seed + attempt * 7777u, symbols)
                   : source.plan;
        pair = MakePair(plan, recipe);
        if (ambiguous || pair.other_agreement < recipe.max_other_agreement) break;
      }
      if (shrink > 1) Shrink(shrink, &pair);
      char id[64];
      std::snprintf(id, sizeof(id), "%s_%03d", source.env.c_str(), k);
      const std::string src = std::string(id) + "_src", dst = std::string(id) + "_dst";
      // As ROS maps: the source's resolution makes the truth's scale, up to its own error
      // (drawn apart from the pair, so the maps are those of the PNG set).
      std::mt19937 error_rng(pair_seed ^ 0x5bd1e995u);
      const double src_resolution =
          plan_resolution * ToSimilarity(pair.truth).scale *
          (1 + std::uniform_real_distribution<double>(-0.03, 0.03)(error_rng));
      const std::string ext = ros_maps ? ".yaml" : ".png";
      auto write = [&](const MapImage& map, const std::string& name, double resolution) {
        const std::string path = (out / "maps" / (name + ext)).string();
        if (!ros_maps) return WritePng(map, path);
        MapFrame frame;
        frame.resolution = resolution;
        WriteRosMap(path, map, frame);
      };
      write(pair.src, src, src_resolution);
      std::string dst_name = dst;
      if (source.plan.pixels.empty()) {
        write(pair.dst, dst, plan_resolution);
      } else {
        dst_name = source.env + "_layout";
        if (k == 0) write(pair.dst, dst_name, plan_resolution);
      }
      if (!maps.empty()) maps += ",\n";
      maps += "  \"" + src + "\": \"maps/" + src + ext + "\"";
      if (dst_name == dst || k == 0)
        maps += ",\n  \"" + dst_name + "\": \"maps/" + dst_name + ext + "\"";
      if (!pairs.empty()) pairs += ",\n";
      char kept[32], other[32], residual[32];
      std::snprintf(residual, sizeof(residual), "%.4g", pair.rms_residual);
      std::snprintf(kept, sizeof(kept), "%.3f", pair.kept_fraction);
      std::snprintf(other, sizeof(other), "%.3f", pair.other_agreement);
      pairs += "  \"" + src + "->" + dst_name + "\": {\"src\": \"" + src + "\", \"dst\": \"" +
               dst_name + "\", \"env\": \"" + source.env +
               "\", \"kind\": \"furnished->layout\", \"matrix\": " + Matrix(pair.truth) +
               ", \"n_keypoints\": " + std::to_string(pair.src_keypoints.size()) +
               ", \"rms_residual\": " + residual + ", \"kept_fraction\": " + kept +
               ", \"other_agreement\": " + other +
               ", \"src_keypoints\": " + Points(pair.src_keypoints) +
               ", \"dst_keypoints\": " + Points(pair.dst_keypoints) + "}";
    }
  }
  std::ofstream gt(out / "gt.json");
  gt << "{\n\"convention\": \"matrix maps SOURCE pixels to DESTINATION pixels (x = column, y = "
        "row, origin top-left as stored)\",\n\"generator\": \"make_pairs seed "
     << seed << " count " << count
     << (white   ? " white"
         : black ? " black"
                 : "")
     << " noise " << noise << (blur > 0 ? " blur " + std::to_string(blur) : std::string())
     << (symbols ? " symbols" : "") << (hollow ? " hollow" : "")
     << (bend > 0 ? " bend " + std::to_string(bend) : std::string())
     << (ros_maps ? " ros_maps" : "") << (shrink > 1 ? " shrink " + std::to_string(shrink) : "")
     << " scales " << min_scale << "," << max_scale << "\",\n\"maps\": {\n"
     << maps << "\n},\n\"pairs\": {\n"
     << pairs << "\n}\n}\n";
  std::printf("make_pairs: wrote %zu pairs to %s\n", sources.size() * count,
              (out / "gt.json").c_str());
  return 0;
}
