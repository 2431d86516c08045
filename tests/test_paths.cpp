#include "test_paths.h"

namespace penumbra::testing {

std::string penumbra_binary() { return PENUMBRA_BINARY; }
std::string source_dir() { return PENUMBRA_SOURCE_DIR; }
std::string shared_dir() { return PENUMBRA_SHARED_DIR; }

}  // namespace penumbra::testing
