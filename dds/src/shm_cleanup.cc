// Fast DDS's shared-memory transport keeps its segments and ports in /dev/shm as fastrtps_<name>
// files, each guarded by fastrtps_<name>_el, which the owning process holds with flock(LOCK_EX)
// while it lives. A clean shutdown removes them; a crashed or killed process leaves them, and a
// port that a killed *sender* had open stays even without its _el file. We remove:
//  - for the test's own domain, port files with no live lock. RTPS maps domain d to ports
//    7400 + 250 d + [0, 250), and each test owns its domain, so no concurrent test loses a file;
//  - anything else whose _el lock nobody holds (the owner is gone: the check Fast DDS itself
//    uses) and that is older than 10 s, so that a file another test is creating right now (lock
//    file made, flock not yet taken) is left alone.
// Data-sharing pools (fast_datasharing_<guid>, the PolicyWeights writers' and their readers') have
// no lock file: one that no live process maps (/proc/*/maps) and older than 10 s is removed.
#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "tdaher/dds/dds.h"

namespace tdaher::dds {
namespace {

const std::string kDir = "/dev/shm/";

// True when `lock` (an _el file) exists and a live process holds it.
bool held(const std::string& lock) {
  const int fd = open((kDir + lock).c_str(), O_RDONLY);
  if (fd < 0) return false;
  const bool busy = flock(fd, LOCK_EX | LOCK_NB) != 0;
  close(fd);
  return busy;
}

void remove_all(const std::string& base) {
  unlink((kDir + base).c_str());
  unlink((kDir + "sem." + base + "_mutex").c_str());  // ports also have a named semaphore
  unlink((kDir + base + "_el").c_str());
}

bool older_than_10s(const std::string& file) {
  struct stat st {};
  return stat((kDir + file).c_str(), &st) == 0 && time(nullptr) - st.st_mtime > 10;
}

bool is_port_of(const std::string& base, int domain) {
  const std::string prefix = "fastrtps_port";
  if (domain < 0 || base.rfind(prefix, 0) != 0) return false;
  const std::string digits = base.substr(prefix.size());
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) return false;
  const int port = std::stoi(digits), first = 7400 + 250 * domain;
  return port >= first && port < first + 250;
}

// The data-sharing files some live process maps.
std::set<std::string> mapped_datasharing_files() {
  std::set<std::string> mapped;
  const std::string marker = kDir + "fast_datasharing_";
  if (DIR* proc = opendir("/proc")) {
    while (const dirent* e = readdir(proc)) {
      const std::string pid = e->d_name;
      if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos) continue;
      std::ifstream maps("/proc/" + pid + "/maps");
      for (std::string line; std::getline(maps, line);) {
        const auto at = line.find(marker);
        if (at == std::string::npos) continue;
        std::string name = line.substr(at + kDir.size());
        if (const auto sp = name.find(' '); sp != std::string::npos) name.resize(sp);  // " (deleted)"
        mapped.insert(name);
      }
    }
    closedir(proc);
  }
  return mapped;
}

// Of `files` (data-sharing pools in /dev/shm), those no live process maps and older than 10 s.
void remove_unmapped_datasharing_files(const std::vector<std::string>& files) {
  if (files.empty()) return;
  const std::set<std::string> mapped = mapped_datasharing_files();
  for (const std::string& f : files) {
    if (mapped.count(f) == 0 && older_than_10s(f)) unlink((kDir + f).c_str());
  }
}

}  // namespace

void remove_leftover_shm(int domain) {
  std::vector<std::string> bases, pools;
  if (DIR* d = opendir(kDir.c_str())) {
    while (const dirent* e = readdir(d)) {
      std::string name = e->d_name;
      if (name.rfind("fast_datasharing_", 0) == 0) pools.push_back(name);
      if (name.rfind("fastrtps_", 0) != 0) continue;
      if (name.ends_with("_el")) name.resize(name.size() - 3);
      bases.push_back(name);
    }
    closedir(d);
  }
  for (const std::string& base : bases) {
    const std::string lock = base + "_el";
    const bool has_lock = access((kDir + lock).c_str(), F_OK) == 0;
    const bool ours = is_port_of(base, domain);
    if (has_lock && held(lock)) continue;
    if (ours || (has_lock && older_than_10s(lock))) remove_all(base);
  }
  remove_unmapped_datasharing_files(pools);
}

}  // namespace tdaher::dds
