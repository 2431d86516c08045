// Output files are written whole or not at all (the bad-input contract, docs/ARCHITECTURE.md
// "io/"): the bytes go to a temporary file beside the destination, renamed over it only once
// everything was written and closed; on any error the temporary is removed and an InputError
// names the destination, so a failed command never leaves a partial file (nor clobbers an old
// one). Destinations that exist and are not regular files (/dev/stdout, a FIFO) are written in
// place: they cannot be replaced by a rename.
#pragma once
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace penumbra {

// Throws InputError "PATH: cannot write: ..." unless PATH could be created: its directory exists
// and is writable, and PATH is not a directory. Commands call it before their work, so a long
// computation never ends in "cannot write".
void check_output_path(const std::string& path);

// Calls write(target) with the path to write to (a temporary beside `path`); `write` throws
// InputError (or any std::exception) on failure. Commits by rename on success.
void write_output_file(const std::string& path, const std::function<void(const std::string& target)>& write);

// Text through a checked stream (a short write, e.g. a full disk, is an error).
void write_output_text(const std::string& path, const std::string& text);

// Several files written whole or not at all (an image sequence): each is written to a hidden
// temporary beside its destination (stage), and commit() renames them all over their
// destinations; a set destroyed before commit() removes its temporaries, so a failed command
// leaves none of its files. The temporary keeps the destination's extension (writers that choose
// the format by extension still work).
class OutputFileSet {
 public:
  OutputFileSet() = default;
  OutputFileSet(const OutputFileSet&) = delete;
  OutputFileSet& operator=(const OutputFileSet&) = delete;
  ~OutputFileSet();
  // The path to write `path`'s content to; check_output_path(path) first.
  std::string stage(const std::string& path);
  // Renames every staged file; InputError naming the first that fails (the later ones are removed).
  void commit();
  size_t size() const { return staged_.size(); }

 private:
  std::vector<std::pair<std::string, std::string>> staged_;  // (temporary, destination)
};

// The output files of one command, whole or none of them: every text goes to its temporary
// (an OutputFileSet) first, then the destinations written in place, and only when all of those succeeded are the
// temporaries renamed over their destinations. On an error no temporary is left and no
// destination is touched (except a failed in-place one); the InputError names the file.
void write_output_texts(const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace penumbra
