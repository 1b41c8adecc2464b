#pragma once
// Small numeric text files (trajectories, calibrations): their data lines with 1-based line
// numbers, so that every reader can name file:line in its errors. Blank lines and lines whose
// first non-blank character is '#' are skipped; fields are separated by spaces or tabs, as TUM,
// ECD and numpy.savetxt write them; '\r' is ignored.

#include <cstddef>
#include <filesystem>
#include <string_view>
#include <vector>

namespace e2egs::host {

struct DataLine {
  size_t number;                         // 1-based line number in the file
  std::vector<std::string_view> fields;  // views into the text passed to split_data_lines
};

std::vector<DataLine> split_data_lines(std::string_view text);

// Strict: the whole field must be a decimal number (a leading '+' is accepted); "nan" and "inf"
// parse, the callers below reject them.
bool parse_double(std::string_view field, double& out);

// parse_double, or InputError "<file>:<line>: <name> '<field>' is not a finite number".
double parse_finite(const std::filesystem::path& file, size_t line, std::string_view name, std::string_view field);

}  // namespace e2egs::host
