// Where the tests find the binary, the checkout and ../shared. The values are compiled into
// tests/test_paths.cpp alone, so the other test files do not depend on the checkout's path.
#pragma once
#include <string>
#include <vector>

namespace penumbra::testing {

std::string penumbra_binary();  // the penumbra binary of this build
std::string source_dir();       // the checkout
std::string shared_dir();       // ../shared beside the checkout (may be absent)
// The .obj files of ../shared/scenes/peer-models, sorted; empty when the directory is absent.
std::vector<std::string> peer_model_files();

// A test-name suffix for a parameter that is a scene name: gtest names allow no '-'.
struct SceneParamName {
  template <class Info>
  std::string operator()(const Info& info) const {
    std::string s = info.param;
    for (char& ch : s)
      if (ch == '-') ch = '_';
    return s;
  }
};

}  // namespace penumbra::testing
