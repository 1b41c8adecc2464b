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

inline CliResult run_cli(const std::string& args) {
  const std::string command = std::string(E2EGS_BINARY) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  std::string output;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) output.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

inline bool has(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

}  // namespace e2egs::testing
