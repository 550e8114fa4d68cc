// Small string helpers shared by the configuration and the command line.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace retarget {

// Levenshtein distance between a and b (case-sensitive).
int EditDistance(std::string_view a, std::string_view b);

// The candidate nearest to `word` if it is a plausible misspelling (distance <= 2, or
// <= a third of its length), else "".
std::string ClosestMatch(std::string_view word, const std::vector<std::string>& candidates);

// " (did you mean 'x'?)" for the closest candidate, or "" when none is close.
std::string DidYouMean(std::string_view word, const std::vector<std::string>& candidates);

// "1 frame", "2 frames": a count with its noun, plural by an added s.
std::string CountOf(long long n, std::string_view noun);

// Joins items with sep.
// `s` without leading and trailing spaces, tabs and carriage returns.
std::string Trim(const std::string& s);

std::string Join(const std::vector<std::string>& items, std::string_view sep);

}  // namespace retarget
