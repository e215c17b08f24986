#include "core/util/interrupt.h"

#include <csignal>
#include <cstdlib>
#include <unistd.h>

namespace bs {
namespace {
volatile std::sig_atomic_t g_flag = 0;
void on_signal(int sig) {
  if (g_flag) _exit(128 + sig);
  g_flag = 1;
}
}  // namespace

void install_interrupt_handler() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}
bool interrupted() { return g_flag != 0; }
void set_interrupted(bool v) { g_flag = v ? 1 : 0; }

}  // namespace bs
