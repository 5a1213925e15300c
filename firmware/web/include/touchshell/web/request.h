#pragma once
// Reading what a request sent: its JSON body, typed fields with their ranges, cookies and
// path parameters. Pure. A problem is thrown as ApiError, which the dispatcher (and only
// it) turns into the HTTP reply: a handler validates its whole input in a few lines that way,
// before it changes anything.

#include <nlohmann/json.hpp>

#include <initializer_list>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace touchshell::web {

struct ApiError {
  ApiError(int status_code, std::string what, std::string key = {}) : status(status_code), message(std::move(what)), field(std::move(key)) {}
  int status = 400;
  std::string message;
  std::string field;  // the key at fault, when there is one
  nlohmann::json to_json() const;
};

// The body as a JSON object. An empty body is an empty object; malformed JSON is 400, a
// body that is not an object is 422, a Content-Type other than application/json is 415.
nlohmann::json json_object_body(std::string_view body, std::string_view content_type);

// 422 naming the first key that is not in `allowed`.
void only_keys(const nlohmann::json& object, std::initializer_list<std::string_view> allowed);

// A required or optional field of the given type and range; 422 naming the field otherwise.
int int_field(const nlohmann::json& object, const std::string& key, int min, int max, std::optional<int> fallback = std::nullopt);
double number_field(const nlohmann::json& object, const std::string& key, double min, double max, std::optional<double> fallback = std::nullopt);
bool bool_field(const nlohmann::json& object, const std::string& key, std::optional<bool> fallback = std::nullopt);
std::string string_field(const nlohmann::json& object, const std::string& key, size_t max_size, std::optional<std::string> fallback = std::nullopt);

// Whether a Host header ("name", "name:port", "1.2.3.4:port", "[::1]:port") names this
// appliance: an IP address, "localhost", or one of `names` (case does not matter). A page
// on another site that has its own name resolve to the box (DNS rebinding) sends its own
// name, so it is refused. Pure.
bool host_is_this_appliance(std::string_view host, const std::vector<std::string>& names);

// The value of one cookie in a Cookie header ("a=1; b=2"); empty if it is not there.
std::string cookie_value(std::string_view header, std::string_view name);

// A path parameter that must be a positive integer (an id); 404 otherwise, since no such
// resource can exist.
int64_t id_parameter(const std::string& text);

// One CSV field, quoted when it needs to be (RFC 4180).
std::string csv_field(std::string_view text);

}  // namespace touchshell::web
