#pragma once
// Error sentences built only when there is an error: validation runs on every request, and a
// stream constructed up front (locale and all) cost more than the checks themselves.

#include <sstream>
#include <string>
#include <utility>

namespace armplan::detail {

template <typename... Parts>
std::string sentence(Parts&&... parts) {
  std::ostringstream out;
  (out << ... << std::forward<Parts>(parts));
  return out.str();
}

}  // namespace armplan::detail
