#include "bad_scenes.h"

#include <fstream>
#include <sstream>

namespace bs::test {

using nlohmann::json;

json example_scene() {
  std::ifstream f(std::string(BS_SOURCE_DIR) + "/scenes/paper_like.json");
  std::stringstream ss;
  ss << f.rdbuf();
  return json::parse(ss.str());
}

std::vector<BadScene> bad_scenes() {
  std::vector<BadScene> out;
  auto mut = [&](const std::string& label, const std::string& field, const std::function<void(json&)>& f,
                 std::vector<std::string> sets = {}) {
    json j = example_scene();
    f(j);
    out.push_back({label, j.dump(1), field, std::move(sets)});
  };
  // Unknown keys, at the top and nested.
  mut("unknown top-level key", "colour", [](json& j) { j["colour"] = 1; });
  mut("unknown nested key", "medium.density.foo", [](json& j) { j["medium"]["density"] = {{"foo", 1}}; });
  mut("unknown key in a beam", "beams.0.spread", [](json& j) { j["beams"][0]["spread"] = 1; });
  mut("misspelt camera key", "camera.fov", [](json& j) { j["camera"]["fov"] = 40; });
  // Wrong types.
  mut("string for a number", "medium.sigma_t", [](json& j) { j["medium"]["sigma_t"] = "1"; });
  mut("object for the beam list", "beams", [](json& j) { j["beams"] = json::object(); });
  mut("fractional pixel count", "camera.width", [](json& j) { j["camera"]["width"] = 1.5; });
  mut("two-component position", "beams.0.position", [](json& j) { j["beams"][0]["position"] = {1, 2}; });
  mut("number for a boolean", "narrowbeam.tube", [](json& j) { j["narrowbeam"] = {{"tube", 1}}; });
  mut("number for the medium block", "medium", [](json& j) { j["medium"] = 5; });
  mut("string in a vector", "camera.up", [](json& j) { j["camera"]["up"] = {0, "1", 0}; });
  mut("unknown phase type", "phase.type", [](json& j) { j["phase"] = {{"type", "mie"}}; });
  // Out-of-range values.
  mut("sigma_t = 0", "medium.sigma_t", [](json& j) { j["medium"]["sigma_t"] = 0; });
  mut("sigma_t < 0", "medium.sigma_t", [](json& j) { j["medium"]["sigma_t"] = -1; });
  mut("albedo > 1", "medium.albedo", [](json& j) { j["medium"]["albedo"] = 1.1; });
  mut("albedo < 0", "medium.albedo", [](json& j) { j["medium"]["albedo"] = -0.1; });
  mut("sigma_s < 0", "medium.sigma_s", [](json& j) { j["medium"] = {{"sigma_s", -1}, {"sigma_a", 1}}; });
  mut("sigma_s + sigma_a = 0", "medium.sigma_s", [](json& j) { j["medium"] = {{"sigma_s", 0}, {"sigma_a", 0}}; });
  mut("coefficient forms mixed", "medium.sigma_t",
      [](json& j) { j["medium"] = {{"sigma_t", 1}, {"sigma_a", 0.1}}; });
  mut("B = 0", "phase.B", [](json& j) { j["phase"]["B"] = 0; });
  mut("B < 0", "phase.B", [](json& j) { j["phase"]["B"] = -0.01; });
  mut("B_l < 0", "beams.0.B_l", [](json& j) { j["beams"][0]["B_l"] = -1e-3; });
  mut("g = 1", "phase.g", [](json& j) { j["phase"] = {{"type", "henyey_greenstein"}, {"g", 1}}; });
  mut("g = -1", "phase.g", [](json& j) { j["phase"] = {{"type", "henyey_greenstein"}, {"g", -1}}; });
  mut("|g| > 1", "phase.g", [](json& j) { j["phase"] = {{"type", "henyey_greenstein"}, {"g", 1.5}}; });
  mut("zero beam direction", "beams.0.direction", [](json& j) { j["beams"][0]["direction"] = {0, 0, 0}; });
  mut("look_at == position", "camera.look_at", [](json& j) { j["camera"]["look_at"] = j["camera"]["position"]; });
  mut("up parallel to the view", "camera.up", [](json& j) { j["camera"]["up"] = {0, 0, 1}; });
  mut("zero density axis", "medium.density.axis", [](json& j) { j["medium"]["density"] = {{"axis", {0, 0, 0}}}; });
  mut("zero plane normal", "geometry.0.normal",
      [](json& j) { j["geometry"] = {{{"type", "plane"}, {"point", {0, 0, 0}}, {"normal", {0, 0, 0}}}}; });
  mut("fov = 0", "camera.fov_deg", [](json& j) { j["camera"]["fov_deg"] = 0; });
  mut("fov = 180", "camera.fov_deg", [](json& j) { j["camera"]["fov_deg"] = 180; });
  mut("fov < 0", "camera.fov_deg", [](json& j) { j["camera"]["fov_deg"] = -5; });
  mut("fov > 180", "camera.fov_deg", [](json& j) { j["camera"]["fov_deg"] = 200; });
  mut("missing OBJ", "geometry.0.file",
      [](json& j) { j["geometry"] = {{{"type", "obj"}, {"file", "no-such-mesh.obj"}}}; });
  mut("table knots not increasing", "medium.density.h",
      [](json& j) { j["medium"]["density"] = {{"type", "table"}, {"h", {0, 1, 1}}, {"rho", {1, 1, 1}}}; });
  mut("negative table density", "medium.density.rho",
      [](json& j) { j["medium"]["density"] = {{"type", "table"}, {"h", {0, 1}}, {"rho", {1, -1}}}; });
  mut("slab z1 <= z0", "medium.slab.z1", [](json& j) { j["medium"]["slab"] = {{"z0", 1}, {"z1", 1}}; });
  mut("scale height 0", "medium.density.scale_height", [](json& j) {
    j["medium"]["density"] = {{"type", "exponential"}, {"rho0", 1}, {"scale_height", 0}};
  });
  mut("width without definition", "phase.width_definition",
      [](json& j) { j["phase"] = {{"type", "gaussian"}, {"width_deg", 10}}; });
  mut("unknown width definition", "phase.width_definition",
      [](json& j) { j["phase"] = {{"type", "gaussian"}, {"width_deg", 10}, {"width_definition", "fwtm"}}; });
  mut("width giving B < 1e-12", "phase.width_deg", [](json& j) {
    j["phase"] = {{"type", "gaussian"}, {"width_deg", 1e-8}, {"width_definition", "rms"}};
  });
  mut("beam width giving B_l < 1e-12", "beams.0.width_deg", [](json& j) {
    j["beams"][0].erase("B_l");
    j["beams"][0]["width_deg"] = 1e-8;
    j["beams"][0]["width_definition"] = "hwhm";
  });
  mut("B and width_deg both", "phase.width_deg",
      [](json& j) { j["phase"] = {{"type", "gaussian"}, {"B", 0.1}, {"width_deg", 10}, {"width_definition", "rms"}}; });
  mut("beam without width", "beams.0.B_l", [](json& j) { j["beams"][0].erase("B_l"); });
  mut("psi beam index out of range", "psi.beam", [](json& j) { j["psi"]["beam"] = 3; });
  mut("missing medium", "medium", [](json& j) { j.erase("medium"); });
  mut("no beams", "beams", [](json& j) { j["beams"] = json::array(); });
  // Huge sizes, refused before anything is allocated.
  mut("huge image width", "camera.width", [](json& j) { j["camera"]["width"] = 1e9; });
  mut("too many pixels", "camera.width", [](json& j) { j["camera"]["width"] = j["camera"]["height"] = 16384; });
  mut("huge psi nz", "psi.nz", [](json& j) { j["psi"]["nz"] = 1e9; });
  mut("too many psi bins", "psi.nr", [](json& j) { j["psi"]["nz"] = j["psi"]["nr"] = 20000; });
  mut("huge axis_samples", "narrowbeam.axis_samples", [](json& j) { j["narrowbeam"] = {{"axis_samples", 1e12}}; });
  mut("too many beams", "beams", [](json& j) {
    for (int i = 0; i < 70; ++i) j["beams"].push_back(j["beams"][0]);
  });
  mut("newline in an unknown key", "medium.a\\x0ab", [](json& j) { j["medium"]["a\nb"] = 1; });
  // Overrides that are wrong.
  mut("--set without '='", "--set", [](json&) {}, {"medium.albedo"});
  mut("--set on a missing array element", "beams.7", [](json&) {}, {"beams.7.B_l=0"});
  mut("--set through a number", "medium.sigma_t", [](json&) {}, {"medium.sigma_t.x=1"});
  mut("--set out of range", "medium.albedo", [](json&) {}, {"medium.albedo=2"});
  mut("--set of an unknown key", "phase.Bx", [](json&) {}, {"phase.Bx=1"});
  mut("--set empty component", "--set", [](json&) {}, {"medium..albedo=1"});
  // Raw text: malformed, truncated, non-finite numbers.
  const std::string full = example_scene().dump(1);
  out.push_back({"truncated JSON", full.substr(0, full.size() / 2), "", {}});
  out.push_back({"malformed JSON", "{\"medium\": {,}}", "", {}});
  out.push_back({"empty file", "", "", {}});
  out.push_back({"trailing garbage", full + " x", "", {}});
  out.push_back({"binary garbage", std::string("\x89PNG\r\n\x1a\n\0\0", 10), "", {}});
  out.push_back({"top level is an array", "[1, 2]", "<top>", {}});
  std::string inf = full;
  inf.replace(inf.find("\"sigma_t\": 1.0"), 14, "\"sigma_t\": 1e400");
  out.push_back({"number overflowing a double", inf, "", {}});
  return out;
}

}  // namespace bs::test
