#pragma once
// Runs the e2egs program as a user would, capturing its exit code and output.

#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

#ifndef E2EGS_BINARY
#error "E2EGS_BINARY must name the e2egs executable"
#endif

namespace e2egs::testing {

struct CliResult {
  int exit_code;
  std::string output;  // stdout and stderr
};

// A /bin/sh command line, for tests that need a shell around the program (signals, pipes).
inline CliResult run_shell(const std::string& command) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  std::string output;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

// Appended rather than `std::string(E2EGS_BINARY) + " " + args`: GCC 12 at -O3 reports a false
// -Warray-bounds inside libstdc++ on that chain once the string headers come from a precompiled
// header, a known GCC 12 false positive.
inline CliResult run_cli(const std::string& args) {
  std::string command = E2EGS_BINARY;
  command += ' ';
  command += args;
  return run_shell(command);
}

inline bool has(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

}  // namespace e2egs::testing
