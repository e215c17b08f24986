#pragma once
// The files photon_count writes, shared by the tool and the Method:
//  * an EXR of nr columns x nz rows (row i = z bin i, column j = r bin j) with
//    the channels "psi", "order1", "order2", "order3", "order4plus", "direct",
//    each with "<name>.var" = (standard error of the bin mean)^2; values are
//    bin-volume averages in W/m^2 for the beam's power (photon_count.h);
//  * JSON documents of the grid conventions, the plane-crossing moments and
//    the totals, stored as strings under Image::meta "grid", "moments",
//    "totals" (and "walk_cap") and written beside the EXR as FILE.json;
//  * a CSV of the moments, one line per plane z_i.
// Only what was tallied (photon_count.h Tallies, the tool's --tally) is
// written: meta "tallies" lists it ("psi,orders,direct,moments" by default;
// files from before --tally have no such key and hold everything). psi needs
// the tally psi, order1..order4plus orders, direct direct, meta "moments" and
// the CSV moments. Read through output_channel / output_moments, which refuse
// what the file lacks with the name of the tally that would have made it.
#include <nlohmann/json.hpp>
#include <string>

#include "core/util/image.h"
#include "photon_count.h"

namespace bs::pc {

nlohmann::json grid_json(const PsiGrid& g);
nlohmann::json moments_json(const PhotonCountResult& r);
nlohmann::json totals_json(const PhotonCountResult& r);
nlohmann::json mean_cosine_json(const PhotonCountResult& r, const std::vector<double>& cosine_at);
std::string moments_csv(const PhotonCountResult& r);
// The walk cap (photon_count.h): max_collisions, capped photons (count), their
// energy per photon and as a fraction of the launched energy. Meta "walk_cap".
nlohmann::json walk_cap_json(const PhotonCountResult& r);
// One line for stderr when any walk was capped, else "".
std::string walk_cap_warning(const PhotonCountResult& r);

// The Psi image with the fluence channels and meta "grid", "moments", "totals"
// (the caller adds the run's common metadata).
Image to_image(const PhotonCountResult& r);

// The tallies of a photon_count output (meta "tallies"; absent: all of them).
// Throws InputError if the entry is not a valid list.
Tallies output_tallies(const Image& img);
// Channel `name` (psi, order1..order4plus, direct, or one of them + ".var") of a
// photon_count output; throws InputError naming the tally when the run left
// it out, or when the name is not one of those channels.
const std::vector<float>& output_channel(const Image& img, const std::string& name);
// Meta "moments" parsed; throws InputError if the run left the moments out.
nlohmann::json output_moments(const Image& img);

// "out.exr" -> "out.json" / "out.csv" (any other name gets the suffix appended).
std::string sibling_path(const std::string& exr_path, const std::string& ext);

}  // namespace bs::pc
