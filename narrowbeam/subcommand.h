#pragma once
// One `narrowbeam` subcommand: its CLI11 app and what runs when it was given.
#include <CLI/CLI.hpp>
#include <functional>

namespace bs::nb {
struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;  // called after parsing when this subcommand was given
};
}  // namespace bs::nb
