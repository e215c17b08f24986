#pragma once
// `compare score`: one outside renderer's output against a reference, with the
// metrics of a sweep's result row (metrics.h, docs/compare-output.md). This is
// how a method that is not built into beamshaft is held against the ground
// truth: render the scene's camera (or Psi grid) with it, write an EXR, score.
//
// The reference is a beamshaft output (pathtracer, photon_count, or any
// `reference_output` of a compare run): its value channel is "medium" for
// images and "psi" for Psi grids, with "<channel>.var" for the noise floor.
// The candidate may name its value channel differently (e.g. "Y" or "R").
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/util/image.h"
#include "metrics.h"

namespace bs::cmp {

struct ScoreOptions {
  std::string kind;     // "image" | "psi"; "" = "psi" if the reference has channel psi, else "image"
  std::string channel;  // candidate's value channel; "" = the kind's (medium | psi)
  MetricsSpec metrics;
  double time_s = std::numeric_limits<double>::quiet_NaN();  // candidate's run time as measured by the user (s)
};

struct Score {
  OutputKind kind = OutputKind::Image;
  std::string ref_channel, cand_channel;
  Region region;
  Metrics m;
  bool ref_has_var = false, cand_has_var = false;
  std::vector<std::string> warnings;  // things worth knowing that do not stop the score
  // Per-element maps for looking at: "error" (x - ref), "rel_error" (as max_rel,
  // 0 outside the region), "z" ((x - ref) / sqrt(var_ref + var_x), 0 where both
  // variances are 0), "scored" (1 inside the region).
  Image maps;
};

// Throws InputError for a mismatch (size, missing channel, unknown kind).
Score score_outputs(const Image& ref, const Image& cand, const ScoreOptions& o);

// The PNG written beside --map's EXR, for looking at: reference | candidate
// (cubehelix on one log scale, the reference's) | error (blue below, red
// above the reference, +-99th percentile of |error| over the scored region),
// each panel with its colour bar (core/util/preview.h).
std::vector<unsigned char> encode_score_png(const Image& ref, const Image& cand, const Score& s, const std::string& path);

// The score as JSON: the result-row metrics plus kind, channels, region,
// elements, time and warnings. Non-finite numbers are null.
nlohmann::json score_json(const Score& s, const ScoreOptions& o);

}  // namespace bs::cmp
