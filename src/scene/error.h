// Errors for bad input: a one-line message naming the file and the problem.
// The CLI turns an InputError into exit code 2.
#pragma once
#include <stdexcept>
#include <string>

namespace penumbra {

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace penumbra
