// The "key=number,key=number" specs of the command lines (noise, placement).
#pragma once
#include <string>
#include <vector>

namespace mocap::sim {

struct KeyNumber {
  std::string key;
  std::string value;  ///< as written, for messages
  double number = 0;  ///< finite
};

/// The items of `text` in order. Throws Error "LABEL 'TEXT': expected key=value, found 'ITEM'" or
/// "LABEL 'TEXT': 'KEY' needs a number, found 'VALUE'".
std::vector<KeyNumber> parse_key_numbers(const std::string& text, const std::string& label);

}  // namespace mocap::sim
