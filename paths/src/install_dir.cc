#include "tdaher/paths/install_dir.h"

#include <filesystem>
#include <system_error>

namespace tdaher::paths {

std::string installed_data_dir(std::string_view relative) {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  const std::filesystem::path dir = (exe.parent_path().parent_path() / "share" / "tdaher" / relative).lexically_normal();
  return std::filesystem::is_directory(dir, ec) ? dir.string() : "";
}

}  // namespace tdaher::paths
