#include "write_files.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

namespace ossicle {

void write_files_atomically(const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<std::string> temporaries;
  auto clean = [&] {
    for (const auto& t : temporaries) std::remove(t.c_str());
  };
  for (const auto& [path, content] : files) {
    const std::string tmp = path + ".tmp" + std::to_string(::getpid());
    temporaries.push_back(tmp);
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << content;
    out.close();
    if (!out) {
      const std::string why = std::strerror(errno);
      clean();
      throw std::runtime_error("cannot write " + path + ": " + why);
    }
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (std::rename(temporaries[i].c_str(), files[i].first.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      clean();
      throw std::runtime_error("cannot replace " + files[i].first + ": " + why);
    }
  }
}

int update_files(const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<std::pair<std::string, std::string>> changed;
  for (const auto& f : files) {
    std::ifstream in(f.first, std::ios::binary);
    std::ostringstream old;
    old << in.rdbuf();
    if (!in || old.str() != f.second) changed.push_back(f);
  }
  write_files_atomically(changed);
  return static_cast<int>(changed.size());
}

}  // namespace ossicle
