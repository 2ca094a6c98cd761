#include "graph/json.h"

#include <cmath>
#include <cstdio>

namespace scales {

Json& Json::set(const std::string& key, Json value) {
  std::get<Object>(value_).emplace_back(key, std::move(value));
  return *this;
}

Json& Json::push(Json value) {
  std::get<Array>(value_).push_back(std::move(value));
  return *this;
}

std::string Json::dump(int indent) const {
  std::string out;
  dump_to(out, indent, 0);
  out += '\n';
  return out;
}

namespace {

void escape(std::string& out, const std::string& s) {
  out += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += '"';
}

}  // namespace

void Json::dump_to(std::string& out, int indent, int depth) const {
  const std::string pad(static_cast<size_t>(indent * (depth + 1)), ' ');
  const std::string close_pad(static_cast<size_t>(indent * depth), ' ');
  if (std::holds_alternative<std::monostate>(value_)) {
    out += "null";
  } else if (auto* b = std::get_if<bool>(&value_)) {
    out += *b ? "true" : "false";
  } else if (auto* d = std::get_if<double>(&value_)) {
    if (!std::isfinite(*d)) {
      out += "null";
    } else if (*d == std::floor(*d) && std::fabs(*d) < 9e15) {
      out += std::to_string(static_cast<long long>(*d));
    } else {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.17g", *d);
      out += buf;
    }
  } else if (auto* s = std::get_if<std::string>(&value_)) {
    escape(out, *s);
  } else if (auto* a = std::get_if<Array>(&value_)) {
    if (a->empty()) { out += "[]"; return; }
    out += "[\n";
    for (size_t i = 0; i < a->size(); ++i) {
      out += pad;
      (*a)[i].dump_to(out, indent, depth + 1);
      out += i + 1 < a->size() ? ",\n" : "\n";
    }
    out += close_pad + "]";
  } else if (auto* o = std::get_if<Object>(&value_)) {
    if (o->empty()) { out += "{}"; return; }
    out += "{\n";
    for (size_t i = 0; i < o->size(); ++i) {
      out += pad;
      escape(out, (*o)[i].first);
      out += ": ";
      (*o)[i].second.dump_to(out, indent, depth + 1);
      out += i + 1 < o->size() ? ",\n" : "\n";
    }
    out += close_pad + "}";
  }
}

}  // namespace scales
