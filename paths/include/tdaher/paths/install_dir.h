// The data folders of an installed tdaher, found from the running executable: a binary at
// PREFIX/bin/tdaher (e.g. /usr/bin/tdaher from the .deb, or a `cmake --install` prefix) has its
// data in PREFIX/share/tdaher (assets/fetch, dds, config). In the build tree the folder does not
// exist, and the callers fall back to the source tree.
#pragma once

#include <string>
#include <string_view>

namespace tdaher::paths {

// PREFIX/share/tdaher/<relative> for the executable's PREFIX (from /proc/self/exe), if that
// folder exists; else, in a shared object such as the Python module
// (PREFIX/lib/python3/dist-packages/tdaher/_core.so), the first of its ancestors that has it; else "".
std::string installed_data_dir(std::string_view relative);

}  // namespace tdaher::paths
