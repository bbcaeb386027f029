#pragma once

#include <cstdint>
#include <string_view>

namespace tessera {

// The registry name of a GLenum value, preferring the names of `group` (a gl.xml enum group
// such as "PrimitiveType") and, among several, the one without a vendor suffix. nullptr if
// the value has no name.
const char* enum_name(std::uint64_t value, std::string_view group = {});

}  // namespace tessera
