#pragma once
// Atomic file writes: data goes to "<path>.tmp-<random>" in the same folder, is
// flushed, then renamed over `path`. A failed write never leaves a partial file
// under the final name. Throws InputError naming the path on failure.
#include <functional>
#include <ostream>
#include <string>
#include <string_view>

namespace binpick::io {

void WriteFileAtomic(const std::string& path, std::string_view bytes);

// Streams into a temporary file through `write`, then renames. If `write`
// throws, the temporary is removed and the exception propagates.
void WriteFileAtomic(const std::string& path, const std::function<void(std::ostream&)>& write);

// Reads a whole file; throws InputError("path", "cannot open ...") when unreadable.
std::string ReadFileBytes(const std::string& path);

// Lower-case extension without the dot ("ply" for "a/B.PLY"), "" when none.
std::string LowerExtension(const std::string& path);

}  // namespace binpick::io
