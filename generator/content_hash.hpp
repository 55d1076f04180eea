// The content hash of a text: its SHA-1, as 40 lower-case hex digits. It names a model
// file in the banners of generated/, the metadata of every result, the key of a cached
// user model and a sweep file in its results; SHA-1 (not a stronger digest) because
// every hash already written — the committed generated/ files among them — must stay
// the same. It identifies content; it is not a defence against a chosen collision (the
// model cache checks ownership and permissions for that, model_cache.hpp).
#pragma once

#include <string>

namespace ossicle {

std::string content_hash(const std::string& text);

}  // namespace ossicle
