#pragma once
// A method outside beamshaft, run as a program: the way a user's own renderer
// or Psi model joins a sweep and gets the same rows, error-against-time curves
// and report as the built-in methods (docs/sweep-format.md, "Outside methods").
//
// For each job compare writes the job's effective scene as JSON and runs the
// command with these placeholders replaced in its arguments (no shell):
//   {scene}   path of the scene JSON (the scene of docs/scene-format.md)
//   {out}     path of the EXR the program must write
//   {budget}  the row's budget (the sweep's "budgets"; 0 if none was given)
//   {seed}    the run's seed    {threads}  threads it may use    {kind}  image | psi
// The working directory is "working_dir" (relative to the sweep file's
// folder), by default that folder itself. The EXR must have the raster of the
// scene's camera (image) or Psi grid (nr columns x nz rows), the value in
// `channel`, and `<channel>.var` if the method is not deterministic. Its run
// time is the string attribute `beamshaft:wall_time_s` if it writes one (its
// own timing, start-up excluded), else the program's wall time; likewise
// `beamshaft:preprocess_s`. Output and messages of the program go to a log
// whose last lines are shown if it fails.
#include <memory>
#include <string>
#include <vector>

#include "core/estimator.h"
#include "core/scene/json_fields.h"
#include "vocabulary.h"

namespace bs::cmp {

struct ExternalSpec {
  std::string name;
  std::vector<std::string> command;  // argv with placeholders
  std::string version = "1";         // bump when the program's numbers change (part of the cache key)
  bool deterministic = true;
  std::string budget_unit = "budget";
  std::string channel;               // value channel in the program's EXR; "" = medium | psi
  double timeout_s = 0;              // 0 = none
  std::string base_dir;              // working directory, absolute
};

// Reads the outside-method keys of a sweep's method object (name, command,
// version, deterministic, budget_unit, channel, timeout_s, working_dir);
// base_dir is the sweep file's folder. Marks them as read
// for f.finish(). Throws InputError for a bad value.
ExternalSpec parse_external(const Fields& f, const std::string& base_dir);

// The settings parse_external reads, as JSON (working_dir absolute): what a
// plan keeps so that parse_external gives the same spec on any machine.
nlohmann::json external_json(const ExternalSpec& spec);

std::shared_ptr<const Method> make_external_method(const ExternalSpec& spec, OutputKind kind);

}  // namespace bs::cmp
