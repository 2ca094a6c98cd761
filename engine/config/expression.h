#pragma once
//! A small arithmetic expression of the model coordinates, for the config's
//! sizing field (paper section 6: `scales.sizing.expression`). Grammar
//! (recursive descent, usual precedence, `^` right-associative and above
//! unary minus, so -x^2 = -(x^2) and 2^-1 = 0.5):
//!
//!   expr    := term (('+' | '-') term)*
//!   term    := unary (('*' | '/') unary)*
//!   unary   := ('-' | '+') unary | power
//!   power   := primary ('^' unary)?
//!   primary := number | name | name '(' expr (',' expr)* ')' | '(' expr ')'
//!
//! Names: the variables x, y, z (model coordinates) and t (lateral-line
//! parameter in [0, 1]), the constant pi; functions abs sqrt exp log sin cos
//! (one argument), min max (two or more), clamp(v, lo, hi).
//! Compiled once to a postfix program; evaluation is const and thread-safe.
//! Limits (an ExpressionError beyond them, never a deep recursion): at most
//! kMaxExpressionLength characters and kMaxExpressionNesting levels of
//! parentheses, function calls, signs and powers inside one another.

#include <stdexcept>
#include <string>
#include <vector>

namespace scales {

inline constexpr std::size_t kMaxExpressionLength = 4096;
inline constexpr int kMaxExpressionNesting = 64;

//! A syntax error: `position` is the 1-based character where it was found.
class ExpressionError : public std::runtime_error {
public:
  ExpressionError(int position, const std::string& what)
      : std::runtime_error("at character " + std::to_string(position) + ": " + what), position_(position) {}
  int position() const noexcept { return position_; }

private:
  int position_;
};

class Expression {
public:
  Expression() = default;
  //! Compiles `text`. \throw ExpressionError naming the position of the first error.
  explicit Expression(const std::string& text);

  //! The value at model point (x, y, z) with lateral-line parameter t.
  double evaluate(double x, double y, double z, double t = 0) const;

  bool uses_t() const { return uses_t_; }
  bool empty() const { return program_.empty(); }
  const std::string& text() const { return text_; }

  //! One postfix instruction (public for the parser in expression.cpp).
  struct Op {
    enum Code : unsigned char { number, var_x, var_y, var_z, var_t, add, sub, mul, div, pow, neg,
                                abs, sqrt, exp, log, sin, cos, min, max, clamp };
    Code code = number;
    double value = 0;   //!< number: the constant
    int arity = 0;      //!< min / max: the argument count
  };

private:
  std::string text_;
  std::vector<Op> program_;
  int max_stack_ = 0;
  bool uses_t_ = false;
};

}  // namespace scales
