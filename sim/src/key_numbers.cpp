#include <mocap/sim/error.h>
#include <mocap/sim/key_numbers.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace mocap::sim {

std::vector<KeyNumber> parse_key_numbers(const std::string& text, const std::string& label) {
  std::vector<KeyNumber> items;
  std::istringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) {
    const size_t eq = item.find('=');
    if (eq == std::string::npos) throw Error(label + " '" + text + "': expected key=value, found '" + item + "'");
    KeyNumber k{item.substr(0, eq), item.substr(eq + 1), 0};
    try {
      size_t used = 0;
      k.number = std::stod(k.value, &used);
      if (used != k.value.size() || !std::isfinite(k.number)) throw std::invalid_argument(k.value);
    } catch (const std::exception&) {
      throw Error(label + " '" + text + "': '" + k.key + "' needs a number, found '" + k.value + "'");
    }
    items.push_back(k);
  }
  return items;
}

}  // namespace mocap::sim
