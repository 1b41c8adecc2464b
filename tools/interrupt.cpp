#include "tools/interrupt.hpp"

#include <csignal>
#include <cstdlib>
#include <unistd.h>

namespace e2egs::tools {
namespace {
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the handler may only touch lock-free atomics");

extern "C" void on_signal(int signal) {
  int none = 0;
  if (!g_signal.compare_exchange_strong(none, signal)) std::_Exit(128 + signal);
  const char message[] = "\ninterrupt: stopping at the next clean point (Ctrl-C again to abort)\n";
  (void)!::write(STDERR_FILENO, message, sizeof message - 1);
}
}  // namespace

void install_interrupt_handler() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}
bool interrupted() { return g_signal.load() != 0; }
int interrupt_signal() { return g_signal.load(); }

}  // namespace e2egs::tools
