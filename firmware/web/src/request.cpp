#include "touchshell/web/request.h"

#include <fmt/format.h>

#include <arpa/inet.h>

#include <algorithm>
#include <cctype>
#include <charconv>

namespace touchshell::web {

nlohmann::json ApiError::to_json() const {
  nlohmann::json j{{"error", message}};
  if (!field.empty()) j["field"] = field;
  return j;
}

nlohmann::json json_object_body(std::string_view body, std::string_view content_type) {
  if (body.empty()) return nlohmann::json::object();
  // "application/json; charset=utf-8" and the like.
  const std::string_view media = content_type.substr(0, content_type.find(';'));
  if (media != "application/json") {
    throw ApiError{415, fmt::format("the body must be application/json, not '{}'", std::string(content_type))};
  }
  nlohmann::json j = nlohmann::json::parse(body, nullptr, false);
  if (j.is_discarded()) throw ApiError{400, "the body is not valid JSON"};
  if (!j.is_object()) throw ApiError{422, "the body must be a JSON object"};
  return j;
}

void only_keys(const nlohmann::json& object, std::initializer_list<std::string_view> allowed) {
  for (const auto& [key, value] : object.items()) {
    bool known = false;
    for (std::string_view a : allowed) known = known || key == a;
    if (!known) {
      std::string list;
      for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      throw ApiError{422, fmt::format("unknown key '{}' (known: {})", key, list), key};
    }
  }
}

int int_field(const nlohmann::json& object, const std::string& key, int min, int max, std::optional<int> fallback) {
  if (!object.contains(key)) {
    if (fallback) return *fallback;
    throw ApiError{422, fmt::format("{} is required (an integer from {} to {})", key, min, max), key};
  }
  const auto& v = object.at(key);
  if (!v.is_number_integer()) throw ApiError{422, fmt::format("{} must be an integer from {} to {}", key, min, max), key};
  const auto n = v.get<int64_t>();
  if (n < min || n > max) throw ApiError{422, fmt::format("{} is {}; it must be from {} to {}", key, n, min, max), key};
  return static_cast<int>(n);
}

double number_field(const nlohmann::json& object, const std::string& key, double min, double max, std::optional<double> fallback) {
  if (!object.contains(key)) {
    if (fallback) return *fallback;
    throw ApiError{422, fmt::format("{} is required (a number from {} to {})", key, min, max), key};
  }
  const auto& v = object.at(key);
  if (!v.is_number()) throw ApiError{422, fmt::format("{} must be a number from {} to {}", key, min, max), key};
  const double d = v.get<double>();
  if (!(d >= min && d <= max)) throw ApiError{422, fmt::format("{} is {}; it must be from {} to {}", key, d, min, max), key};
  return d;
}

bool bool_field(const nlohmann::json& object, const std::string& key, std::optional<bool> fallback) {
  if (!object.contains(key)) {
    if (fallback) return *fallback;
    throw ApiError{422, fmt::format("{} is required (true or false)", key), key};
  }
  if (!object.at(key).is_boolean()) throw ApiError{422, fmt::format("{} must be true or false", key), key};
  return object.at(key).get<bool>();
}

std::string string_field(const nlohmann::json& object, const std::string& key, size_t max_size, std::optional<std::string> fallback) {
  if (!object.contains(key)) {
    if (fallback) return *fallback;
    throw ApiError{422, fmt::format("{} is required (a string)", key), key};
  }
  if (!object.at(key).is_string()) throw ApiError{422, fmt::format("{} must be a string", key), key};
  std::string s = object.at(key).get<std::string>();
  if (s.size() > max_size) throw ApiError{422, fmt::format("{} is longer than {} characters", key, max_size), key};
  return s;
}

bool host_is_this_appliance(std::string_view host, const std::vector<std::string>& names) {
  if (host.empty()) return false;
  if (host.front() == '[') {
    // An IPv6 literal, with or without a port after it.
    const size_t close = host.find(']');
    if (close == std::string_view::npos) return false;
    const std::string address(host.substr(1, close - 1));
    const std::string_view rest = host.substr(close + 1);
    unsigned char buffer[16];
    return inet_pton(AF_INET6, address.c_str(), buffer) == 1 && (rest.empty() || rest.front() == ':');
  }
  const std::string_view name = host.substr(0, host.find(':'));
  std::string lower(name);
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  unsigned char buffer[4];
  if (inet_pton(AF_INET, lower.c_str(), buffer) == 1 || lower == "localhost") return true;
  return std::any_of(names.begin(), names.end(), [&](const std::string& n) {
    return n.size() == lower.size() && std::equal(n.begin(), n.end(), lower.begin(), [](char a, char b) { return std::tolower(static_cast<unsigned char>(a)) == b; });
  });
}

std::string cookie_value(std::string_view header, std::string_view name) {
  while (!header.empty()) {
    const size_t end = header.find(';');
    std::string_view pair = header.substr(0, end);
    while (!pair.empty() && pair.front() == ' ') pair.remove_prefix(1);
    const size_t eq = pair.find('=');
    if (eq != std::string_view::npos && pair.substr(0, eq) == name) return std::string(pair.substr(eq + 1));
    if (end == std::string_view::npos) break;
    header.remove_prefix(end + 1);
  }
  return {};
}

int64_t id_parameter(const std::string& text) {
  int64_t id = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), id);
  if (ec != std::errc() || end != text.data() + text.size() || id <= 0) throw ApiError{404, fmt::format("no such id: '{}'", text)};
  return id;
}

std::string csv_field(std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(text);
  std::string out = "\"";
  for (char c : text) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace touchshell::web
