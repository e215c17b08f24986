#pragma once
// --resume for photon_count: the reduction state (photon_count.h
// PhotonCountState) travels inside the output EXR, and a run refuses a file
// whose numbers it could not continue exactly.
//
// Channels "pc.state.<page>.<k>", k = 0..2: the state's doubles in pages of
// nr x nz values (row-major, the tail of the last page 0), each double's 64
// bits as integers of 22, 21 and 21 bits, every one exact in a float (the
// path tracer's film.h does the same). Meta: "pc.version" (the estimator's
// version: its random stream and reduction order), "pc.settings" (the options
// that change the numbers), "pc.next_photon", "pc.batch_photons",
// "pc.state_values"; the refusal also compares "method", "seed", "scene" and
// "tallies" (photon_output.h; absent = all).
#include <map>
#include <string>

#include "core/util/image.h"
#include "core/scene/scene.h"
#include "photon_count.h"

namespace bs::pc {

// Bump whenever a change alters the numbers photon_count produces (random
// stream, scoring, reduction order): old files are then refused by --resume,
// and compare's cache keys change (photon_count_method.cpp).
// 3: totals walk_capped, walk_capped_photons (the state holds two more values).
inline constexpr const char* kPhotonCountVersion = "3";

// The options that change the numbers, as one canonical string.
std::string settings_key(const PhotonCountSettings& s);

// The meta and state channels above, added to an output image (nr x nz).
void add_resume_state(Image& img, const PhotonCountResult& r, const PhotonCountSettings& s);

// Throws InputError (one line) unless `img` is a photon_count output of this
// scene, seed, estimator version and settings; returns its state.
PhotonCountState read_resume_state(const Image& img, const Scene& scene, const PhotonCountSettings& s);

}  // namespace bs::pc
