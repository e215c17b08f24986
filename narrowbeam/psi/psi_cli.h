#pragma once
// `narrowbeam psi` subcommand (implemented in psi/psi_cli.cpp).
#include "core/cli.h"

namespace bs::nb {
Subcommand add_psi_command(CLI::App& app);
}  // namespace bs::nb
