#include "touchshell/web/http.h"

#include <algorithm>
#include <cctype>

namespace touchshell::web {

bool same_header_name(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

namespace {
const std::string* find_header(const HttpHeaders& headers, std::string_view name) {
  for (const auto& [key, value] : headers) {
    if (same_header_name(key, name)) return &value;
  }
  return nullptr;
}
}  // namespace

bool HttpRequest::has_header(std::string_view name) const { return find_header(headers, name) != nullptr; }

std::string HttpRequest::header(std::string_view name) const {
  const std::string* value = find_header(headers, name);
  return value ? *value : std::string();
}

size_t HttpRequest::header_count(std::string_view name) const {
  return static_cast<size_t>(std::count_if(headers.begin(), headers.end(), [&](const auto& h) { return same_header_name(h.first, name); }));
}

std::string HttpRequest::param(const std::string& name) const {
  const auto it = params.find(name);
  return it == params.end() ? std::string() : it->second;
}

void HttpResponse::set_header(const std::string& name, std::string value) {
  std::erase_if(headers, [&](const auto& h) { return same_header_name(h.first, name); });
  headers.emplace_back(name, std::move(value));
}

bool HttpResponse::has_header(std::string_view name) const { return find_header(headers, name) != nullptr; }

std::string HttpResponse::header(std::string_view name) const {
  const std::string* value = find_header(headers, name);
  return value ? *value : std::string();
}

void HttpResponse::set_content(std::string content, const std::string& content_type) {
  body = std::move(content);
  set_header("Content-Type", content_type);
}

void HttpResponse::set_stream(std::shared_ptr<ResponseStream> s, const std::string& content_type) {
  stream = std::move(s);
  set_header("Content-Type", content_type);
}

}  // namespace touchshell::web
