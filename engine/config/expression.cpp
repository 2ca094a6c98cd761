// Recursive-descent parser and postfix evaluator of engine/config/expression.h.
// Hand-written: the sizing field's expressions are tiny and must report the
// exact character of an error; no library on the project's list does that.

#include "engine/config/expression.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <system_error>

namespace scales {
namespace {

using Op = Expression::Op;

class Parser {
public:
  explicit Parser(const std::string& text) : s_(text) {}

  std::vector<Op> parse(bool& uses_t) {
    if (s_.size() > kMaxExpressionLength)
      fail("the expression has " + std::to_string(s_.size()) + " characters, more than the " +
               std::to_string(kMaxExpressionLength) + " allowed",
           kMaxExpressionLength);
    skip();
    if (i_ >= s_.size()) fail("empty expression");
    expr();
    skip();
    if (i_ < s_.size()) fail(std::string("unexpected '") + s_[i_] + "'");
    uses_t = uses_t_;
    return std::move(out_);
  }

private:
  [[noreturn]] void fail(const std::string& what, std::size_t at) const {
    throw ExpressionError(static_cast<int>(at) + 1, what);
  }
  [[noreturn]] void fail(const std::string& what) const {
    fail(i_ >= s_.size() ? "unexpected end of expression" + (what.empty() ? "" : " (" + what + ")") : what, i_);
  }
  void skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool eat(char c) {
    skip();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  void emit(Op::Code code, double value = 0, int arity = 0) {
    Op op;
    op.code = code;
    op.value = value;
    op.arity = arity;
    out_.push_back(op);
  }

  //! Counts one level of nesting while it lives. Every cycle of the
  //! recursion passes through one: an expr() (parentheses, arguments), a
  //! sign, or an exponent.
  class Nesting {
  public:
    explicit Nesting(Parser& p) : p_(p) {
      if (++p_.depth_ > kMaxExpressionNesting)
        p_.fail("nested more than " + std::to_string(kMaxExpressionNesting) + " levels deep");
    }
    ~Nesting() { --p_.depth_; }
    Nesting(const Nesting&) = delete;
    Nesting& operator=(const Nesting&) = delete;

  private:
    Parser& p_;
  };

  void expr() {
    const Nesting nesting(*this);
    term();
    for (;;) {
      if (eat('+')) { term(); emit(Op::add); }
      else if (eat('-')) { term(); emit(Op::sub); }
      else return;
    }
  }
  void term() {
    unary();
    for (;;) {
      if (eat('*')) { unary(); emit(Op::mul); }
      else if (eat('/')) { unary(); emit(Op::div); }
      else return;
    }
  }
  void unary() {
    if (eat('-')) {
      const Nesting nesting(*this);
      unary();
      emit(Op::neg);
    } else if (eat('+')) {
      const Nesting nesting(*this);
      unary();
    } else {
      power();
    }
  }
  void power() {
    primary();
    if (eat('^')) {
      const Nesting nesting(*this);
      unary();
      emit(Op::pow);
    }
  }
  void primary() {
    skip();
    if (i_ >= s_.size()) fail("expected a number, a name or '('");
    const char c = s_[i_];
    if (c == '(') {
      ++i_;
      expr();
      if (!eat(')')) fail("expected ')'");
      return;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      double value = 0;
      const char* begin = s_.data() + i_;
      const auto [end, ec] = std::from_chars(begin, s_.data() + s_.size(), value);
      if (ec != std::errc() || !std::isfinite(value)) fail("bad number");
      i_ += static_cast<std::size_t>(end - begin);
      emit(Op::number, value);
      return;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      const std::size_t start = i_;
      while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_')) ++i_;
      name(s_.substr(start, i_ - start), start);
      return;
    }
    fail(std::string("unexpected '") + c + "'");
  }

  void name(const std::string& n, std::size_t at) {
    static const struct { const char* name; Op::Code code; } variables[] = {
        {"x", Op::var_x}, {"y", Op::var_y}, {"z", Op::var_z}, {"t", Op::var_t}};
    for (const auto& v : variables)
      if (n == v.name) {
        uses_t_ = uses_t_ || v.code == Op::var_t;
        emit(v.code);
        return;
      }
    if (n == "pi") {
      emit(Op::number, M_PI);
      return;
    }
    // Functions: name, code, least and most arguments (-1: no limit).
    static const struct { const char* name; Op::Code code; int lo, hi; } functions[] = {
        {"abs", Op::abs, 1, 1}, {"sqrt", Op::sqrt, 1, 1}, {"exp", Op::exp, 1, 1}, {"log", Op::log, 1, 1},
        {"sin", Op::sin, 1, 1}, {"cos", Op::cos, 1, 1},   {"min", Op::min, 2, -1}, {"max", Op::max, 2, -1},
        {"clamp", Op::clamp, 3, 3}};
    for (const auto& f : functions) {
      if (n != f.name) continue;
      if (!eat('(')) fail("expected '(' after function " + n);
      int args = 0;
      do {
        expr();
        ++args;
      } while (eat(','));
      if (!eat(')')) fail("expected ')' or ','");
      if (args < f.lo || (f.hi >= 0 && args > f.hi)) {
        const std::string want = f.lo == f.hi ? std::to_string(f.lo) : "at least " + std::to_string(f.lo);
        fail(n + " takes " + want + " argument" + (f.lo == 1 && f.hi == 1 ? "" : "s") + " (got " +
                 std::to_string(args) + ")",
             at);
      }
      emit(f.code, 0, args);
      return;
    }
    fail("unknown name '" + n + "' (variables x, y, z, t; constant pi; functions abs, sqrt, exp, log, sin, cos, "
         "min, max, clamp)",
         at);
  }

  const std::string& s_;
  std::size_t i_ = 0;
  bool uses_t_ = false;
  int depth_ = 0;
  std::vector<Op> out_;
};

}  // namespace

Expression::Expression(const std::string& text) : text_(text) {
  Parser parser(text);
  program_ = parser.parse(uses_t_);
  int depth = 0;
  for (const Op& op : program_) {
    switch (op.code) {
      case Op::number: case Op::var_x: case Op::var_y: case Op::var_z: case Op::var_t: ++depth; break;
      case Op::add: case Op::sub: case Op::mul: case Op::div: case Op::pow: --depth; break;
      case Op::min: case Op::max: case Op::clamp: depth -= op.arity - 1; break;
      default: break;  // one argument in, one out
    }
    max_stack_ = std::max(max_stack_, depth);
  }
}

double Expression::evaluate(double x, double y, double z, double t) const {
  // Small fixed stack for the usual case; larger programs use the heap.
  double small[32];
  std::vector<double> large;
  double* st = small;
  if (max_stack_ > 32) {
    large.resize(max_stack_);
    st = large.data();
  }
  int n = 0;
  for (const Op& op : program_) {
    switch (op.code) {
      case Op::number: st[n++] = op.value; break;
      case Op::var_x: st[n++] = x; break;
      case Op::var_y: st[n++] = y; break;
      case Op::var_z: st[n++] = z; break;
      case Op::var_t: st[n++] = t; break;
      case Op::add: --n; st[n - 1] += st[n]; break;
      case Op::sub: --n; st[n - 1] -= st[n]; break;
      case Op::mul: --n; st[n - 1] *= st[n]; break;
      case Op::div: --n; st[n - 1] /= st[n]; break;
      case Op::pow: --n; st[n - 1] = std::pow(st[n - 1], st[n]); break;
      case Op::neg: st[n - 1] = -st[n - 1]; break;
      case Op::abs: st[n - 1] = std::abs(st[n - 1]); break;
      case Op::sqrt: st[n - 1] = std::sqrt(st[n - 1]); break;
      case Op::exp: st[n - 1] = std::exp(st[n - 1]); break;
      case Op::log: st[n - 1] = std::log(st[n - 1]); break;
      case Op::sin: st[n - 1] = std::sin(st[n - 1]); break;
      case Op::cos: st[n - 1] = std::cos(st[n - 1]); break;
      case Op::min:
      case Op::max: {
        const int first = n - op.arity;
        double v = st[first];
        for (int k = first + 1; k < n; ++k) v = op.code == Op::min ? std::min(v, st[k]) : std::max(v, st[k]);
        n = first;
        st[n++] = v;
        break;
      }
      case Op::clamp: {
        n -= 2;
        st[n - 1] = std::min(std::max(st[n - 1], st[n]), st[n + 1]);  // no UB when lo > hi
        break;
      }
    }
  }
  return n == 1 ? st[0] : std::nan("");
}

}  // namespace scales
