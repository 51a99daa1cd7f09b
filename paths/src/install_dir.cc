#include "tdaher/paths/install_dir.h"

#include <dlfcn.h>

#include <filesystem>
#include <system_error>

namespace tdaher::paths {

namespace fs = std::filesystem;

namespace {

// PREFIX/share/tdaher/<relative> for the first ancestor PREFIX of `file` (up to `levels` up) that
// has it, else "".
std::string data_dir_above(const fs::path& file, int levels, std::string_view relative) {
  std::error_code ec;
  fs::path prefix = file.parent_path();
  for (int i = 0; i < levels && !prefix.empty(); ++i, prefix = prefix.parent_path()) {
    const fs::path dir = (prefix.parent_path() / "share" / "tdaher" / relative).lexically_normal();
    if (fs::is_directory(dir, ec)) return dir.string();
    if (prefix == prefix.parent_path()) break;
  }
  return "";
}

}  // namespace

std::string installed_data_dir(std::string_view relative) {
  std::error_code ec;
  // The program: PREFIX/bin/tdaher.
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    if (std::string dir = data_dir_above(exe, 1, relative); !dir.empty()) return dir;
  }
  // The shared object this code is in, when it is not the program: the Python module at
  // PREFIX/lib/python3/dist-packages/tdaher/_core.so.
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&installed_data_dir), &info) != 0 && info.dli_fname != nullptr) {
    const fs::path object = fs::weakly_canonical(info.dli_fname, ec);
    if (!ec && object != exe) return data_dir_above(object, 5, relative);
  }
  return "";
}

}  // namespace tdaher::paths
