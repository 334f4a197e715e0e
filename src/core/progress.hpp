#pragma once
// Progress reporting without I/O: long-running library calls take an optional
// callback and report the fraction done in [0, 1]. The CLI turns it into a
// progress bar on a terminal; library users may ignore it.
#include <functional>
#include <string_view>

namespace binpick {
using ProgressFn = std::function<void(double fraction_done, std::string_view stage)>;
}  // namespace binpick
