#pragma once
//! A small ordered JSON value for the run report (keys keep insertion order,
//! numbers print with round-trip precision; NaN/Inf become null).

#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace scales {

class Json {
public:
  using Object = std::vector<std::pair<std::string, Json>>;
  using Array = std::vector<Json>;

  Json() = default;
  Json(bool b) : value_(b) {}
  Json(int n) : value_(static_cast<double>(n)) {}
  Json(std::int64_t n) : value_(static_cast<double>(n)) {}
  Json(std::size_t n) : value_(static_cast<double>(n)) {}
  Json(double d) : value_(d) {}
  Json(const char* s) : value_(std::string(s)) {}
  Json(std::string s) : value_(std::move(s)) {}
  Json(Array a) : value_(std::move(a)) {}
  Json(Object o) : value_(std::move(o)) {}

  static Json object() { return Json(Object{}); }
  static Json array() { return Json(Array{}); }

  //! Appends a key to an object (the value must be an object).
  Json& set(const std::string& key, Json value);
  //! Appends to an array (the value must be an array).
  Json& push(Json value);

  std::string dump(int indent = 2) const;
  const std::variant<std::monostate, bool, double, std::string, Array, Object>& raw() const { return value_; }

private:
  void dump_to(std::string& out, int indent, int depth) const;
  std::variant<std::monostate, bool, double, std::string, Array, Object> value_;
};

}  // namespace scales
