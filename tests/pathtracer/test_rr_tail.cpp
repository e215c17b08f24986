// The camera walk's tail roulette (options.h rr_tail_depth / rr_tail): from
// a depth on, the survival probability q is multiplied by a factor, and the
// walk's throughput divided by the same q. Unbiased only if the q that decides
// survival is the q the throughput and the last-vertex strategies' densities
// (integrator.cpp connect_medium: o.q * segment) see. Test: the whole-path
// MIS scene (every technique on: camera paths, light tracing, joins) with a
// tail far stronger than the bench's (from the third event on, x 0.6) against
// the same estimator without it, per pixel (Sidak-corrected z-test) and on the
// image sum, fixed seeds. The test's power: the paths the tail touches (three
// and more events) are shown to be many standard errors of the image sum, so a
// tail whose weight did not match its q would be seen. (Not stronger: the
// survivors' weight grows by albedo / F per event, so a tail like x 0.3 from
// the second event makes the estimate heavy-tailed, its per-pixel variance
// estimate unreliable, and a z-test of it meaningless.)
#include <catch2/catch.hpp>

#include <cstdio>

#include "pt_test_util.h"
#include "support/stats.h"

using namespace bs;
using namespace bs::pt;

namespace {

PathTracerOptions options(int tail_depth, double tail) {
  PathTracerOptions o = ptt::agreement_options("dist+eq+lt+join");
  o.rr_tail_depth = tail_depth;
  o.rr_tail = tail;
  return o;
}

}  // namespace

TEST_CASE("Camera tail roulette: unbiased against the estimator without it", "[pathtracer][agreement]") {
  const Scene sc = ptt::mis_slab_scene();
  const Image ref = ptt::render(sc, options(0, 0.5), 4096, 61).out;
  const Image tail = ptt::render(sc, options(3, 0.6), 8192, 62).out;
  CHECK(tail.meta.count("pt.rr_tail") == 1);
  CHECK(ref.meta.count("pt.rr_tail") == 0);  // off: pt-4's options, its files keep resuming
  for (const std::string ch : {"single", "multiple"}) ptt::check_agreement(ref, tail, ch, "tail roulette");
  // Power: what paths of three or more events add (all the tail acts on) is
  // many standard errors, so mis-weighting it would fail the sums above.
  PathTracerOptions two = options(0, 0.5);
  two.max_depth = 2;
  const Image short_paths = ptt::render(sc, two, 1024, 63).out;
  const auto [a, sa] = ptt::image_sum(tail, "multiple");
  const auto [b, sb] = ptt::image_sum(short_paths, "multiple");
  INFO("multiple: all depths " << a << " +- " << sa << ", two events only " << b << " +- " << sb);
  CHECK(a - b > 20 * std::sqrt(sa * sa + sb * sb));
}

TEST_CASE("Camera tail roulette: its options are validated", "[pathtracer]") {
  const Scene sc = ptt::mis_slab_scene();
  CHECK_THROWS(ptt::render(sc, options(-1, 0.5), 1));
  CHECK_THROWS(ptt::render(sc, options(4, 0.0), 1));
  CHECK_THROWS(ptt::render(sc, options(4, 1.5), 1));
}
