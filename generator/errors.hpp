// Errors a user can meet: always "where: what; expected X, got Y", with the model
// file and line where the offending definition was written.
#pragma once

#include <stdexcept>
#include <string>

#include "model.hpp"

namespace ossicle {

class ModelError : public std::runtime_error {
 public:
  ModelError(const SourceLocation& where, const std::string& what)
      : std::runtime_error(where.str() + ": " + what), where_(where), what_(what) {}
  const SourceLocation& where() const { return where_; }
  const std::string& message() const { return what_; }

 private:
  SourceLocation where_;
  std::string what_;
};

}  // namespace ossicle
