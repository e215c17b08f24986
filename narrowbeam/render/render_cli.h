#pragma once
// `narrowbeam render` subcommand (implemented in render/render_cli.cpp).
#include "core/cli.h"

namespace bs::nb {
Subcommand add_render_command(CLI::App& app);
}  // namespace bs::nb
