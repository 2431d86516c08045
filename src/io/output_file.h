// Output files are written whole or not at all (the bad-input contract, docs/ARCHITECTURE.md
// "io/"): the bytes go to a temporary file beside the destination, renamed over it only once
// everything was written and closed; on any error the temporary is removed and an InputError
// names the destination, so a failed command never leaves a partial file (nor clobbers an old
// one). Destinations that exist and are not regular files (/dev/stdout, a FIFO) are written in
// place: they cannot be replaced by a rename.
#pragma once
#include <functional>
#include <string>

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

}  // namespace penumbra
