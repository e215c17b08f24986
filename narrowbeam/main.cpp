// narrowbeam: the approximations under test, as Psi models and as renderers.
//   narrowbeam psi SCENE.json --model proposed|direct|single --out FILE.exr
//   narrowbeam render SCENE.json --method single|direct|proposed --out FILE.exr
#include <CLI/CLI.hpp>

#include "core/cli.h"
#include "psi/psi_cli.h"
#include "render/render_cli.h"

int main(int argc, char** argv) {
  CLI::App app{"narrowbeam: narrow-beam approximations of beam shafts (Psi models and renderers)"};
  app.require_subcommand(1);
  auto psi = bs::nb::add_psi_command(app);
  auto render = bs::nb::add_render_command(app);
  if (const int rc = bs::parse_cli(app, argc, argv, "narrowbeam"); rc >= 0) return rc;
  return bs::run_tool("narrowbeam", [&] {
    if (app.got_subcommand(psi.app)) return psi.run();
    return render.run();
  });
}
