// The version of the native core, equal to the project version in CMakeLists.txt.
#pragma once

namespace light_transfer {
/// The core's version string, e.g. "0.1.0".
const char* version();
}  // namespace light_transfer
