#include "framework/options.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>

#include "base/text.h"

namespace retarget {
std::string JoinOptionNames(const std::vector<std::string>& names) { return Join(names, ", "); }

std::string SuggestOptionName(const std::string& word, const std::vector<std::string>& names) {
  return DidYouMean(word, names);
}

}  // namespace retarget
