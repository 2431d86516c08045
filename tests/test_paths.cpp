#include "test_paths.h"

#include <algorithm>
#include <filesystem>

namespace penumbra::testing {

std::string penumbra_binary() { return PENUMBRA_BINARY; }
std::string source_dir() { return PENUMBRA_SOURCE_DIR; }
std::string shared_dir() { return PENUMBRA_SHARED_DIR; }

std::vector<std::string> peer_model_files() {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(shared_dir()) / "scenes" / "peer-models";
  std::vector<std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& f : fs::directory_iterator(dir))
    if (f.path().extension() == ".obj") files.push_back(f.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace penumbra::testing
