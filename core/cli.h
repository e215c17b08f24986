#pragma once
// What every command-line tool shares: the scene, overrides, seed, threads,
// output path, and one error policy (one line on stderr, exit 2 for bad
// input, 3 for non-finite output (core/util/output_check.h), 1 for anything else,
// 130 after an interrupt that still wrote output).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/util/image.h"
#include "core/scene/scene.h"

namespace bs {

// One subcommand of a tool with several (narrowbeam psi|render): its CLI11 app
// and what runs when it was given.
struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;  // called after parsing when this subcommand was given
};

struct CommonOptions {
  std::string scene_path;
  std::vector<std::string> sets;  // --set key=value, in order
  uint64_t seed = 1;
  int threads = 0;                // 0 = all cores
  std::string out;
  bool quiet = false;             // no progress output
  bool dump_scene = false;        // print the effective scene and exit
};

// Makes CLI11 report a usage error as one line ("<what> (run with --help)").
void one_line_errors(CLI::App& app, const std::string& tool);
// Parses argv. Returns -1 to go on, or the exit code to return at once:
// 0 after --help or --version (added here for every tool), kExitBadInput after a usage error (printed as one line).
int parse_cli(CLI::App& app, int argc, char** argv, const std::string& tool);
// Adds the shared options to app (or a subcommand).
void add_common_options(CLI::App& app, CommonOptions& o, const std::string& default_out);
// Adds --png-style grey|false-colour and --png-colour-bar (image.h's PreviewOptions).
void add_preview_options(CLI::App& app, PreviewOptions& o);
// Loads the scene with overrides (the tool itself handles --dump-scene).
Scene load_common(const CommonOptions& o);
// Runs body and maps exceptions to one line and an exit code.
int run_tool(const std::string& tool, const std::function<int()>& body);
// Metadata every output carries: scene, derived values, seed, code version, tool.
std::map<std::string, std::string> common_metadata(const Scene& s, const CommonOptions& o, const std::string& tool);

}  // namespace bs
