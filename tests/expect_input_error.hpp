#pragma once
// Expects `read` to throw host::InputError whose message holds every one of `parts` (file names,
// line numbers, keys): bad input must say where it is bad.

#include "host/io/input_error.hpp"

#include <gtest/gtest.h>

#include <initializer_list>
#include <string>

namespace e2egs::testing {

template <typename Read>
void expect_error(Read read, std::initializer_list<std::string> parts) {
  try {
    read();
    ADD_FAILURE() << "no error; expected " << *parts.begin();
  } catch (const host::InputError& e) {
    for (const auto& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

}  // namespace e2egs::testing
