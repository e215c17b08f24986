#include "cli.h"

#include <fmt/format.h>

#include <beamshaft/version.h>

#include "core/util/error.h"
#include "core/util/fileio.h"
#include "core/util/output_check.h"

namespace bs {

void one_line_errors(CLI::App& app, const std::string& tool) {
  app.failure_message([name = tool](const CLI::App*, const CLI::Error& e) {
    return fmt::format("{}: error: {} (run with --help)\n", name, e.what());
  });
}

int parse_cli(CLI::App& app, int argc, char** argv, const std::string& tool) {
  // The code version is the one every output and cache key records, so a user
  // can match a binary to the files it wrote.
  app.set_version_flag("--version", tool + " (beamshaft) " + kCodeVersion);
  try {
    app.parse(argc, argv);
    return -1;
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string what = e.what();
    for (char& c : what)
      if (c == '\n' || c == '\r') c = ' ';
    fmt::print(stderr, "{}: error: {} (run with --help)\n", tool, what);
    return kExitBadInput;
  }
}

void add_preview_options(CLI::App& app, PreviewOptions& o) {
  app.add_option_function<std::string>(
         "--png-style", [&o](const std::string& v) { o.false_colour = v == "false-colour"; },
         "PNG preview: grey (sRGB, 99th percentile at 0.9) or false-colour (cubehelix, log scale over 3 decades)")
      ->check(CLI::IsMember({"grey", "false-colour"}))
      ->default_str("grey");
  app.add_flag("--png-colour-bar", o.colour_bar, "Draw a colour bar with its values beside the PNG preview");
}

void add_common_options(CLI::App& app, CommonOptions& o, const std::string& default_out) {
  o.out = default_out;
  app.add_option("scene", o.scene_path, "Scene file (JSON, docs/scene-format.md)")->required();
  app.add_option("--set", o.sets, "Override a scene field: --set medium.albedo=0.8 (repeatable)");
  app.add_option("--seed", o.seed, "Random seed (output is a pure function of it)");
  app.add_option("--threads", o.threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 4096));
  app.add_option("--out", o.out, "Output file")->capture_default_str();
  app.add_flag("--quiet", o.quiet, "No progress output");
  app.add_flag("--dump-scene", o.dump_scene, "Print the effective scene (after --set) as JSON and exit");
}

Scene load_common(const CommonOptions& o) { return load_scene(o.scene_path, o.sets); }

int run_tool(const std::string& tool, const std::function<int()>& body) {
  try {
    return body();
  } catch (const InputError& e) {
    fmt::print(stderr, "{}: error: {}\n", tool, e.what());
    return kExitBadInput;
  } catch (const NonFiniteOutput& e) {
    fmt::print(stderr, "{}: error: {}\n", tool, InputError::one_line(e.what()));
    return kExitNonFinite;
  } catch (const CLI::ParseError&) {
    throw;
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "{}: error: out of memory\n", tool);
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "{}: error: {}\n", tool, e.what());
    return 1;
  }
}

std::map<std::string, std::string> common_metadata(const Scene& s, const CommonOptions& o, const std::string& tool) {
  return {{"scene", s.effective.dump()},
          {"derived", s.derived().dump()},
          {"scene_file", s.source},
          {"seed", std::to_string(o.seed)},
          {"tool", tool},
          {"code_version", kCodeVersion}};
}

}  // namespace bs
