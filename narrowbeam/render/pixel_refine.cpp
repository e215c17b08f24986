#include "render/pixel_refine.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>

#include "core/util/interrupt.h"
#include "core/util/parallel.h"

namespace bs::nb {
namespace {

// Corners (x0, y0) and (x0 + sx, y0 + sy), both inclusive; sx, sy >= 1.
struct Block {
  int x0, y0, sx, sy;
};

enum : uint8_t { kNone = 0, kQueued = 1, kDone = 2 };

class Refiner {
 public:
  Refiner(const Camera& cam, const PixelRefine& spec, const std::function<PixelOut(int, int)>& pixel,
          std::vector<PixelOut>& out)
      : cam_(cam), spec_(spec), pixel_(pixel), out_(out), w_(cam.width()), h_(cam.height()),
        state_(static_cast<size_t>(w_) * h_, kNone) {}

  // Evaluates every queued pixel in parallel (each is written by one task).
  // After an interrupt the pixels not reached go back to kNone.
  void evaluate() {
    std::vector<uint8_t> computed(queue_.size(), 0);
    parallel_for(
        queue_.size(),
        [&](size_t k) {
          if (stopped_.load(std::memory_order_relaxed) || interrupted()) {
            stopped_ = true;
            return;
          }
          const size_t i = queue_[k];
          out_[i] = pixel_(static_cast<int>(i % w_), static_cast<int>(i / w_));
          computed[k] = 1;
        },
        16);
    for (size_t k = 0; k < queue_.size(); ++k) {
      state_[queue_[k]] = computed[k] ? kDone : kNone;
      evaluated_ += computed[k];
    }
    queue_.clear();
  }

  void enqueue(int x, int y) {
    const size_t i = index(x, y);
    if (state_[i] == kNone) state_[i] = kQueued, queue_.push_back(i);
  }

  void enqueue_tests(const Block& b) {
    const int mx = b.x0 + b.sx / 2, my = b.y0 + b.sy / 2;
    enqueue(mx, b.y0);
    enqueue(mx, b.y0 + b.sy);
    enqueue(b.x0, my);
    enqueue(b.x0 + b.sx, my);
    enqueue(mx, my);
  }

  // True when the block can be filled by interpolation (its tests evaluated).
  bool smooth(const Block& b, double floor) const {
    const int x1 = b.x0 + b.sx, y1 = b.y0 + b.sy;
    const PixelOut* c[4] = {&at(b.x0, b.y0), &at(x1, b.y0), &at(b.x0, y1), &at(x1, y1)};
    const int mx = b.x0 + b.sx / 2, my = b.y0 + b.sy / 2;
    const int tx[5] = {mx, mx, b.x0, x1, mx}, ty[5] = {b.y0, y1, my, my, my};
    // Where the view rays end, at the corners and the test pixels: all
    // escape, or all on surfaces at similar distances.
    int hits = 0;
    double tmin = kInf, tmax = 0;
    const auto ends = [&](double t) {
      if (std::isfinite(t)) ++hits, tmin = std::min(tmin, t), tmax = std::max(tmax, t);
    };
    for (const PixelOut* p : c) ends(p->t_end);
    for (int k = 0; k < 5; ++k) ends(at(tx[k], ty[k]).t_end);
    if (hits != 0 && (hits != 9 || tmax - tmin > spec_.tolerance * tmax)) return false;
    if (crosses_axis(b)) return false;
    // Both channels: single scattering can be a sliver under a bright halo.
    const auto close = [&](double e, double i) { return std::abs(e - i) <= spec_.tolerance * std::max(std::abs(e), floor); };
    for (int k = 0; k < 5; ++k) {
      const PixelOut& e = at(tx[k], ty[k]);
      const PixelOut i = lerp(b, c, tx[k], ty[k]);
      if (!close(e.single, i.single) || !close(e.multiple, i.multiple)) return false;
    }
    return true;
  }

  // Writes the bilinear interpolant into every pixel of b not evaluated.
  void fill(const Block& b) {
    const int x1 = b.x0 + b.sx, y1 = b.y0 + b.sy;
    const PixelOut* c[4] = {&at(b.x0, b.y0), &at(x1, b.y0), &at(b.x0, y1), &at(x1, y1)};
    for (int y = b.y0; y <= y1; ++y)
      for (int x = b.x0; x <= x1; ++x)
        if (state_[index(x, y)] != kDone) out_[index(x, y)] = lerp(b, c, x, y);
  }

  const PixelOut& at(int x, int y) const { return out_[index(x, y)]; }
  size_t evaluated() const { return evaluated_; }
  bool stopped() const { return stopped_.load(); }

 private:
  size_t index(int x, int y) const { return static_cast<size_t>(y) * w_ + x; }

  static PixelOut lerp(const Block& b, const PixelOut* const c[4], int x, int y) {
    const double fx = static_cast<double>(x - b.x0) / b.sx, fy = static_cast<double>(y - b.y0) / b.sy;
    const double w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
    PixelOut p;
    p.single = p.multiple = p.tube_fraction = 0;
    for (int k = 0; k < 4; ++k) {
      p.single += w[k] * c[k]->single;
      p.multiple += w[k] * c[k]->multiple;
      p.tube_fraction += w[k] * c[k]->tube_fraction;
    }
    p.t_end = c[0]->t_end;
    return p;
  }

  // Whether an axis line passes between the block's corner rays: the sign of
  // (d x w) . (p0 - o) tells the side of the plane through the ray and the
  // axis; a zero (the camera on the axis line) counts as crossing.
  // At the image's border the corner rays go through the pixels' outer
  // edges, so a line through the border pixels' outer halves counts too.
  bool crosses_axis(const Block& b) const {
    const int xs[4] = {b.x0, b.x0 + b.sx, b.x0, b.x0 + b.sx}, ys[4] = {b.y0, b.y0, b.y0 + b.sy, b.y0 + b.sy};
    const auto edge = [](int v, int n) { return v == 0 ? 0.0 : v == n - 1 ? static_cast<double>(n) : v + 0.5; };
    Ray r[4];
    for (int k = 0; k < 4; ++k) r[k] = cam_.generate_ray(edge(xs[k], w_), edge(ys[k], h_));
    for (const Ray& a : spec_.axes) {
      int pos = 0, neg = 0;
      for (const Ray& v : r) {
        const Vec3 n = cross(v.d, a.d), rel = a.o - v.o;
        const double s = dot(n, rel);
        if (!(std::abs(s) > 1e-12 * length(n) * length(rel))) return true;
        (s > 0 ? pos : neg)++;
      }
      if (pos && neg) return true;
    }
    return false;
  }

  const Camera& cam_;
  const PixelRefine& spec_;
  const std::function<PixelOut(int, int)>& pixel_;
  std::vector<PixelOut>& out_;
  const int w_, h_;
  std::vector<uint8_t> state_;
  std::vector<size_t> queue_;
  size_t evaluated_ = 0;
  std::atomic<bool> stopped_{false};
};

// Grid lines 0, s, 2s, ... and n - 1.
std::vector<int> grid(int n, int s) {
  std::vector<int> g;
  for (int v = 0; v < n - 1; v += s) g.push_back(v);
  g.push_back(n - 1);
  return g;
}

}  // namespace

int refine_passes(int block) {
  int passes = 1;
  for (int s = std::max(block, 2); s > 1; s = (s + 1) / 2) ++passes;
  return passes;
}

RefineResult refine_pixels(const Camera& cam, const PixelRefine& spec, const std::function<PixelOut(int x, int y)>& pixel,
                           std::vector<PixelOut>& out, const std::function<void()>& pass_done) {
  const int w = cam.width(), h = cam.height();
  PixelOut blank;  // what a pixel an interrupt left out holds
  blank.tube_fraction = 0;
  out.assign(static_cast<size_t>(w) * h, blank);
  Refiner rf(cam, spec, pixel, out);
  RefineResult res;
  if (w < 2 || h < 2 || spec.block < 2) {  // nothing to interpolate between
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) rf.enqueue(x, y);
    rf.evaluate();
    pass_done();
    res.evaluated = rf.evaluated();
    res.interrupted = rf.stopped();
    return res;
  }
  const std::vector<int> gx = grid(w, spec.block), gy = grid(h, spec.block);
  std::vector<Block> blocks;
  for (size_t j = 0; j + 1 < gy.size(); ++j)
    for (size_t i = 0; i + 1 < gx.size(); ++i) blocks.push_back({gx[i], gy[j], gx[i + 1] - gx[i], gy[j + 1] - gy[j]});
  for (int y : gy)
    for (int x : gx) rf.enqueue(x, y);
  rf.evaluate();
  pass_done();
  double peak = 0;
  for (int y : gy)
    for (int x : gx) peak = std::max(peak, rf.at(x, y).single + rf.at(x, y).multiple);
  const double floor = 1e-2 * peak;
  std::vector<std::vector<Block>> leaves;  // per level, coarsest first
  while (!blocks.empty() && !rf.stopped()) {
    for (const Block& b : blocks) rf.enqueue_tests(b);
    rf.evaluate();
    pass_done();
    if (rf.stopped()) break;
    std::vector<uint8_t> keep(blocks.size());  // the decisions: a pass of its own, no progress step
    parallel_for(blocks.size(), [&](size_t k) { keep[k] = rf.smooth(blocks[k], floor); }, 64);
    std::vector<Block> next;
    leaves.emplace_back();
    for (size_t k = 0; k < blocks.size(); ++k) {
      const Block& b = blocks[k];
      if (keep[k]) {
        leaves.back().push_back(b);
        continue;
      }
      // The halves; a side of 1 is not split. Children of 1 x 1 have no pixel left to find.
      const int hx = b.sx / 2, hy = b.sy / 2;
      const int xs[2][2] = {{b.x0, b.sx > 1 ? hx : b.sx}, {b.x0 + hx, b.sx - hx}};
      const int ys[2][2] = {{b.y0, b.sy > 1 ? hy : b.sy}, {b.y0 + hy, b.sy - hy}};
      for (int j = 0; j < (b.sy > 1 ? 2 : 1); ++j)
        for (int i = 0; i < (b.sx > 1 ? 2 : 1); ++i) {
          const Block c{xs[i][0], ys[j][0], xs[i][1], ys[j][1]};
          if (c.sx > 1 || c.sy > 1) next.push_back(c);
        }
    }
    blocks = std::move(next);
  }
  // Coarse leaves first: a finer neighbour's interpolant (from more evaluated
  // pixels) wins on a shared edge. Sequential, so the order is the image's.
  // After an interrupt the blocks still open are filled from their corners
  // too (a corner the interrupt left out counts as 0): an image of the
  // right shape, flagged interrupted.
  for (const auto& level : leaves)
    for (const Block& b : level) rf.fill(b);
  if (rf.stopped())
    for (const Block& b : blocks) rf.fill(b);
  res.evaluated = rf.evaluated();
  res.interrupted = rf.stopped();
  return res;
}

}  // namespace bs::nb
