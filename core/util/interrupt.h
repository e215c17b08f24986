#pragma once
// SIGINT/SIGTERM set a flag that long loops poll; the tool then writes what it
// has (a valid output with its true sample count) and exits non-zero.
// A second signal terminates at once.
namespace bs {
void install_interrupt_handler();
bool interrupted();
// For tests: pretend a signal arrived (or clear the flag).
void set_interrupted(bool v);
}  // namespace bs
