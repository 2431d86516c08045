#include "io/output_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "scene/error.h"

namespace penumbra {
namespace fs = std::filesystem;

namespace {
fs::path parent_of(const std::string& path) {
  const fs::path p = fs::path(path).parent_path();
  return p.empty() ? fs::path(".") : p;
}
bool writes_in_place(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  return !ec && fs::exists(st) && !fs::is_regular_file(st) && !fs::is_directory(st);
}
}  // namespace

void check_output_path(const std::string& path) {
  if (path.empty()) throw InputError("output file name is empty");
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path + ": cannot write: is a directory");
  if (writes_in_place(path)) return;
  const fs::path dir = parent_of(path);
  if (!fs::is_directory(dir, ec)) throw InputError(path + ": cannot write: no directory " + dir.string());
  if (::access(dir.c_str(), W_OK) != 0) throw InputError(path + ": cannot write: " + std::strerror(errno));
}

void write_output_file(const std::string& path, const std::function<void(const std::string& target)>& write) {
  check_output_path(path);
  if (writes_in_place(path)) return write(path);
  const fs::path dest(path);
  const fs::path tmp = parent_of(path) / ("." + dest.filename().string() + ".partial-" + std::to_string(::getpid()));
  std::error_code ec;
  try {
    write(tmp.string());
  } catch (const InputError& e) {
    fs::remove(tmp, ec);
    // The writer named the temporary: name the destination instead.
    std::string m = e.what();
    if (m.rfind(tmp.string(), 0) == 0) m = path + m.substr(tmp.string().size());
    throw InputError(m);
  } catch (const std::exception& e) {
    fs::remove(tmp, ec);
    throw InputError(path + ": cannot write (" + e.what() + ")");
  }
  fs::rename(tmp, dest, ec);
  if (ec) {
    std::error_code ignore;
    fs::remove(tmp, ignore);
    throw InputError(path + ": cannot write (" + ec.message() + ")");
  }
}

namespace {
void write_text_to(const std::string& target, const std::string& text) {
  std::ofstream f(target, std::ios::binary | std::ios::trunc);
  if (!f) throw InputError(target + ": cannot write: " + std::strerror(errno));
  f.write(text.data(), std::streamsize(text.size()));
  f.close();
  if (!f) throw InputError(target + ": write failed (disk full?)");
}
}  // namespace

void write_output_text(const std::string& path, const std::string& text) {
  write_output_file(path, [&](const std::string& target) { write_text_to(target, text); });
}

void write_output_texts(const std::vector<std::pair<std::string, std::string>>& files) {
  for (const auto& f : files) check_output_path(f.first);
  OutputFileSet set;                                        // removes its temporaries unless committed
  std::vector<std::pair<std::string, std::string>> staged;  // temporary, destination
  try {
    for (const auto& [path, text] : files)
      if (!writes_in_place(path)) {
        staged.emplace_back(set.stage(path), path);
        write_text_to(staged.back().first, text);
      }
    for (const auto& [path, text] : files)
      if (writes_in_place(path)) write_output_text(path, text);
  } catch (const InputError& e) {
    // A temporary named in the message: name its destination instead.
    std::string m = e.what();
    for (const auto& s : staged)
      if (m.rfind(s.first, 0) == 0) m = s.second + m.substr(s.first.size());
    throw InputError(m);
  }
  set.commit();
}

OutputFileSet::~OutputFileSet() {
  std::error_code ec;
  for (const auto& [tmp, dest] : staged_) fs::remove(tmp, ec);
}

std::string OutputFileSet::stage(const std::string& path) {
  check_output_path(path);
  const fs::path dest(path);
  const std::string tmp = (parent_of(path) / ("." + dest.stem().string() + ".partial-" + std::to_string(::getpid()) +
                                              dest.extension().string()))
                              .string();
  staged_.emplace_back(tmp, path);
  return tmp;
}

void OutputFileSet::commit() {
  for (size_t i = 0; i < staged_.size(); ++i) {
    std::error_code ec;
    fs::rename(staged_[i].first, staged_[i].second, ec);
    if (ec) {
      const std::string dest = staged_[i].second;
      staged_.erase(staged_.begin(), staged_.begin() + long(i));  // the destructor removes the rest
      throw InputError(dest + ": cannot write (" + ec.message() + ")");
    }
  }
  staged_.clear();
}

}  // namespace penumbra
