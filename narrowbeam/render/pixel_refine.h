#pragma once
// Image-space refinement (issue 19, part 1: fewer rays, not cheaper ones).
// The renderers' images are smooth away from a few lines, so most pixels can
// be interpolated from evaluated neighbours with an error far below the
// march's own. The scheme (classic adaptive subdivision, as light-shaft
// renderers in engines do it along epipolar lines):
//  1. evaluate the pixels on a grid of spacing `block`; each grid square is a block;
//  2. per block, evaluate its centre and edge midpoints ("test pixels") and
//     split it in four unless
//       - each test pixel's single and multiple radiance are each within
//         `tolerance` of the bilinear interpolant of the block's corners
//         (relative to the pixel's, or to 1e-2 of the grid's peak of
//         single + multiple for dim pixels),
//       - no beam axis crosses the block (the narrow core and the source are
//         lines and points a grid can step over: their blocks always split;
//         at the image's border the test reaches the pixels' outer edges),
//       - the view rays of its corners and test pixels end alike (all
//         escape, or all hit surfaces at distances within `tolerance` of
//         each other);
//  3. repeat on the split blocks down to single pixels; fill the blocks that
//     stay whole by bilinear interpolation, finer blocks last.
// Every evaluated pixel is a pure function of its index and every decision a
// function of evaluated pixels, so the image is bit-identical for any thread
// count. block = 1 is the plain loop of image_loop.h.
#include <cstddef>
#include <functional>
#include <vector>

#include "core/scene/camera.h"
#include "core/util/math.h"
#include "render/pixel_out.h"

namespace bs::nb {

struct PixelRefine {
  int block = 1;            // pixels, >= 2 to refine
  double tolerance = 0.01;  // relative
  std::vector<Ray> axes;    // every beam's axis: source, unit direction
};

struct RefineResult {
  size_t evaluated = 0;  // pixels whose value was computed (the rest interpolated)
  bool interrupted = false;
};

// Fills out (w x h, row-major) by the scheme above; `pass_done` is called
// after each pass of evaluations (for progress). Polls interrupted(); an
// interrupted image is filled from what was evaluated by then.
RefineResult refine_pixels(const Camera& cam, const PixelRefine& spec, const std::function<PixelOut(int x, int y)>& pixel,
                           std::vector<PixelOut>& out, const std::function<void()>& pass_done);

// Passes refine_pixels makes at most for a block size (for a progress bar's total).
int refine_passes(int block);

}  // namespace bs::nb
