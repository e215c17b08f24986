// compare: every method against the ground truths over a parameter sweep.
//   compare run SWEEP.json            plan, run what the cache lacks, collect (the local default)
//   compare plan SWEEP.json           write the job list with cache keys (for other executors)
//   compare run-job PLAN.json --index I | --key K    run one job into the cache
//   compare collect PLAN.json|SWEEP.json             results table from the cache alone
//   compare status PLAN.json          which jobs have a valid result in the cache (JSON)
//   compare regress [--update]        the accuracy regression suite against tests/baselines/
//   compare score REF.exr MINE.exr    an outside renderer's output against a reference
//   compare diff OUT_A OUT_B          two output folders row by row: what changed beyond the noise
//   compare reference SCENE.json --chunk-budget B --target-noise X --out REF.exr
//                                     a reference EXR alone, in chunks (make_reference.h)
// Formats: docs/sweep-format.md, docs/compare-output.md. Each subcommand is
// one function in commands/ (commands.h).
#include <CLI/CLI.hpp>

#include "commands/commands.h"
#include "core/cli.h"
#include "core/util/interrupt.h"
#include "core/util/progress.h"

int main(int argc, char** argv) {
  using namespace bs::cmp;
  CLI::App app{"compare: every method against the ground truths over a parameter sweep (docs/sweep-format.md)"};
  app.require_subcommand(1);
  Invocation inv;
  for (int i = 0; i < argc; ++i) inv.command += (i ? " " : "") + std::string(argv[i]);
  const std::vector<Command> commands = {add_run_command(app),     add_plan_command(app),    add_run_job_command(app),
                                         add_collect_command(app), add_status_command(app), add_regress_command(app), add_score_command(app),
                                         add_diff_command(app),    add_reference_command(app)};
  if (const int rc = bs::parse_cli(app, argc, argv, "compare"); rc >= 0) return rc;
  return bs::run_tool("compare", [&]() -> int {
    bs::install_interrupt_handler();
    inv.started = bs::utc_now();
    for (const Command& c : commands)
      if (c.app->parsed()) return c.run(inv);
    return 2;  // unreachable: require_subcommand(1)
  });
}
