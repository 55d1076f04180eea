#include "model.hpp"

namespace ossicle {

std::string SourceLocation::str() const {
  if (line <= 0) return file;
  return file + ":" + std::to_string(line);
}

}  // namespace ossicle
