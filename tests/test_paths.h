// Where the tests find the binary, the checkout and ../shared. The values are compiled into
// tests/test_paths.cpp alone, so the other test files do not depend on the checkout's path.
#pragma once
#include <string>

namespace penumbra::testing {

std::string penumbra_binary();  // the penumbra binary of this build
std::string source_dir();       // the checkout
std::string shared_dir();       // ../shared beside the checkout (may be absent)

}  // namespace penumbra::testing
