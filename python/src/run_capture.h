#pragma once
// Runs a bs::Method off the Python thread so that the interpreter stays
// responsive: the GIL is released for the work, Ctrl-C (Python's own SIGINT
// handler) is turned into bs::set_interrupted(true) for the estimators' polls,
// and the estimators' stderr progress (core/util/progress.h) is captured and handed
// to a Python callback, so that a notebook shows it. The capture puts a
// pseudo-terminal on fd 2 for the run, so Progress draws its terminal bar
// (0.1 s redraws) rather than its 10 s log lines; without a pty it uses a pipe.
#include <functional>
#include <string>

#include "core/estimator.h"

namespace bs::py {

struct CaptureResult {
  RunResult result;
  bool python_interrupt = false;  // Ctrl-C (KeyboardInterrupt) arrived during the run
};

// line: one progress line (a bar redraw or a message), without '\r' / '\n'.
// final_line: true for text that ended with '\n' (keep it), false for a bar
// redraw (to be overwritten). Called on the calling thread with the GIL held.
using LineSink = std::function<void(const std::string& line, bool final_line)>;

// Must be called with the GIL held; releases it while `work` runs. Runs are
// serialised (fd 2 and the thread limit are process-wide). Exceptions thrown by
// `work` are rethrown here after fd 2 is restored.
CaptureResult run_captured(const std::function<RunResult()>& work, const LineSink& sink);

}  // namespace bs::py
