#pragma once
// Output folders appear whole or not at all, as single files do through write_atomically: the
// writer fills a staging folder beside the target, which replaces the target only once complete,
// so a failed or interrupted command leaves the target as it was.

#include <filesystem>
#include <functional>

namespace e2egs::host {

// Throws InputError when `folder` is a file, is a non-empty folder and `overwrite` is false, or
// its parent is missing or not writable. Lets commands refuse before spending time on work.
void check_output_folder(const std::filesystem::path& folder, bool overwrite);

// check_output_folder, then writer(staging) and the swap. An empty existing folder is replaced
// without `overwrite`: it holds nothing to lose.
void write_folder_atomically(const std::filesystem::path& folder, bool overwrite,
                             const std::function<void(const std::filesystem::path& staging)>& writer);

}  // namespace e2egs::host
