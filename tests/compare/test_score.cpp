// compare score: an outside output against a reference, by hand on tiny images.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>

#include "compare/score.h"
#include "core/util/error.h"
#include "core/util/preview.h"
#include "support/png_read.h"

using namespace bs;
using namespace bs::cmp;

namespace {
// 3 x 2 reference with values 1..6 and variances v_i = 0.01 i.
Image reference(const std::string& channel) {
  Image r(3, 2);
  auto& v = r.add_channel(channel);
  auto& var = r.add_channel(channel + ".var");
  for (size_t i = 0; i < v.size(); ++i) {
    v[i] = static_cast<float>(i + 1);
    var[i] = 0.01f * static_cast<float>(i + 1);
  }
  r.meta["scene"] = R"({"medium": {"sigma_t": 1}, "camera": {"width": 3}, "narrowbeam": {"steps": 8}})";
  return r;
}
Image candidate(const std::string& channel, const std::vector<float>& values) {
  Image c(3, 2);
  c.add_channel(channel) = values;
  return c;
}
}  // namespace

TEST_CASE("score: an image candidate under another channel name, by hand", "[compare][score]") {
  const Image ref = reference("medium");
  // Off by +1 in pixel 5 (value 6) only.
  const Image cand = candidate("Y", {1, 2, 3, 4, 5, 7});
  ScoreOptions o;
  o.channel = "Y";
  o.time_s = 0.25;
  const Score s = score_outputs(ref, cand, o);
  CHECK(s.kind == OutputKind::Image);
  CHECK(s.m.elements == 6);
  const double norm = std::sqrt(91.0);  // 1 + 4 + ... + 36
  CHECK(s.m.rel_rms == Approx(1 / norm).epsilon(1e-12));
  CHECK(s.m.noise_floor == Approx(std::sqrt(0.21) / norm).epsilon(1e-6));
  CHECK(s.m.max_rel == Approx(1.0 / 6.0).epsilon(1e-7));
  CHECK(s.warnings.empty());
  // The maps: error and z only where the candidate differs.
  const auto& err = s.maps.channel("error");
  const auto& z = s.maps.channel("z");
  for (size_t i = 0; i < 5; ++i) CHECK(err[i] == 0);
  CHECK(err[5] == 1.0f);
  CHECK(z[5] == Approx(1 / std::sqrt(0.06)).epsilon(1e-6));
  CHECK(s.maps.channel("rel_error")[5] == Approx(1.0 / 6.0).epsilon(1e-6));
  const auto j = score_json(s, o);
  CHECK(j.at("rel_rms").get<double>() == s.m.rel_rms);
  CHECK(j.at("wall_time_s").get<double>() == 0.25);
  CHECK(j.at("method_noise").is_null());  // the candidate has no variance
  CHECK(j.at("candidate_channel") == "Y");
}

TEST_CASE("score: a Psi grid leaves out the axis column, and the kind comes from the reference", "[compare][score]") {
  const Image ref = reference("psi");
  // Wrong only on the axis (column 0 of each row): not scored.
  const Image cand = candidate("psi", {100, 2, 3, -50, 5, 6});
  const Score s = score_outputs(ref, cand, {});
  CHECK(s.kind == OutputKind::Psi);
  CHECK(s.m.elements == 4);
  CHECK(s.m.rel_rms == 0);
  CHECK(s.maps.channel("scored") == std::vector<float>{0, 1, 1, 0, 1, 1});
  CHECK(s.maps.channel("rel_error")[0] == 0);  // outside the region
  ScoreOptions all;
  all.metrics.psi_axis_bins = 0;
  CHECK(score_outputs(ref, cand, all).m.rel_rms > 1);
}

TEST_CASE("score: a broken candidate is never accurate", "[compare][score]") {
  const Image ref = reference("medium");
  const Score s = score_outputs(ref, candidate("medium", {1, 2, NAN, 4, 5, 6}), {});
  CHECK(s.m.non_finite == 1);
  CHECK(std::isnan(s.m.rel_rms));
  CHECK(s.m.above_noise);
  CHECK(score_json(s, {}).at("rel_rms").is_null());
}

TEST_CASE("score: mismatches are refused with what differs, warnings for what may", "[compare][score]") {
  const Image ref = reference("medium");
  auto message = [&](const Image& cand, const ScoreOptions& o) {
    try {
      (void)score_outputs(ref, cand, o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  Image wide(4, 2);
  wide.add_channel("medium");
  CHECK(message(wide, {}).find("candidate is 4 x 2, the reference 3 x 2") != std::string::npos);
  CHECK(message(candidate("R", {1, 2, 3, 4, 5, 6}), {}).find("has no channel 'medium' (it has: R)") != std::string::npos);
  ScoreOptions bad;
  bad.kind = "video";
  CHECK(message(candidate("medium", {1, 2, 3, 4, 5, 6}), bad).find("--kind video") != std::string::npos);
  ScoreOptions psi;
  psi.kind = "psi";
  CHECK(message(candidate("psi", {1, 2, 3, 4, 5, 6}), psi).find("reference has no channel 'psi'") != std::string::npos);

  // Same scene but other method settings: no warning. Another medium: a warning.
  Image same = candidate("medium", {1, 2, 3, 4, 5, 6});
  same.meta["scene"] = R"({"medium": {"sigma_t": 1}, "camera": {"width": 3}, "narrowbeam": {"steps": 64}})";
  CHECK(score_outputs(ref, same, {}).warnings.empty());
  Image other = same;
  other.meta["scene"] = R"({"medium": {"sigma_t": 2}, "camera": {"width": 3}})";
  CHECK(score_outputs(ref, other, {}).warnings.size() == 1);
  // A reference without variance: scored, with a warning about the floor.
  Image plain = candidate("medium", {1, 2, 3, 4, 5, 6});
  const Score s = score_outputs(plain, same, {});
  CHECK(s.m.noise_floor == 0);
  REQUIRE(s.warnings.size() == 1);
  CHECK(s.warnings[0].find("noise floor counts as 0") != std::string::npos);
}

TEST_CASE("score: the map's PNG shows reference, candidate and error on their scales", "[compare][score]") {
  const Image ref = reference("medium");
  // Pixel 5 too bright, pixel 0 too dark, the rest exact.
  const Image cand = candidate("Y", {0.5f, 2, 3, 4, 5, 7});
  ScoreOptions o;
  o.channel = "Y";
  const Score s = score_outputs(ref, cand, o);
  const test::DecodedPng png = test::decode_png(encode_score_png(ref, cand, s, "map.png"));
  REQUIRE(png.channels == 3);
  // Three panels of 3 x 2 pixels left to right, each as wide as the image
  // with its bar, 6 pixels apart.
  const Scale values = log_scale_of(ref.channel("medium"));
  const int panel_w = with_colour_bar(false_colour(ref.channel("medium"), 3, 2, values), values).width;
  const auto pixel = [&](int panel, int x, int y) {
    const unsigned char* p = &png.px[3 * (static_cast<size_t>(y) * png.width + panel * (panel_w + 6) + x)];
    return std::array<int, 3>{p[0], p[1], p[2]};
  };
  const auto colour = [](Colour c) {
    return std::array<int, 3>{static_cast<int>(std::lround(255 * std::clamp(c.r, 0.0, 1.0))),
                              static_cast<int>(std::lround(255 * std::clamp(c.g, 0.0, 1.0))),
                              static_cast<int>(std::lround(255 * std::clamp(c.b, 0.0, 1.0)))};
  };
  for (int i = 0; i < 6; ++i) {
    const int x = i % 3, y = i / 3;
    INFO("pixel " << i);
    CHECK(pixel(0, x, y) == colour(values.colour(values.t_of(ref.channel("medium")[i]))));
    CHECK(pixel(1, x, y) == colour(values.colour(values.t_of(cand.channel("Y")[i]))));
  }
  // The error panel: grey where exact, red where too bright, blue where too dark.
  const std::array<int, 3> grey = colour(diverging(0.5));
  for (int i = 1; i < 5; ++i) CHECK(pixel(2, i % 3, i / 3) == grey);
  const auto hot = pixel(2, 2, 1), cold = pixel(2, 0, 0);
  CHECK(hot[0] > hot[2]);
  CHECK(cold[2] > cold[0]);
}
