#pragma once
// `narrowbeam psi` subcommand (implemented in psi/psi_cli.cpp).
#include <CLI/CLI.hpp>
#include <functional>

namespace bs::nb {
struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;  // called after parsing when this subcommand was given
};
Subcommand add_psi_command(CLI::App& app);
}  // namespace bs::nb
