#pragma once
// Outputs appear whole or not at all: writers fill a temporary file beside the target, which is
// renamed over it only once complete. A failed or interrupted write leaves no partial file.

#include <filesystem>
#include <functional>

namespace e2egs::host {

// Throws InputError when `target`'s folder is missing or not writable, or `target` is a folder.
// Lets commands refuse before spending time on work they cannot save.
void check_writable(const std::filesystem::path& target);
// The same for a target that may be a folder: only its parent folder must exist and be writable.
void check_parent_writable(const std::filesystem::path& target);

// Calls writer(temporary) and renames the temporary to `target`. The temporary keeps the target's
// extension, so format-by-extension writers (OpenImageIO) choose the same format.
void write_atomically(const std::filesystem::path& target,
                      const std::function<void(const std::filesystem::path& temporary)>& writer);

}  // namespace e2egs::host
